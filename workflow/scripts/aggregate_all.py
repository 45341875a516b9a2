"""Snakemake adapter: every experiment's success table in one, and its summary."""

from auginsert import aggregate
from auginsert.utils.logs import job_logging
from auginsert.utils.provenance import record_snakemake_job

job_logging(snakemake.log[0], robosuite=False)  # noqa: F821

out = snakemake.output  # noqa: F821
aggregate.combine(list(snakemake.input), out.success, out.summary, out.findings, out.findings_html)  # noqa: F821
record_snakemake_job(snakemake)  # noqa: F821

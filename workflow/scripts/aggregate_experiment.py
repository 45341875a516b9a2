"""Snakemake adapter: one experiment's success and summary tables."""

from auginsert import aggregate
from auginsert.utils.logs import job_logging
from auginsert.utils.provenance import record_snakemake_job

job_logging(snakemake.log[0], robosuite=False)  # noqa: F821

aggregate.run(snakemake.params.members, snakemake.output.success, snakemake.output.summary)  # noqa: F821
record_snakemake_job(snakemake)  # noqa: F821

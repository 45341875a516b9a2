"""Snakemake adapter: the benchmark's success, summary and gap tables (auginsert.benchmark.summarize)."""

from auginsert import benchmark
from auginsert.utils.logs import job_logging
from auginsert.utils.provenance import record_snakemake_job

job_logging(snakemake.log[0], robosuite=False)  # noqa: F821

out = snakemake.output  # noqa: F821
benchmark.summarize(snakemake.params.members, out.success, out.summary, out.gaps)  # noqa: F821
record_snakemake_job(snakemake)  # noqa: F821

"""Snakemake adapter: one experiment's success and summary tables."""

import logging

from auginsert import aggregate
from auginsert.utils.provenance import record_snakemake_job

logging.basicConfig(filename=snakemake.log[0], level=logging.INFO)  # noqa: F821
aggregate.run(snakemake.params.members, snakemake.output.success, snakemake.output.summary)  # noqa: F821
record_snakemake_job(snakemake)  # noqa: F821

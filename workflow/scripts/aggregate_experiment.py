"""Snakemake adapter: one experiment's success and summary tables."""

import logging

from auginsert import aggregate

logging.basicConfig(filename=snakemake.log[0], level=logging.INFO)  # noqa: F821
aggregate.run(snakemake.params.members, snakemake.output.success, snakemake.output.summary)  # noqa: F821

"""Snakemake adapter: every experiment's success table in one, and its summary."""

import logging

from auginsert import aggregate

logging.basicConfig(filename=snakemake.log[0], level=logging.INFO)  # noqa: F821
aggregate.combine(list(snakemake.input), snakemake.output.success, snakemake.output.summary)  # noqa: F821

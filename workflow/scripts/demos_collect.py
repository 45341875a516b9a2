"""Snakemake adapter: the demos stage."""

import logging
import pathlib

from auginsert import demos
from auginsert.config import DemosConfig
from auginsert.utils.provenance import record_snakemake_job

logging.basicConfig(filename=snakemake.log[0], level=logging.INFO)  # noqa: F821
demos.run(DemosConfig.from_dict(snakemake.params.cfg), pathlib.Path(snakemake.output[0]))  # noqa: F821
record_snakemake_job(snakemake)  # noqa: F821

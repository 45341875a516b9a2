"""Snakemake adapter: render the scene gallery PNG."""

import logging
import pathlib

from auginsert.env.gallery import render_gallery
from auginsert.utils.provenance import record_snakemake_job

logging.basicConfig(filename=snakemake.log[0], level=logging.INFO)  # noqa: F821
render_gallery(pathlib.Path(snakemake.output[0]), seed=snakemake.params.seed)  # noqa: F821
record_snakemake_job(snakemake)  # noqa: F821

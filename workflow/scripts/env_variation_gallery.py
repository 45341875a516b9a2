"""Snakemake adapter: render the variation gallery PNG from the variations config section."""

import logging
import pathlib

from auginsert.utils.provenance import record_snakemake_job
from auginsert.variations.catalog import load_catalog
from auginsert.variations.gallery import render_variation_gallery

logging.basicConfig(filename=snakemake.log[0], level=logging.INFO)  # noqa: F821
catalog = load_catalog(snakemake.params.variations)  # noqa: F821
render_variation_gallery(catalog, pathlib.Path(snakemake.output[0]))  # noqa: F821
record_snakemake_job(snakemake)  # noqa: F821

"""Snakemake adapter: render the variation gallery PNG from the variations config section."""

from auginsert.utils.logs import job_logging

job_logging(snakemake.log[0])  # noqa: F821  (first: robosuite's import logs too)

import pathlib  # noqa: E402

from auginsert.utils.provenance import record_snakemake_job  # noqa: E402
from auginsert.variations.catalog import load_catalog  # noqa: E402
from auginsert.variations.gallery import render_variation_gallery  # noqa: E402

catalog = load_catalog(snakemake.params.variations)  # noqa: F821
render_variation_gallery(catalog, pathlib.Path(snakemake.output[0]))  # noqa: F821
record_snakemake_job(snakemake)  # noqa: F821

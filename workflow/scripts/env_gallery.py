"""Snakemake adapter: render the scene gallery PNG."""

from auginsert.utils.logs import job_logging

job_logging(snakemake.log[0])  # noqa: F821  (first: robosuite's import logs too)

import pathlib  # noqa: E402

from auginsert.env.gallery import render_gallery  # noqa: E402
from auginsert.utils.provenance import record_snakemake_job  # noqa: E402

render_gallery(pathlib.Path(snakemake.output[0]), seed=snakemake.params.seed)  # noqa: F821
record_snakemake_job(snakemake)  # noqa: F821

"""Snakemake adapter: one training run (resumes from resume.pt beside the checkpoint if killed)."""

import logging
import pathlib

from auginsert import train
from auginsert.utils.provenance import record_snakemake_job

logging.basicConfig(filename=snakemake.log[0], level=logging.INFO)  # noqa: F821
cfg = train.TrainConfig.from_dict(snakemake.params.cfg)  # noqa: F821
out_dir = pathlib.Path(snakemake.output.checkpoint).parent  # noqa: F821
train.run(cfg, pathlib.Path(snakemake.input[0]), snakemake.params.entries, out_dir)  # noqa: F821
record_snakemake_job(snakemake)  # noqa: F821

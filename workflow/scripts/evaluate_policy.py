"""Snakemake adapter: held-out rollouts of one model under one condition."""

import logging
import pathlib

from auginsert import evaluate
from auginsert.utils.provenance import record_snakemake_job

smk = snakemake  # noqa: F821
logging.basicConfig(filename=smk.log[0], level=logging.INFO)
cfg = evaluate.EvaluateConfig.from_dict(smk.params.cfg)
video_dir = pathlib.Path(smk.output.videos) if smk.output.videos else None
table = pathlib.Path(smk.output.table)
result = evaluate.run(cfg, pathlib.Path(smk.input[0]), smk.params.variations, smk.params.model, table, video_dir)
logging.info("%s", result)
record_snakemake_job(smk)

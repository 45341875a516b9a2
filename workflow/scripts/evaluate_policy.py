"""Snakemake adapter: held-out rollouts of one model under one condition."""

from auginsert.utils.logs import job_logging

job_logging(snakemake.log[0])  # noqa: F821  (first: robosuite's import logs too)

import pathlib  # noqa: E402

from auginsert import evaluate  # noqa: E402
from auginsert.config import EvaluateConfig  # noqa: E402
from auginsert.utils.provenance import record_snakemake_job  # noqa: E402
from auginsert.variations.catalog import Condition  # noqa: E402

smk = snakemake  # noqa: F821
# the device comes from the config, not params: not a rerun trigger (see train_policy.py)
cfg = EvaluateConfig.from_dict({**smk.params.cfg, "device": smk.config["evaluate"]["device"]})
video_dir = pathlib.Path(smk.output.videos) if smk.output.videos else None
condition = Condition.from_factors(smk.params.variations["factors"], cfg.condition)  # the rule's factors slice
evaluate.run(cfg, pathlib.Path(smk.input[0]), condition, smk.params.model, pathlib.Path(smk.output.table), video_dir)
record_snakemake_job(smk)

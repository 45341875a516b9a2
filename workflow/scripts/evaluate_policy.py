"""Snakemake adapter: held-out rollouts of one model under one condition or all of them (evaluate.job)."""

from auginsert.utils.logs import job_logging

job_logging(snakemake.log[0])  # noqa: F821  (first: robosuite's import logs too)

import pathlib  # noqa: E402

from auginsert import evaluate  # noqa: E402
from auginsert.config import EvaluateConfig  # noqa: E402
from auginsert.utils.provenance import record_snakemake_job  # noqa: E402
from auginsert.variations.catalog import Condition  # noqa: E402

smk = snakemake  # noqa: F821
# the device comes from the config, not params: not a rerun trigger (see train_policy.py)
device = smk.config["evaluate"]["device"]
if hasattr(smk.params, "conditions"):  # evaluate.job: model; the outputs matched to the slices by name
    slices = smk.params.conditions
    cfgs = {name: EvaluateConfig.from_dict({**s["cfg"], "device": device}) for name, s in slices.items()}
    conditions = [Condition.from_factors(s["variations"]["factors"], name) for name, s in slices.items()]
    tables_by_name = {pathlib.Path(t).stem: pathlib.Path(t) for t in smk.output.tables}
    tables = [tables_by_name[name] for name in slices]
    videos = None
    if smk.output.videos:
        videos_by_name = {pathlib.Path(v).name.removesuffix("_videos"): pathlib.Path(v) for v in smk.output.videos}
        videos = [videos_by_name[name] for name in slices]
    cfg = next(iter(cfgs.values()))
    if any({**vars(c), "condition": ""} != {**vars(cfg), "condition": ""} for c in cfgs.values()):
        raise ValueError(f"evaluate: the conditions' slices differ beyond the condition: {slices}")
    evaluate.run_conditions(cfg, pathlib.Path(smk.input[0]), conditions, smk.params.model, tables, videos)
else:
    cfg = EvaluateConfig.from_dict({**smk.params.cfg, "device": device})
    video_dir = pathlib.Path(smk.output.videos) if smk.output.videos else None
    condition = Condition.from_factors(smk.params.variations["factors"], cfg.condition)  # the rule's factors slice
    evaluate.run(
        cfg, pathlib.Path(smk.input[0]), condition, smk.params.model, pathlib.Path(smk.output.table), video_dir
    )
record_snakemake_job(smk)

"""Snakemake adapter: one benchmark policy's evaluation tables, every condition (auginsert.benchmark)."""

from auginsert.utils.logs import job_logging

job_logging(snakemake.log[0])  # noqa: F821  (first: robosuite's import logs too)

import json  # noqa: E402
import pathlib  # noqa: E402

from auginsert import benchmark  # noqa: E402
from auginsert.config import EvaluateConfig  # noqa: E402
from auginsert.utils.provenance import record_snakemake_job  # noqa: E402
from auginsert.variations.catalog import Condition  # noqa: E402

smk = snakemake  # noqa: F821
policy, slices = smk.params.slice["policy"], smk.params.slice["conditions"]
kwargs = dict(policy["kwargs"])
if smk.input.get("record"):  # trained by train_benchmark: its checkpoint
    kwargs["checkpoint"] = json.loads(pathlib.Path(smk.input.record[0]).read_text())["checkpoint"]
cfg = EvaluateConfig.from_dict(next(iter(slices.values()))["cfg"])  # episodes, seed, envs: the same for every condition
conditions = [Condition.from_factors(s["variations"]["factors"], name) for name, s in slices.items()]
tables_by_name = {pathlib.Path(t).stem: pathlib.Path(t) for t in smk.output.tables}
bcfg = benchmark.BenchmarkConfig(policy=policy["factory"], policy_cmd=policy.get("command", ""), kwargs=kwargs,
                                 name=policy["name"],
                                 modalities=policy["modalities"], privileged=policy["privileged"],
                                 conditions=tuple(slices), episodes=cfg.episodes, seed=cfg.seed, envs=cfg.envs,
                                 workers=cfg.workers)  # fmt: skip
benchmark.evaluate_tables(bcfg, conditions, [tables_by_name[name] for name in slices])
record_snakemake_job(smk)

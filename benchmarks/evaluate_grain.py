"""Benchmark: one evaluation job per model (``evaluate.job: model``) against one per condition.

    .venv/bin/python benchmarks/evaluate_grain.py OUT_DIR TRAIN_SET K MODALITIES SEED
        [--results DIR] [--scale laptop] [--per-condition] [--conditions C ...]
    e.g. benchmarks/evaluate_grain.py results/grain none 0 full 0 --results /work/cold/results --per-condition

Evaluates the workflow checkpoint ``DIR/train/<model>/checkpoint.pt`` under every evaluation
condition of the scale (or ``--conditions``) with the params the ``evaluate_policy`` rule gets:

* ``model``: all conditions in this process (:func:`auginsert.evaluate.run_conditions`: imports,
  policy and envs once) into ``OUT_DIR/model/<condition>.csv``;
* ``condition`` (``--per-condition``): each condition in a fresh interpreter, as a per-condition
  job runs, into ``OUT_DIR/condition/<condition>.csv``.

Prints the wall time of each grain (interpreter start and imports included, one torch thread),
their ratio, and whether each table is byte-identical across the grains and to the workflow's
table ``DIR/evaluate/<model>/<condition>.csv`` where that exists. Nothing else should run on the
machine while it times.
"""

from __future__ import annotations

import argparse
import filecmp
import pathlib
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def resolved(scale: str):
    """The workflow's plan of ``config/config.yaml`` at ``scale`` (what its rules get their params from)."""
    import yaml

    from auginsert import plan

    return plan.resolve({**yaml.safe_load((ROOT / "config/config.yaml").read_text()), "scale": scale})


def evaluate(args: argparse.Namespace, conditions: list[str], out: pathlib.Path) -> None:
    """The conditions of one model in this process, as an ``evaluate.job: model`` job."""
    from auginsert import evaluate as stage
    from auginsert.config import EvaluateConfig
    from auginsert.plan import params
    from auginsert.variations.catalog import Condition

    s = resolved(args.scale)
    device = s.config["evaluate"]["device"]
    cfg = EvaluateConfig.from_dict({**params.evaluate(s, conditions[0]), "videos": 0, "device": device})
    factors = [Condition.from_factors(params.evaluate_variations(s, c)["factors"], c) for c in conditions]
    model_id = params.model_id(args.train_set, args.k, args.modalities, args.seed)
    checkpoint = args.results / "train" / model_path(args) / "checkpoint.pt"
    stage.run_conditions(cfg, checkpoint, factors, model_id, [out / f"{c}.csv" for c in conditions])


def model_path(args: argparse.Namespace) -> str:
    return f"{args.train_set}/k{args.k}/{args.modalities}/seed{args.seed}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", type=pathlib.Path)
    parser.add_argument("train_set")
    parser.add_argument("k", type=int)
    parser.add_argument("modalities")
    parser.add_argument("seed", type=int)
    parser.add_argument("--results", type=pathlib.Path, default=ROOT / "results")
    parser.add_argument("--scale", default="laptop")
    parser.add_argument("--per-condition", action="store_true", help="also time one fresh process per condition")
    parser.add_argument("--conditions", nargs="+", help="default: every evaluation condition of the scale")
    parser.add_argument("--into", type=pathlib.Path, help=argparse.SUPPRESS)  # a per-condition child's folder
    args = parser.parse_args()
    if args.into is not None:  # a child: one condition, then exit
        from auginsert.utils.logs import job_logging

        job_logging(args.into / f"{args.conditions[0]}.log")
        evaluate(args, args.conditions, args.into)
        return
    conditions = args.conditions or list(resolved(args.scale).conditions)
    common = [str(args.out), args.train_set, str(args.k), args.modalities, str(args.seed),
              "--results", str(args.results), "--scale", args.scale]  # fmt: skip
    walls = {}
    grains = {"model": [conditions]} | ({"condition": [[c] for c in conditions]} if args.per_condition else {})
    for grain, jobs in grains.items():
        into = args.out / grain
        into.mkdir(parents=True, exist_ok=True)
        start = time.perf_counter()
        for job in jobs:  # a fresh interpreter per job, as Snakemake starts each job's script
            cmd = [sys.executable, __file__, *common, "--conditions", *job, "--into", str(into)]
            subprocess.run(cmd, check=True)
        walls[grain] = time.perf_counter() - start
        print(f"{grain}: {len(jobs)} job(s), {len(conditions)} conditions, {walls[grain]:.0f} s wall", flush=True)
    if "condition" in walls:
        print(f"condition / model wall: {walls['condition'] / walls['model']:.2f}x")
    workflow = args.results / "evaluate" / model_path(args)
    for c in conditions:
        same = {g: filecmp.cmp(args.out / "model" / f"{c}.csv", args.out / g / f"{c}.csv", shallow=False)
                for g in walls if g != "model"}  # fmt: skip
        ref = workflow / f"{c}.csv"
        if ref.exists():
            same["workflow"] = filecmp.cmp(args.out / "model" / f"{c}.csv", ref, shallow=False)
        print(f"{c}: model table byte-identical to " + ", ".join(f"{g} {v}" for g, v in same.items()))


if __name__ == "__main__":
    main()

"""Benchmark: one laptop-scale training with config overrides (one lever at a time), beside the workflow.

    .venv/bin/python benchmarks/train_lever.py OUT_DIR TRAIN_SET K MODALITIES [field=value ...]
        [--evaluate CONDITION ...]
    e.g. benchmarks/train_lever.py results/levers/base_k6_full_lr3e-4 base 6 full lr=3.0e-4

Builds the run's ``TrainConfig`` exactly as the workflow's ``train_policy`` rule does at the laptop
scale (``config/config.yaml``), applies the ``field=value`` overrides (YAML values, any
``TrainConfig`` field), trains on ``results/augment/<TRAIN_SET>/dataset.hdf5`` (build it first with
``snakemake --cores 2 results/augment/<TRAIN_SET>/dataset.hdf5``) and writes ``checkpoint.pt``,
``metrics.jsonl`` and ``train.log`` to OUT_DIR. Compare its selection rounds with the workflow run's
``results/train/<TRAIN_SET>/k<K>/<MODALITIES>/seed0/metrics.jsonl``. ``--evaluate`` then runs the
laptop scale's held-out evaluation of the checkpoint under each named condition exactly as the
``evaluate_policy`` rule does (same episodes as every workflow model) into
``OUT_DIR/evaluate/<condition>.csv``; compare with ``results/evaluate/<model>/seed0/``.
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
import sys

import yaml

from auginsert.utils.logs import job_logging

ROOT = pathlib.Path(__file__).resolve().parents[1]


def laptop_config(train_set: str, k: int, modalities: str, overrides: list[str]) -> tuple[dict, list]:
    """(TrainConfig dict, training entries) of one laptop run, with ``field=value`` overrides."""
    from auginsert.train import TrainConfig
    from auginsert.variations.catalog import load_catalog

    config = yaml.safe_load((ROOT / "config/config.yaml").read_text())
    sizes, train = config["scales"]["laptop"], config["train"]
    catalog = load_catalog(config["variations"])
    entries = [e for f in catalog.train_sets[train_set] for e in catalog.factors[f].entries("train")]
    cfg = {"modalities": modalities, "k": k, "seed": 0, "steps": sizes["train_steps"],
           "batch_size": sizes["batch_size"], "lr": sizes["lr"], "eval_every": sizes["eval_every"],
           "rollout_episodes": sizes["rollout_episodes"],
           "rollout_seed": train["rollout_seed"], "rollout_envs": train["rollout_envs"],
           "rollout_workers": train["rollout_workers"], "model": {**train["model"], **sizes["model"]},
           "precision": train["precision"], "threads": train["threads"], "normalize": train["normalize"],
           "ft_std": train["ft_std"], "device": train["device"]}  # fmt: skip
    known = {f.name for f in dataclasses.fields(TrainConfig)}
    for item in overrides:
        field, _, value = item.partition("=")
        if field not in known:
            raise SystemExit(f"unknown TrainConfig field {field!r}; known: {sorted(known)}")
        cfg[field] = yaml.safe_load(value)
    return cfg, entries


def evaluate_checkpoint(out: pathlib.Path, model_id: dict, conditions: list[str]) -> None:
    """Held-out evaluation of ``out/checkpoint.pt`` as the workflow's evaluate_policy rule does it."""
    from auginsert import evaluate

    config = yaml.safe_load((ROOT / "config/config.yaml").read_text())
    e, factors = config["evaluate"], config["variations"]["factors"]
    for condition in conditions:
        cfg = evaluate.EvaluateConfig.from_dict({
            "condition": condition, "episodes": config["scales"]["laptop"]["eval_episodes"], "seed": e["seed"],
            "envs": e["envs"], "workers": e["workers"], "threads": e["threads"], "precision": e["precision"],
            "videos": 0})  # fmt: skip
        names = list(factors) if condition == "all_variations" else [condition]
        variations = {"factors": {n: factors[n] for n in names if n in factors}, "train_sets": {}}
        result = evaluate.run(cfg, out / "checkpoint.pt", variations, model_id, out / "evaluate" / f"{condition}.csv")
        print(f"evaluate {condition}: {result}", flush=True)


def main() -> None:
    args, conditions = sys.argv[1:], []
    if "--evaluate" in args:
        at = args.index("--evaluate")
        args, conditions = args[:at], args[at + 1 :]
    if len(args) < 4:
        raise SystemExit(__doc__)
    out, train_set, k, modalities = pathlib.Path(args[0]), args[1], int(args[2]), args[3]
    out.mkdir(parents=True, exist_ok=True)
    job_logging(out / "train.log")
    from auginsert import train

    cfg, entries = laptop_config(train_set, k, modalities, args[4:])
    print(json.dumps(cfg), flush=True)
    dataset = ROOT / f"results/augment/{train_set}/dataset.hdf5"
    selected = train.run(train.TrainConfig.from_dict(cfg), dataset, entries, out)
    for line in (out / "metrics.jsonl").read_text().splitlines():
        row = json.loads(line)
        print(f"step {row['step']}: valid {row['valid_loss']:.4f}, selection {row['rollout_success']:.2f}, "
              f"failures {row['rollout_failures']}")  # fmt: skip
    print("selected", selected)
    if conditions:
        model_id = {"train_set": train_set, "k": k, "modalities": modalities, "seed": cfg["seed"]}
        evaluate_checkpoint(out, model_id, conditions)


if __name__ == "__main__":
    main()

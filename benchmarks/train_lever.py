"""Benchmark: one laptop-scale training with config overrides (one lever at a time), beside the workflow.

    .venv/bin/python benchmarks/train_lever.py OUT_DIR TRAIN_SET K MODALITIES [field=value ...]
    e.g. benchmarks/train_lever.py results/levers/base_k6_full_lr3e-4 base 6 full lr=3.0e-4

Builds the run's ``TrainConfig`` exactly as the workflow's ``train_policy`` rule does at the laptop
scale (``config/config.yaml``), applies the ``field=value`` overrides (YAML values, any
``TrainConfig`` field), trains on ``results/augment/<TRAIN_SET>/dataset.hdf5`` (build it first with
``snakemake --cores 2 results/augment/<TRAIN_SET>/dataset.hdf5``) and writes ``checkpoint.pt``,
``metrics.jsonl`` and ``train.log`` to OUT_DIR. Compare its selection rounds with the workflow run's
``results/train/<TRAIN_SET>/k<K>/<MODALITIES>/seed0/metrics.jsonl``.
"""

from __future__ import annotations

import json
import pathlib
import sys

import yaml

from auginsert.utils.logs import job_logging

ROOT = pathlib.Path(__file__).resolve().parents[1]


def laptop_config(train_set: str, k: int, modalities: str, overrides: list[str]) -> tuple[dict, list]:
    """(TrainConfig dict, training entries) of one laptop run, with ``field=value`` overrides."""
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
           "device": train["device"]}  # fmt: skip
    for item in overrides:
        field, _, value = item.partition("=")
        if field not in cfg:
            raise SystemExit(f"unknown TrainConfig field {field!r}; known: {sorted(cfg)}")
        cfg[field] = yaml.safe_load(value)
    return cfg, entries


def main() -> None:
    if len(sys.argv) < 5:
        raise SystemExit(__doc__)
    out, train_set, k, modalities = pathlib.Path(sys.argv[1]), sys.argv[2], int(sys.argv[3]), sys.argv[4]
    out.mkdir(parents=True, exist_ok=True)
    job_logging(out / "train.log")
    from auginsert import train

    cfg, entries = laptop_config(train_set, k, modalities, sys.argv[5:])
    print(json.dumps(cfg), flush=True)
    dataset = ROOT / f"results/augment/{train_set}/dataset.hdf5"
    selected = train.run(train.TrainConfig.from_dict(cfg), dataset, entries, out)
    for line in (out / "metrics.jsonl").read_text().splitlines():
        row = json.loads(line)
        print(f"step {row['step']}: valid {row['valid_loss']:.4f}, selection {row['rollout_success']:.2f}, "
              f"failures {row['rollout_failures']}")  # fmt: skip
    print("selected", selected)


if __name__ == "__main__":
    main()

"""Benchmark: one laptop-scale training with config overrides (one lever at a time), beside the workflow.

    .venv/bin/python benchmarks/train_lever.py OUT_DIR TRAIN_SET K MODALITIES [field=value ...]
        [--head TYPE] [--precision auto|bf16|fp32] [--evaluate CONDITION ...] [--results DIR] [--no-train]
    e.g. benchmarks/train_lever.py results/levers/base_k6_full_lr3e-4 base 6 full lr=3.0e-4
         benchmarks/train_lever.py results/levers/act_mask base 6 full --head perceiver_act model.mask_pad=true

Builds the run's ``TrainConfig`` from the workflow's own params (``auginsert.plan.params``: what the
``train_policy`` rule gets at the laptop scale of ``config/config.yaml``), applies the
``field=value`` overrides (YAML values, any ``TrainConfig`` field; ``model.FIELD=value`` one field
of the model, ``optimizer.FIELD=value`` one of the optimizer; ``--head TYPE``: the run of that
entry of ``train.heads``, as the ``train_policy_head`` rule gets it; ``--precision``: ``train.precision`` and
``evaluate.precision`` both, e.g. ``fp32`` beside ``ATEN_CPU_CAPABILITY=avx2`` on a CPU whose
native bf16 torch would otherwise emulate), trains on
``results/augment/<TRAIN_SET>/dataset.hdf5`` (build it first with ``snakemake --cores 2
results/augment/<TRAIN_SET>/dataset.hdf5``; ``--results DIR`` reads ``DIR/augment/...`` instead,
e.g. a workflow run made with ``--directory``; ``--no-train`` only evaluates the checkpoint already
in OUT_DIR, writing its ``checkpoint.pt.meta.json`` if missing: give the training's overrides again)
and writes ``checkpoint.pt``, its ``.meta.json`` (as the train rule: the config and training entries
``benchmarks/execution_horizon.py --selection`` reads), ``metrics.jsonl`` and ``train.log`` to
OUT_DIR. Compare its selection rounds with the workflow run's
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
import time

import yaml

from auginsert.utils.logs import job_logging

ROOT = pathlib.Path(__file__).resolve().parents[1]


def laptop_plan():
    """The workflow's plan of ``config/config.yaml`` at the laptop scale (what its rules get their params from)."""
    from auginsert import plan

    config = yaml.safe_load((ROOT / "config/config.yaml").read_text())
    return plan.resolve({**config, "scale": "laptop"})


def laptop_config(train_set: str, k: int, modalities: str, overrides: list[str], head: str = "") -> tuple[dict, list]:
    """(TrainConfig dict, training entries) of one laptop run (of ``head``, an entry of
    ``train.heads``, or ``""``: ``train.model``), with ``field=value`` overrides."""
    from auginsert.config import TrainConfig
    from auginsert.plan import params

    laptop = laptop_plan()
    # as the train_policy(_head) rule: its params, and the device the job reads from the config
    cfg = {**params.train(laptop, modalities, k, 0, head), "device": laptop.config["train"]["device"]}
    known = {f.name for f in dataclasses.fields(TrainConfig)}
    for item in overrides:
        field, _, value = item.partition("=")
        section, _, sub = field.partition(".")
        if section not in known or (sub and section not in ("model", "optimizer")):
            raise SystemExit(
                f"unknown TrainConfig field {field!r}; known: {sorted(known)}, model.FIELD, optimizer.FIELD"
            )
        if sub:
            cfg[section] = {**cfg.get(section, {}), sub: _value(value)}
        else:
            cfg[field] = _value(value)
    return cfg, params.train_entries(laptop, train_set)


def _value(text: str):
    """A YAML value, with ``1e-5`` a number (YAML 1.1 reads it as a string)."""
    value = yaml.safe_load(text)
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    return value


def evaluate_checkpoint(out: pathlib.Path, model_id: dict, conditions: list[str], precision: str = "") -> None:
    """Held-out evaluation of ``out/checkpoint.pt`` as the workflow's evaluate_policy rule does it
    (``precision``: instead of ``evaluate.precision``)."""
    from auginsert import evaluate
    from auginsert.config import EvaluateConfig
    from auginsert.plan import params as plan_params
    from auginsert.variations.catalog import Condition

    laptop = laptop_plan()
    for condition in conditions:
        params = {**plan_params.evaluate(laptop, condition), "videos": 0, "device": laptop.config["evaluate"]["device"],
                  **({"precision": precision} if precision else {})}  # fmt: skip
        resolved = Condition.from_factors(plan_params.evaluate_variations(laptop, condition)["factors"], condition)
        table = out / "evaluate" / f"{condition}.csv"
        result = evaluate.run(EvaluateConfig.from_dict(params), out / "checkpoint.pt", resolved, model_id, table)
        print(f"evaluate {condition}: {result}", flush=True)


def main() -> None:
    args, conditions, results = sys.argv[1:], [], ROOT / "results"
    if "--results" in args:
        at = args.index("--results")
        results, args = pathlib.Path(args[at + 1]), args[:at] + args[at + 2 :]
    train_it = "--no-train" not in args
    args = [a for a in args if a != "--no-train"]
    head = ""
    if "--head" in args:
        at = args.index("--head")
        head, args = args[at + 1], args[:at] + args[at + 2 :]
    precision = ""
    if "--precision" in args:
        at = args.index("--precision")
        precision, args = args[at + 1], args[:at] + args[at + 2 :]
    if "--evaluate" in args:
        at = args.index("--evaluate")
        args, conditions = args[:at], args[at + 1 :]
    if len(args) < 4:
        raise SystemExit(__doc__)
    out, train_set, k, modalities = pathlib.Path(args[0]), args[1], int(args[2]), args[3]
    out.mkdir(parents=True, exist_ok=True)
    job_logging(out / "train.log")
    import torch

    from auginsert import train
    from auginsert.config import TrainConfig
    from auginsert.utils.provenance import write_job_meta

    cfg, entries = laptop_config(train_set, k, modalities, args[4:], head)
    if precision:
        cfg["precision"] = precision
    print(json.dumps(cfg), flush=True)
    dataset = results / f"augment/{train_set}/dataset.hdf5"
    start = time.perf_counter()
    if train_it:
        train.run(TrainConfig.from_dict(cfg), dataset, entries, out)
        print(f"trained in {time.perf_counter() - start:.0f} s (wall, rounds and rollouts included)", flush=True)
    if train_it or not (out / "checkpoint.pt.meta.json").exists():  # what the train rule writes beside it
        wildcards = {"train_set": train_set, "k": k, "modalities": modalities, **({"head": head} if head else {})}
        write_job_meta(out / "checkpoint.pt", "train_lever", wildcards, {"cfg": cfg, "entries": entries}, "laptop")
    for line in (out / "metrics.jsonl").read_text().splitlines():
        row = json.loads(line)
        print(f"step {row['step']}: valid {row['valid_loss']:.4f}, selection {row['rollout_success']:.2f}, "
              f"failures {row['rollout_failures']}")  # fmt: skip
    print("selected", torch.load(out / "checkpoint.pt", weights_only=False)["selected"])
    if conditions:
        model_id = {"train_set": train_set, "k": k, "modalities": modalities, "seed": cfg["seed"],
                    **({"head": head} if head else {})}  # fmt: skip
        evaluate_checkpoint(out, model_id, conditions, precision)


if __name__ == "__main__":
    main()

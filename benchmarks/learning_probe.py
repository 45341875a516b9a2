"""Benchmark: how far each modality setting learns in a fixed short budget, with and without the
dataset-statistics normalisation of F/T and proprio, with the project's own training code.

    .venv/bin/python benchmarks/learning_probe.py [--dataset results/augment/none/dataset.hdf5]
        [--points 250 500 (the last is the run's steps)] [--batch 64] [--lr 1e-4] [--threads 2]
        [--modalities full no_vision no_touch no_prop] [--normalize on off authors] [--rollouts 0]
        [--model JSON ...] [--ft-std channel|quantity] [--head perceiver_bc|perceiver_diffusion|perceiver_act]
        [--k 0] [--variation FACTOR] [--seeds 0 ...]

Trains ``auginsert.train.loop.Trainer`` (seed 0 or each of ``--seeds``; k = 0: canonical replays
of ``mask/train``) and prints the validation loss (mean squared error per action component over
every step of ``mask/valid``, as training logs it) at the given steps, next to two baselines
fitted on the training split in the same run: a constant predictor (the mean training action) and
a linear least-squares fit on the normalised proprio (and one on proprio + the newest F/T row), its
predictions clipped to the policy's tanh range [-1, 1].
``--model`` gives model fields to compare (each a run; default the paper's architecture), e.g.
``--model '{}' '{"dim": 192, "latent_depth": 2}'``; ``--precision`` is ``train.precision``;
``--normalize authors`` is the authors' input
scaling (``train.input_scaling: authors``: F/T / 100 and / 2 clipped to +-1, raw proprio, no
statistics; ``off`` is ours without statistics); ``--ft-std`` is ``train.ft_std`` (the workflow's
default is ``quantity``). ``--rollouts N`` adds the success rate of N canonical rollouts (the
selection episodes, seed 20252025) after the last step. ``--head`` is the model type (default
``perceiver_bc``); a chunking head's validation loss is its own training loss (diffusion: the
epsilon MSE at noise fixed per batch; ACT: L1 + KL weight x KL), not comparable with the
baselines' MSE: compare heads by their rollout success. ``--k K`` trains on copies 0..K of each
demo (a dataset with K augmented copies, e.g. ``benchmarks/modality_information.py``'s
``<out>/grasp_pose/dataset.hdf5``) and adds ``varied_<step>``, the validation loss on copies 1..K
of the validation demos (the baselines too: ``varied_constant`` etc., fitted on copies 0..K);
``--variation FACTOR`` runs the rollouts under that factor's training instances
(``config/config.yaml``'s catalog; the selection episodes a run on that factor's set would roll
out) instead of canonically. Build the dataset first:
``snakemake --cores 2 results/augment/none/dataset.hdf5`` (laptop scale: 50 + 7 demos).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

import numpy as np
import torch
import yaml

from auginsert.config import TrainConfig
from auginsert.models import InputScaling
from auginsert.train.data import ReplayData
from auginsert.train.loop import Trainer
from auginsert.utils.logs import job_logging
from auginsert.variations.catalog import load_catalog

ROOT = pathlib.Path(__file__).resolve().parents[1]


def baselines(dataset: str, k: int = 0) -> dict[str, float]:
    """Validation MSE of a constant and of linear predictors fitted on the training split's copies
    0..k: on the canonical validation copies, and with ``k`` > 0 also on copies 1..k (``varied_``)."""
    keys = ("ft_history", "proprio")
    train, valid = ReplayData(dataset, "train", k, keys), ReplayData(dataset, "valid", k, keys)
    scaling = InputScaling().fitted({key: train.samples(key) for key in keys})

    def table(data, copies):
        obs, actions, _ = zip(*(batch for j in copies for batch in data.ordered(10**9, j)), strict=True)
        x = scaling({key: np.concatenate([o[key] for o in obs]) for key in keys}, keys)
        y = np.concatenate(actions).astype(float)
        return x["proprio"].double().numpy(), x["ft_history"][:, -1].double().numpy(), y

    fit = table(train, range(k + 1))
    out = _fits(fit, table(valid, [0]))
    if k:
        out |= {f"varied_{name}": v for name, v in _fits(fit, table(valid, range(1, k + 1))).items()}
    return out


def _fits(fit, score) -> dict[str, float]:
    """A constant and ridge fits on ``fit`` = (proprio, newest F/T row, actions), scored on ``score``."""
    (p_tr, f_tr, y_tr), (p_va, f_va, y_va) = fit, score
    out = {"constant": float(((y_va - y_tr.mean(0)) ** 2).mean())}
    for name, x_tr, x_va in (
        ("linear_proprio", p_tr, p_va),
        ("linear_proprio_ft", np.hstack([p_tr, f_tr]), np.hstack([p_va, f_va])),
    ):
        a_tr, a_va = np.hstack([x_tr, np.ones((len(x_tr), 1))]), np.hstack([x_va, np.ones((len(x_va), 1))])
        w = np.linalg.solve(a_tr.T @ a_tr + 1e-3 * np.eye(a_tr.shape[1]), a_tr.T @ y_tr)  # ridge, tiny
        out[name] = float(((np.clip(a_va @ w, -1, 1) - y_va) ** 2).mean())  # the policy's tanh range
    return out


def variation_entries(factor: str) -> list[dict]:
    """The training instances of ``factor`` in ``config/config.yaml``'s catalog."""
    catalog = load_catalog(yaml.safe_load((ROOT / "config/config.yaml").read_text())["variations"])
    if factor not in catalog.factors:
        raise SystemExit(f"unknown variation factor {factor!r}; known: {sorted(catalog.factors)}")
    return list(catalog.factors[factor].entries("train"))


def probe(args, modalities: str, scaling: str, model: dict, seed: int = 0) -> dict:
    """One training run (``scaling``: ``on``, ``off`` or ``authors``, as ``--normalize``): validation
    loss at ``args.points`` and optional rollout success."""
    normalize, input_scaling = scaling == "on", "authors" if scaling == "authors" else "ours"
    cfg = TrainConfig(modalities=modalities, k=args.k, seed=seed, steps=max(args.points), batch_size=args.batch,
                      lr=args.lr, eval_every=max(args.points), rollout_episodes=max(args.rollouts, 1),
                      rollout_seed=20252025, rollout_envs=16, rollout_workers=0, model={"type": args.head, **model},
                      threads=args.threads, normalize=normalize, ft_std=args.ft_std,
                      input_scaling=input_scaling, precision=args.precision)  # fmt: skip
    trainer = Trainer(cfg, args.dataset, args.entries)
    varied = trainer.replays("valid", args.k) if args.k else None
    row = {"modalities": modalities, "normalize": normalize, "input_scaling": input_scaling, "model": model,
           "seed": seed}  # fmt: skip
    start = time.perf_counter()
    try:
        while trainer.step < cfg.steps:
            trainer.train_step()
            if trainer.step in args.points:
                row[f"valid_{trainer.step}"] = trainer.validation_loss()
                if varied is not None:  # copies 1..k, each over the demos' steps
                    losses = [trainer.validation_loss(varied, j) for j in range(1, args.k + 1)]
                    row[f"varied_{trainer.step}"] = float(np.mean(losses))
        row["train_s"] = time.perf_counter() - start
        if args.rollouts:
            row["rollout_success"], results = trainer.rollout_success()
            row["rollout_failures"] = sorted({r["failure"] for r in results if not r["success"]} - {None})
    finally:
        trainer.close()
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--dataset", default="results/augment/none/dataset.hdf5")
    parser.add_argument("--points", type=int, nargs="+", default=[250, 500])
    parser.add_argument("--batch", type=int, default=64)
    parser.add_argument("--lr", type=float, default=1e-4)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--modalities", nargs="+", default=["full", "no_vision", "no_touch", "no_prop"])
    parser.add_argument("--normalize", nargs="+", choices=["on", "off", "authors"], default=["off", "on"])
    parser.add_argument("--rollouts", type=int, default=0)
    parser.add_argument("--model", nargs="+", type=json.loads, default=[{}], help="model fields (JSON), one run each")
    parser.add_argument("--head", default="perceiver_bc", help="model type (a registered head)")
    parser.add_argument("--ft-std", choices=["channel", "quantity"], default="channel")
    parser.add_argument("--precision", choices=["auto", "fp32", "bf16"], default="auto",
                        help="train.precision (auto: bf16 where the CPU runs it natively; the authors' raw "
                             "proprio wants fp32)")  # fmt: skip
    parser.add_argument("--k", type=int, default=0, help="train on copies 0..k of each demo (train.k)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0], help="train.seed, one run each")
    parser.add_argument("--variation", help="roll out under this variation factor's training instances")
    parser.add_argument("--json", help="also write the rows to this file")
    parser.add_argument(
        "--log", default="logs/benchmarks/learning_probe.log", help="log file (training and robosuite messages)"
    )
    args = parser.parse_args()
    pathlib.Path(args.log).parent.mkdir(parents=True, exist_ok=True)
    job_logging(args.log)  # robosuite's per-env controller lines go to the log file, not the table
    torch.set_num_threads(args.threads)
    args.entries = variation_entries(args.variation) if args.variation else []
    base = baselines(args.dataset, args.k)
    print("baselines (validation MSE): " + ", ".join(f"{k} {v:.4f}" for k, v in base.items()), flush=True)
    rows = []
    for model in args.model:
        for modalities in args.modalities:
            for norm in args.normalize:
                for seed in args.seeds:
                    rows.append(probe(args, modalities, norm, model, seed))
                    print(json.dumps(rows[-1]), flush=True)
    cols = [f"valid_{p}" for p in args.points] + ([f"varied_{p}" for p in args.points] if args.k else [])
    cols += ["rollout_success"] if args.rollouts else []
    print("\n| model | modalities | normalisation | seed | " + " | ".join(cols) + " | train s |")
    print("|---" * (len(cols) + 5) + "|")
    for r in rows:
        vals = " | ".join(f"{r[c]:.4f}" if r.get(c) is not None else "-" for c in cols)
        model = json.dumps(r["model"]) if r["model"] else "paper"
        model = model if args.head == "perceiver_bc" else f"{args.head} {model}"
        norm = "authors" if r["input_scaling"] == "authors" else "on" if r["normalize"] else "off"
        print(f"| {model} | {r['modalities']} | {norm} | {r['seed']} | {vals} | {r['train_s']:.0f} |")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"args": {k: v for k, v in vars(args).items() if k != "entries"}, "entries": args.entries,
                       "baselines": base, "rows": rows}, f, indent=1)  # fmt: skip


if __name__ == "__main__":
    main()

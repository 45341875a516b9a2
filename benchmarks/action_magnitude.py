"""Benchmark: how far a trained policy moves on the validation demos' states, against their labels.

    .venv/bin/python benchmarks/action_magnitude.py DATASET CHECKPOINT [CHECKPOINT ...]
        [--names NAME ...] [--samples 256] [--seed 0] [--json OUT]
    e.g. benchmarks/action_magnitude.py results/augment/base/dataset.hdf5 \\
         results/train/base/k6/full/seed0/checkpoint.pt /work/levers/act/checkpoint.pt --names bc act

For each checkpoint (any registered head), the action it would execute first at ``--samples``
validation steps of DATASET (canonical copies, the same rows for every checkpoint): BC-MLP's
output, a chunking head's chunk step ``obs_horizon - 1`` (Diffusion from seeded noise, ACT at
its style's prior mean). Prints per checkpoint the mean |action| per axis, its mean, and the
share of components under 0.1, beside the labels' own: a head that fits the conditional median
of sparse keyboard commands (ACT's L1) moves ~0 where the labels move 0.1-0.2 on average.
"""

from __future__ import annotations

import argparse
import json
import pathlib

import numpy as np


def first_actions(
    checkpoint: pathlib.Path, dataset: pathlib.Path, samples: int, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """(predicted, label) first executed actions (samples, 3) of ``checkpoint`` at validation steps."""
    import torch

    from auginsert.models.policy import load_policy
    from auginsert.train.data import ReplayData

    policy, _ = load_policy(checkpoint, "fp32", "cpu")
    model = policy.model.eval()
    horizon, obs_horizon = getattr(model, "horizon", 1), getattr(model, "obs_horizon", 1)
    data = ReplayData(dataset, "valid", 0, policy.keys, horizon, None, obs_horizon)
    batch = data.batch(np.random.default_rng(seed), samples)
    obs = policy.scaling({k: torch.as_tensor(v) for k, v in batch.obs.items()}, policy.keys)
    with torch.no_grad():
        if horizon == 1:
            pred = model(obs)
            label = batch.actions
        else:
            noise = torch.randn(samples, horizon, 3, generator=torch.Generator().manual_seed(seed))
            pred = model.sample(obs, noise)[:, obs_horizon - 1]
            label = batch.actions[:, obs_horizon - 1]
    return pred.float().numpy(), np.asarray(label)


def summary(actions: np.ndarray) -> dict:
    """Mean |a| per axis, the per-axis means, and the share of components under 0.1."""
    return {"mean_abs": np.abs(actions).mean(0).round(4).tolist(), "mean": actions.mean(0).round(4).tolist(),
            "share_under_0.1": round(float((np.abs(actions) < 0.1).mean()), 4)}  # fmt: skip


def _axes(row: dict) -> str:
    return ", ".join(f"{v:.3f}" for v in row["mean_abs"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("dataset", type=pathlib.Path)
    parser.add_argument("checkpoints", type=pathlib.Path, nargs="+")
    parser.add_argument("--names", nargs="+")
    parser.add_argument("--samples", type=int, default=256)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json")
    args = parser.parse_args()
    names = args.names or [str(c) for c in args.checkpoints]
    if len(names) != len(args.checkpoints):
        parser.error(f"--names: {len(names)} names for {len(args.checkpoints)} checkpoints")
    import torch

    torch.set_num_threads(1)
    rows = []
    for name, checkpoint in zip(names, args.checkpoints, strict=True):
        pred, label = first_actions(checkpoint, args.dataset, args.samples, args.seed)
        rows.append({"name": name, "checkpoint": str(checkpoint), "policy": summary(pred), "labels": summary(label)})
    print("| checkpoint | mean abs action (x, y, z) | share under 0.1 | labels' mean abs | labels' share under 0.1 |")
    print("|---|---|---|---|---|")
    for r in rows:
        p, lab = r["policy"], r["labels"]
        print(f"| {r['name']} | {_axes(p)} | {p['share_under_0.1']:.2f} | {_axes(lab)} | "
              f"{lab['share_under_0.1']:.2f} |")  # fmt: skip
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps({"args": vars(args) | {"dataset": str(args.dataset)},
                                                        "rows": rows}, indent=1, default=str) + "\n")  # fmt: skip


if __name__ == "__main__":
    main()

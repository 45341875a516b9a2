"""Several trainings' learning curves on one figure, with a table of their rounds.

    .venv/bin/python scripts/plot_curves.py OUT.png LABEL=RUN_DIR [LABEL=RUN_DIR ...]
        [--dataset results/augment/none/dataset.hdf5] [--table OUT.md]

Each ``RUN_DIR`` holds a ``metrics.jsonl`` (a workflow training or ``benchmarks/train_lever.py``), or
the ``train.log`` of a run still going.
Left: validation loss against the step (every logged point); right: the selection rounds' rollout
success. ``--dataset``: also the validation loss of the constant predictor, the training split's
mean action (a model at that line has learned nothing from its inputs). ``--table``: per run, the
validation loss at each round and the round's success, as Markdown.
"""

from __future__ import annotations

import argparse
import json
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def rounds(run: pathlib.Path) -> list[dict]:
    """The rounds of a run: its metrics.jsonl, or for a run still going (or stopped) the ``round
    {...}`` lines of its ``train.log``; a clear error where there is neither."""
    path, log = run / "metrics.jsonl", run / "train.log"
    if path.is_file():
        return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    if log.is_file():
        found = [json.loads(line.split(" round ", 1)[1]) for line in log.read_text().splitlines() if " round {" in line]
        if found:
            return found
    raise SystemExit(f"{run}: no metrics.jsonl, and no round in a train.log")


def constant_loss(dataset: pathlib.Path) -> float:
    """Validation MSE of predicting the training demos' mean canonical action for every step."""
    import h5py

    with h5py.File(dataset, "r") as f:

        def actions(split: str) -> np.ndarray:
            keys = [k.decode() for k in f[f"mask/{split}"][()]]
            return np.concatenate([f[f"data/{k}/actions"][()] for k in keys])

        mean = actions("train").mean(axis=0)
        return float(((actions("valid") - mean) ** 2).mean())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", type=pathlib.Path)
    parser.add_argument("runs", nargs="+", help="LABEL=RUN_DIR")
    parser.add_argument("--dataset", type=pathlib.Path, help="the canonical dataset, for the constant predictor")
    parser.add_argument("--table", type=pathlib.Path)
    parser.add_argument("--title", default="")
    args = parser.parse_args()
    runs = {}
    for item in args.runs:
        label, sep, path = item.partition("=")
        if not sep:
            raise SystemExit(f"{item!r}: expected LABEL=RUN_DIR")
        runs[label] = rounds(pathlib.Path(path))
    fig, (loss_ax, success_ax) = plt.subplots(1, 2, figsize=(12, 4.5))
    lines = ["| run | " + " | ".join(f"step {r['step']}" for r in max(runs.values(), key=len)) + " |"]
    lines.append("|---" * (len(max(runs.values(), key=len)) + 1) + "|")
    for label, rows in runs.items():
        curve = [p for r in rows for p in r.get("curve", [])] or rows
        steps = [p["step"] for p in curve if p.get("valid_loss") is not None]
        line = loss_ax.plot(steps, [p["valid_loss"] for p in curve if p.get("valid_loss") is not None], label=label)
        success_ax.plot([r["step"] for r in rows], [r["rollout_success"] for r in rows], "o-", label=label,
                        color=line[0].get_color())  # fmt: skip
        cells = [f"{r['valid_loss']:.4f} / {r['rollout_success']:.2f}" for r in rows]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    if args.dataset:
        constant = constant_loss(args.dataset)
        loss_ax.axhline(constant, color="k", ls="--", lw=1, label=f"constant predictor ({constant:.4f})")
        lines += ["", f"Constant predictor (the training demos' mean action) on the validation demos: {constant:.4f}."]
    loss_ax.set(xlabel="step", ylabel="validation loss (MSE)", yscale="log", title="validation loss")
    success_ax.set(xlabel="step", ylabel="selection rollouts succeeded", ylim=(-0.03, 1.03), title="selection rounds")
    loss_ax.legend(fontsize=7)
    success_ax.legend(fontsize=7)
    if args.title:
        fig.suptitle(args.title)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    table = "Each cell: validation loss / selection success at that round.\n\n" + "\n".join(lines) + "\n"
    if args.table:
        args.table.write_text(table)
    print(table)


if __name__ == "__main__":
    main()

"""One table of several ``benchmarks/train_lever.py`` runs: a lever's before/after, one row per run.

    .venv/bin/python scripts/lever_table.py OUT_DIR [OUT_DIR ...] [--names NAME ...] [--plot CURVES.png]

Reads each OUT_DIR that ``train_lever.py`` wrote (``metrics.jsonl``, ``checkpoint.pt``,
``train.log`` and, after ``--evaluate``, ``evaluate/<condition>.csv``) and prints a Markdown table:
the selected step, every selection round's success (episodes, validation loss), seconds per
gradient step (the rounds' gradient time over their steps, from the log), then per held-out
condition the success rate and the episodes ended at the F/T limit, and their means over the
conditions every run was evaluated on. The issue's before/after per lever is two such rows (the
baseline first): ``lever_table.py results/levers/act results/levers/act_mask --names trained mask_pad``.
``--plot`` also draws the runs' learning curves (selection success per round, validation loss
every logged point, against gradient steps) to a PNG: what a head's budget is read from.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import re

from auginsert.aggregate import LIMIT_FAILURES, read_table

ROUND = re.compile(r"round at step (\d+) took .*: gradient steps (\d+) s")


def read_run(out: pathlib.Path) -> dict:
    """One run's rounds, selected step, seconds per step and held-out results (condition -> dict)."""
    import torch

    metrics = out / "metrics.jsonl"
    if not metrics.is_file():
        raise SystemExit(f"{out}: no metrics.jsonl (not a train_lever.py output, or its training did not finish)")
    rounds = [json.loads(line) for line in metrics.read_text().splitlines() if line.strip()]
    selected = torch.load(out / "checkpoint.pt", map_location="cpu", weights_only=False)["selected"]
    log = out / "train.log"
    grad = [(int(s), int(t)) for s, t in ROUND.findall(log.read_text())] if log.is_file() else []
    # a resumed run logs a round again: the last log line of each round counts
    by_step = dict(grad)
    steps = sorted(by_step)
    seconds = sum(by_step.values()) / steps[-1] if steps else float("nan")
    held_out = {}
    for table in sorted((out / "evaluate").glob("*.csv")):
        episodes = read_table(table)  # checked for the columns, as aggregation reads it
        held_out[table.stem] = {
            "success": float(episodes["success"].astype(int).mean()),
            "limit": float(episodes["failure"].isin(LIMIT_FAILURES).mean()),
            "episodes": len(episodes),
        }
    return {"rounds": rounds, "selected": selected, "s_per_step": seconds, "held_out": held_out}


def _rate(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"  # None: a run without rollouts


def table(runs: dict[str, dict]) -> str:
    """The Markdown table of named runs (as :func:`read_run` gives them)."""
    conditions = sorted(set.intersection(*(set(r["held_out"]) for r in runs.values()))) if runs else []
    head = ["run", "selected step", "selection rounds: success (episodes, valid loss)", "s / step"]
    head += [f"{c}: success (F/T-limit endings)" for c in conditions]
    head += ["mean success", "mean F/T-limit endings"] if conditions else []
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, run in runs.items():
        rounds = ", ".join(
            f"{r['step']}: {_rate(r['rollout_success'])} ({r['rollout_episodes']}, {r['valid_loss']:.4f})"
            for r in run["rounds"]
        )
        cells = [name, str(run["selected"]["step"]), rounds, f"{run['s_per_step']:.3f}"]
        cells += [f"{run['held_out'][c]['success']:.2f} ({run['held_out'][c]['limit']:.2f})" for c in conditions]
        if conditions:
            cells.append(f"{sum(run['held_out'][c]['success'] for c in conditions) / len(conditions):.3f}")
            cells.append(f"{sum(run['held_out'][c]['limit'] for c in conditions) / len(conditions):.3f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def curves(run: dict) -> dict[str, list[tuple[int, float]]]:
    """A run's (step, value) points: ``selection`` success per round (rounds with rollouts) and
    ``valid_loss`` at every point the rounds logged (each round's ``curve``, else the round itself)."""
    selection = [(r["step"], r["rollout_success"]) for r in run["rounds"] if r["rollout_success"] is not None]
    valid = [(c["step"], c["valid_loss"]) for r in run["rounds"]
             for c in (r.get("curve") or [r]) if c.get("valid_loss") is not None]  # fmt: skip
    return {"selection": selection, "valid_loss": valid}


def plot(runs: dict[str, dict], path: pathlib.Path) -> None:
    """Selection success and validation loss against steps, one line per run, to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for name, run in runs.items():
        points = curves(run)
        for ax, key in zip(axes, ("selection", "valid_loss"), strict=True):
            if points[key]:
                ax.plot(*zip(*points[key], strict=True), marker="o" if key == "selection" else None, label=name)
    axes[0].set(xlabel="gradient step", ylabel="selection success", ylim=(-0.03, 1.03))
    axes[1].set(xlabel="gradient step", ylabel="validation loss (each head's own)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", type=pathlib.Path)
    parser.add_argument("--names", nargs="+", help="a name per run (default: the folder names)")
    parser.add_argument("--plot", type=pathlib.Path, help="also draw the learning curves to this PNG")
    args = parser.parse_args()
    names = args.names or [p.name for p in args.runs]
    if len(names) != len(args.runs):
        raise SystemExit(f"--names gives {len(names)} names for {len(args.runs)} runs")
    runs = {name: read_run(path) for name, path in zip(names, args.runs, strict=True)}
    print(table(runs))
    if args.plot:
        plot(runs, args.plot)
        print(f"curves: {args.plot}")


if __name__ == "__main__":
    main()

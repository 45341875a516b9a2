"""A training run's learning curve from its ``metrics.jsonl`` (train stage), for the report.

Left: training loss (mean over each logged window) and validation loss against the step, log
scale, with the selected checkpoint's step marked (the earliest round of highest rollout success, as
training selects). Right: per selection round, the share of
rollouts that succeeded and of each failure reason (force limit, torque limit, horizon), so that
a user sees whether and how a model learned before reading its evaluation. Rows written before
learning-curve points existed draw one point per round. Imports neither torch nor MuJoCo.
"""

from __future__ import annotations

import json
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import seaborn as sns  # noqa: E402

from auginsert.utils.atomic import atomic_path  # noqa: E402

OUTCOMES = ("success", "force_limit", "torque_limit", "horizon")
OUTCOME_LABEL = {
    "success": "success",
    "force_limit": "force limit",
    "torque_limit": "torque limit",
    "horizon": "horizon",
}


def read_rounds(path: pathlib.Path) -> list[dict]:
    """The round rows of a ``metrics.jsonl`` (a clear error for an empty or foreign file)."""
    rows = [json.loads(line) for line in pathlib.Path(path).read_text().splitlines() if line.strip()]
    if not rows or any("step" not in r or "rollout_success" not in r for r in rows):
        raise ValueError(f"{path}: not a training metrics file (rows with step and rollout_success)")
    return rows


def _outcome_shares(row: dict) -> dict[str, float]:
    failures = row.get("rollout_failures", {})
    n = row.get("rollout_episodes")
    if n is None:  # older rows: the episode count follows from the failures and the success rate
        n = round(sum(failures.values()) / (1 - row["rollout_success"])) if row["rollout_success"] < 1 else 1
    shares = {"success": row["rollout_success"]}
    shares.update({reason: failures.get(reason, 0) / max(n, 1) for reason in OUTCOMES[1:]})
    return shares


def selected_step(rows: list[dict]) -> int:
    """The step training selects: the earliest round with the highest rollout success."""
    best = max(r["rollout_success"] for r in rows)
    return next(r["step"] for r in rows if r["rollout_success"] == best)


def draw(rows: list[dict], title: str) -> plt.Figure:
    """The learning-curve figure of one run (not saved)."""
    points = [p for r in rows for p in r.get("curve", [])] or [
        {"step": r["step"], "loss": r["loss"], "valid_loss": r["valid_loss"]} for r in rows
    ]
    sns.set_theme(context="paper", style="whitegrid", font_scale=0.8)
    fig, (ax_loss, ax_roll) = plt.subplots(1, 2, figsize=(7.16, 2.4), layout="constrained")
    steps = [p["step"] for p in points]
    ax_loss.plot(steps, [p["loss"] for p in points], lw=1, marker=".", ms=3, label="training")
    valid = [(p["step"], p["valid_loss"]) for p in points if p.get("valid_loss") is not None]
    if valid:
        ax_loss.plot(*zip(*valid, strict=True), lw=1, marker=".", ms=3, label="validation")
    chosen = selected_step(rows)
    ax_loss.axvline(chosen, color="0.4", lw=0.8, ls="--", label=f"selected (step {chosen})")
    ax_loss.set_yscale("log")
    ax_loss.set(xlabel="step", ylabel="L2 loss")
    ax_loss.legend(fontsize=6)
    shares = [_outcome_shares(r) for r in rows]
    pos = np.arange(len(rows))
    bottom = np.zeros(len(rows))
    palette = sns.color_palette("colorblind")
    colours = {"success": palette[2], "force_limit": palette[3], "torque_limit": palette[1], "horizon": palette[7]}
    for outcome in OUTCOMES:
        height = np.array([s[outcome] for s in shares])
        ax_roll.bar(pos, height, 0.7, bottom=bottom, color=colours[outcome], label=OUTCOME_LABEL[outcome])
        bottom += height
    for i, s in enumerate(shares):
        ax_roll.text(i, s["success"] / 2, f"{s['success']:.2f}", ha="center", va="center", fontsize=5.5)
    ax_roll.set_xticks(pos, [str(r["step"]) for r in rows], rotation=0 if len(rows) <= 12 else 90)
    ax_roll.set(xlabel="selection round (step)", ylabel="share of rollouts", ylim=(0, 1.02))
    ax_roll.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.suptitle(title, fontsize=8)
    return fig


def run(metrics: pathlib.Path, png: pathlib.Path, title: str) -> None:
    """Draw one run's learning curve to ``png``."""
    fig = draw(read_rounds(metrics), title)
    with atomic_path(pathlib.Path(png)) as tmp:
        fig.savefig(tmp, dpi=200)
    plt.close(fig)

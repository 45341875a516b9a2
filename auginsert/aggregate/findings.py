"""The paper's qualitative findings, checked against a summary table (``summary.csv``).

    python -m auginsert.aggregate.findings results/aggregate/summary.csv   # prints a Markdown table

One row per finding of paper §VI (Figs. 3-6) with ``finding``, ``paper`` (what the paper reports),
``ours`` (the numbers it is judged on: seed means of the success rate, or of the % success-rate
change), and ``holds`` (``yes`` / ``no`` / ``not run`` when the experiment or a model it needs is not in
the table, e.g. a grid reduced in config / ``undefined`` when a % change it needs has a canonical
success of 0). The experiments are looked up by the names of
``config/config.yaml`` (``canonical``, ``train_sets``, ``n_aug``, ``modality_ablation``). What each
finding needs to hold:

1. canonical success high without augmentation: >= 0.8 (paper 0.987);
2. Grasp Pose the largest drop: no single factor has a lower success than ``grasp_pose``
   (a tie is reported as such);
3. base augmentation shrinks the Grasp Pose gap the most, visual or noise augmentation alone do not:
   under ``grasp_pose``, ``base`` has the highest % change of the sets ``none``, ``base``, ``visual``,
   ``noise``, ``visual_noise`` that were run (``base_visual_noise`` also holds the grasp variation and
   is left out of the comparison);
4. Grasp Pose success rising with augmentations per demo: success under ``grasp_pose`` never falls
   as k grows and ends above its k = 0 value;
5. No Touch the worst modality ablation: in every panel (training set), ``no_touch`` has the lowest
   success averaged over the evaluation conditions;
6. No Vision close to the full model: in every panel, ``no_vision`` is nearer the full model's
   condition-averaged success than ``no_touch`` is.
"""

from __future__ import annotations

import argparse
import pathlib

import pandas as pd

COLUMNS = ("finding", "paper", "ours", "holds")
SINGLE_FACTOR_EXCLUDED = ("canonical", "all_variations")
NOT_RUN = "not run"


def _yes(flag: bool) -> str:
    return "yes" if flag else "no"


def _row(finding: str, paper: str, ours: str, holds: str) -> dict:
    return {"finding": finding, "paper": paper, "ours": ours, "holds": holds}


def _canonical(summary: pd.DataFrame) -> pd.DataFrame:
    return summary[(summary["experiment"] == "canonical") & (summary["modalities"] == "full")]


def canonical_high(summary: pd.DataFrame) -> dict:
    finding, paper = "canonical success high without augmentation (>= 0.8)", "0.987"
    rows = _canonical(summary)
    rows = rows[rows["eval_condition"] == "canonical"]
    if rows.empty:
        return _row(finding, paper, "", NOT_RUN)
    rate = float(rows["success_mean"].iloc[0])
    return _row(finding, paper, f"{rate:.2f}", _yes(rate >= 0.8))


def grasp_largest_drop(summary: pd.DataFrame) -> dict:
    finding, paper = "Grasp Pose the largest drop (no augmentation)", "grasp_pose 0.087, the lowest single factor"
    rows = _canonical(summary)
    rows = rows[~rows["eval_condition"].isin(SINGLE_FACTOR_EXCLUDED)]
    if "grasp_pose" not in set(rows["eval_condition"]):
        return _row(finding, paper, "", NOT_RUN)
    rates = rows.set_index("eval_condition")["success_mean"].sort_values(kind="stable")
    low = rates.min()
    lowest = sorted(c for c, r in rates.items() if r == low)
    ours = ", ".join(f"{c} {r:.2f}" for c, r in rates.items())
    holds = _yes(rates["grasp_pose"] == low)
    if holds == "yes" and len(lowest) > 1:
        holds = f"tie ({', '.join(lowest)})"
    return _row(finding, paper, ours, holds)


def base_shrinks_grasp_gap(summary: pd.DataFrame) -> dict:
    finding = "base augmentation shrinks the Grasp Pose drop the most; visual / noise alone do not"
    paper = "grasp_pose % change: base sets near 0, visual / noise sets as low as no augmentation"
    rows = summary[(summary["experiment"] == "train_sets") & (summary["eval_condition"] == "grasp_pose")]
    rows = rows[rows["train_set"].isin(["none", "base", "visual", "noise", "visual_noise"])]
    pct = rows.set_index("train_set")["pct_change_mean"]
    if "base" not in pct.index or len(pct) < 2:
        return _row(finding, paper, "", NOT_RUN)
    ranked = pct.sort_values(ascending=False, kind="stable").items()
    ours = ", ".join(f"{s} n/a" if pd.isna(v) else f"{s} {v:+.0f}%" for s, v in ranked)
    if pct.isna().any():  # a model with canonical success 0 has no % change
        return _row(finding, paper, ours, f"undefined (canonical success 0: {', '.join(pct.index[pct.isna()])})")
    others = pct.drop("base")
    return _row(finding, paper, ours, _yes(bool((pct["base"] > others).all())))


def grasp_rises_with_k(summary: pd.DataFrame) -> dict:
    finding, paper = "Grasp Pose success rising with augmentations per demo", "rises the most of all conditions"
    rows = summary[(summary["experiment"] == "n_aug") & (summary["eval_condition"] == "grasp_pose")]
    rates = rows.groupby("n_aug")["success_mean"].mean().sort_index()
    if len(rates) < 2 or rates.index[0] != 0:
        return _row(finding, paper, "", NOT_RUN)
    ours = ", ".join(f"k={k}: {r:.2f}" for k, r in rates.items())
    rising = bool((rates.diff().dropna() >= 0).all()) and rates.iloc[-1] > rates.iloc[0]
    return _row(finding, paper, ours, _yes(rising))


def _modality_means(summary: pd.DataFrame) -> pd.DataFrame:
    rows = summary[summary["experiment"] == "modality_ablation"]
    return rows.groupby(["train_set", "modalities"])["success_mean"].mean().unstack("modalities")


def no_touch_worst(summary: pd.DataFrame) -> dict:
    finding, paper = "No Touch the worst modality ablation", "largest % drop for most conditions, both panels"
    means = _modality_means(summary)
    if means.empty or "no_touch" not in means.columns or means.shape[1] < 2:
        return _row(finding, paper, "", NOT_RUN)
    ours = "; ".join(
        f"{panel}: " + ", ".join(f"{m} {v:.2f}" for m, v in row.dropna().sort_values(kind="stable").items())
        for panel, row in means.iterrows()
    )
    worst = all(row["no_touch"] == row.dropna().min() for _, row in means.iterrows())
    return _row(finding + " (mean success over conditions)", paper, ours, _yes(worst))


def no_vision_close(summary: pd.DataFrame) -> dict:
    finding, paper = "No Vision close to the full model", "comparable or better % change than the full model"
    means = _modality_means(summary)
    needed = {"full", "no_vision", "no_touch"}
    if means.empty or not needed <= set(means.columns):
        return _row(finding, paper, "", NOT_RUN)
    ours = "; ".join(
        f"{panel}: full {r['full']:.2f}, no_vision {r['no_vision']:.2f}, no_touch {r['no_touch']:.2f}"
        for panel, r in means.iterrows()
    )
    close = all(abs(r["no_vision"] - r["full"]) < abs(r["no_touch"] - r["full"]) for _, r in means.iterrows())
    return _row(finding + " (nearer it than No Touch)", paper, ours, _yes(close))


CHECKS = (
    canonical_high,
    grasp_largest_drop,
    base_shrinks_grasp_gap,
    grasp_rises_with_k,
    no_touch_worst,
    no_vision_close,
)


def findings_table(summary: pd.DataFrame) -> pd.DataFrame:
    """One row per paper finding (module docstring)."""
    return pd.DataFrame([check(summary) for check in CHECKS], columns=COLUMNS)


def to_markdown(table: pd.DataFrame) -> str:
    """A GitHub Markdown table of ``table`` (no extra dependency)."""
    lines = ["| " + " | ".join(table.columns) + " |", "|" + "---|" * len(table.columns)]
    lines += ["| " + " | ".join(str(v).replace("|", "/") for v in row) + " |" for row in table.itertuples(index=False)]
    return "\n".join(lines)


def main() -> None:
    """Print the findings of a summary CSV as Markdown."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("summary", type=pathlib.Path, help="a summary.csv written by the aggregate stage")
    args = parser.parse_args()
    print(to_markdown(findings_table(pd.read_csv(args.summary, keep_default_na=False, na_values=[""]))))


if __name__ == "__main__":
    main()

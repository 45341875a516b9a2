"""The paper's qualitative findings, checked against a summary table (``summary.csv``).

    python -m auginsert.aggregate.findings results/aggregate/summary.csv   # prints a Markdown table

One row per finding of paper §VI (Figs. 3-6) with ``finding``, ``paper`` (what the paper reports),
``ours`` (the numbers it is judged on: seed means of the success rate, or of the % success-rate
change), and ``holds``: ``yes`` / ``no`` / ``within noise (...)`` when the pattern holds but by less
than the noise of the episode counts behind it (below) / ``not run`` when the experiment or a
model it needs is not in the table, e.g. a grid reduced in config / ``undefined`` when a % change
it needs has a canonical success of 0. The experiments are looked up by the names of
``config/config.yaml`` (``canonical``, ``train_sets``, ``augmentations``, ``modality_ablation``).

Noise: a success rate measured on n episodes (all seeds pooled, ``n_episodes`` of the summary) has
the binomial standard error sqrt(p (1 - p) / n), with p shrunk as (successes + 1) / (n + 2) so that
0 / 20 and 20 / 20 are not exact; two rates are **separated** when they differ by more than 2
standard errors of their difference (~95 %; 20 episodes each: ~0.13 apart at 0 and 0, ~0.27 at
0.9 and 0.5). A pattern that holds without separation is not called held. What each finding needs:

1. canonical success high without augmentation: >= 0.8 (paper 0.987), and still >= 0.8 two
   standard errors below the measured rate;
2. Grasp Pose the largest drop: ``grasp_pose`` has the lowest success of the single factors,
   separated from the next lowest (a tie is reported as such);
3. base augmentation shrinks the Grasp Pose gap the most, visual or noise augmentation alone do not:
   under ``grasp_pose``, ``base`` has the highest % change of the sets ``none``, ``base``, ``visual``,
   ``noise``, ``visual_noise`` that were run, separated from the next (the standard error of a %
   change is 100 x that of its grasp success / its canonical success; ``base_visual_noise`` also
   holds the grasp variation and is left out of the comparison);
4. Grasp Pose success rising with augmentations per demo: success under ``grasp_pose`` never falls
   by a separated amount as k grows and ends separated above its k = 0 value;
5. No Touch the worst modality ablation, as the paper reads its Fig. 6 ("the highest success rate
   drop for many of the variations (Peg/Hole Shape and Sensor Noise being the only exceptions)"):
   in every panel (training set), ``no_touch`` has the lowest % change of the settings run in more
   than half of the non-canonical conditions, and is separated from the next lowest in more than
   half (else ``within noise``); ``ours`` also gives the success averaged over conditions;
6. No Vision close to the full model: in every panel, ``no_vision`` is nearer the full model's
   condition-averaged success than ``no_touch`` is, by a separated amount.
"""

from __future__ import annotations

import argparse
import math
import pathlib

import pandas as pd

COLUMNS = ("finding", "paper", "ours", "holds")
SINGLE_FACTOR_EXCLUDED = ("canonical", "all_variations")
NOT_RUN = "not run"


def _yes(flag: bool) -> str:
    return "yes" if flag else "no"


def standard_error(rate: float, n: float) -> float:
    """Binomial standard error of a success rate over ``n`` episodes (rate shrunk toward 1/2 by one
    success and one failure, so that 0 / n and n / n are not exact)."""
    p = (rate * n + 1.0) / (n + 2.0)
    return math.sqrt(p * (1.0 - p) / n)


def _judge(holds: bool, gap: float, margin: float) -> str:
    """``yes`` when the pattern holds by more than ``margin``, else ``no`` or ``within noise``."""
    if not holds:
        return "no"
    return "yes" if gap > margin else f"within noise (by {gap:.2f}, 2 SE {margin:.2f})"


def _margin(*errors: float) -> float:
    return 2.0 * math.hypot(*errors)


def _row(finding: str, paper: str, ours: str, holds: str) -> dict:
    return {"finding": finding, "paper": paper, "ours": ours, "holds": holds}


def _canonical(summary: pd.DataFrame) -> pd.DataFrame:
    return summary[(summary["experiment"] == "canonical") & (summary["modalities"] == "full")]


def canonical_high(summary: pd.DataFrame) -> dict:
    finding, paper = "canonical success high without augmentation (>= 0.8)", "0.987"
    rows = _canonical(summary)
    rows = rows[rows["condition"] == "canonical"]
    if rows.empty:
        return _row(finding, paper, "", NOT_RUN)
    rate, n = float(rows["success_mean"].iloc[0]), float(rows["n_episodes"].iloc[0])
    margin = 2.0 * standard_error(rate, n)
    return _row(finding, paper, f"{rate:.2f} ({n:.0f} episodes)", _judge(rate >= 0.8, rate - 0.8, margin))


def grasp_largest_drop(summary: pd.DataFrame) -> dict:
    finding, paper = "Grasp Pose the largest drop (no augmentation)", "grasp_pose 0.087, the lowest single factor"
    rows = _canonical(summary)
    rows = rows[~rows["condition"].isin(SINGLE_FACTOR_EXCLUDED)]
    if "grasp_pose" not in set(rows["condition"]):
        return _row(finding, paper, "", NOT_RUN)
    rates = rows.set_index("condition")["success_mean"].sort_values(kind="stable")
    n = rows.set_index("condition")["n_episodes"]
    low = rates.min()
    lowest = sorted(c for c, r in rates.items() if r == low)
    ours = ", ".join(f"{c} {r:.2f}" for c, r in rates.items())
    if rates["grasp_pose"] == low and len(lowest) > 1:
        return _row(finding, paper, ours, f"tie ({', '.join(lowest)})")
    if rates["grasp_pose"] != low or len(rates) < 2:
        return _row(finding, paper, ours, _yes(rates["grasp_pose"] == low))
    runner_up = rates.index[1]
    margin = _margin(standard_error(low, n["grasp_pose"]), standard_error(rates[runner_up], n[runner_up]))
    return _row(finding, paper, ours, _judge(True, rates[runner_up] - low, margin))


def base_shrinks_grasp_gap(summary: pd.DataFrame) -> dict:
    finding = "base augmentation shrinks the Grasp Pose drop the most; visual / noise alone do not"
    paper = "grasp_pose % change: base sets near 0, visual / noise sets as low as no augmentation"
    rows = summary[(summary["experiment"] == "train_sets") & (summary["condition"] == "grasp_pose")]
    rows = rows[rows["train_set"].isin(["none", "base", "visual", "noise", "visual_noise"])]
    pct = rows.set_index("train_set")["pct_change_mean"]
    if "base" not in pct.index or len(pct) < 2:
        return _row(finding, paper, "", NOT_RUN)
    ranked = pct.sort_values(ascending=False, kind="stable").items()
    ours = ", ".join(f"{s} n/a" if pd.isna(v) else f"{s} {v:+.0f}%" for s, v in ranked)
    if pct.isna().any():  # a model with canonical success 0 has no % change
        return _row(finding, paper, ours, f"undefined (canonical success 0: {', '.join(pct.index[pct.isna()])})")
    others = pct.drop("base")
    by_set = rows.set_index("train_set")
    canonical = summary[(summary["experiment"] == "train_sets") & (summary["condition"] == "canonical")]
    canonical_rate = canonical.set_index("train_set")["success_mean"]

    def pct_error(train_set: str) -> float:
        grasp = by_set.loc[train_set]
        return 100.0 * standard_error(grasp["success_mean"], grasp["n_episodes"]) / canonical_rate[train_set]

    runner_up = others.idxmax()
    margin = _margin(pct_error("base"), pct_error(runner_up))
    return _row(finding, paper, ours, _judge(bool((pct["base"] > others).all()), pct["base"] - others.max(), margin))


def grasp_rises_with_k(summary: pd.DataFrame) -> dict:
    finding, paper = "Grasp Pose success rising with augmentations per demo", "rises the most of all conditions"
    rows = summary[(summary["experiment"] == "augmentations") & (summary["condition"] == "grasp_pose")]
    rates = rows.groupby("k")["success_mean"].mean().sort_index()
    if len(rates) < 2 or rates.index[0] != 0:
        return _row(finding, paper, "", NOT_RUN)
    n = rows.groupby("k")["n_episodes"].sum()
    errors = {k: standard_error(r, n[k]) for k, r in rates.items()}
    ours = ", ".join(f"k={k}: {r:.2f}" for k, r in rates.items())
    ks = list(rates.index)
    falls = [(a, b) for a, b in zip(ks, ks[1:], strict=False)
             if rates[a] - rates[b] > _margin(errors[a], errors[b])]  # fmt: skip
    if falls:
        return _row(finding, paper, ours, "no")
    first, last = ks[0], ks[-1]
    margin = _margin(errors[first], errors[last])
    return _row(finding, paper, ours, _judge(rates[last] > rates[first], rates[last] - rates[first], margin))


def _modality_means(summary: pd.DataFrame) -> pd.DataFrame:
    rows = summary[summary["experiment"] == "modality_ablation"]
    return rows.groupby(["train_set", "modalities"])["success_mean"].mean().unstack("modalities")


def _complete_panels(means: pd.DataFrame, needed: set[str]) -> tuple[pd.DataFrame, list[str]]:
    """(the panels where every ``needed`` setting was run, the names of the others): a partial
    table (``auginsert.aggregate.progress``) may hold a panel without some of its models."""
    if means.empty or not needed <= set(means.columns):
        return means.iloc[0:0], list(means.index)
    complete = means[sorted(needed)].notna().all(axis=1)
    return means[complete], list(means.index[~complete])


def _modality_errors(summary: pd.DataFrame) -> pd.DataFrame:
    """Standard error of each condition-averaged success (the episodes of all its conditions)."""
    rows = summary[summary["experiment"] == "modality_ablation"]
    grouped = rows.groupby(["train_set", "modalities"])
    frame = pd.DataFrame({"rate": grouped["success_mean"].mean(), "n": grouped["n_episodes"].sum()})
    return frame.apply(lambda r: standard_error(r["rate"], r["n"]), axis=1).unstack("modalities")


def _pct_errors(rows: pd.DataFrame) -> pd.Series:
    """Standard error of each row's % change: 100 x that of its success / its model's canonical success."""
    keys = ["train_set", "modalities"]
    canonical = rows[rows["condition"] == "canonical"].set_index(keys)["success_mean"]
    base = rows.join(canonical.rename("canonical_rate"), on=keys)["canonical_rate"]
    return pd.Series(
        [100.0 * standard_error(r, n) / b if b > 0 else math.nan
         for r, n, b in zip(rows["success_mean"], rows["n_episodes"], base, strict=True)], index=rows.index
    )  # fmt: skip


def no_touch_worst(summary: pd.DataFrame) -> dict:
    """No Touch's % change the lowest of the modality settings in most evaluation conditions (the
    paper's reading of Fig. 6: "the highest success rate drop for many of the variations (Peg/Hole
    Shape and Sensor Noise being the only exceptions)"), in every panel; a condition counts as
    separated when the gap to the next lowest setting exceeds 2 standard errors of the % changes."""
    finding = "No Touch the largest % drop in most conditions"
    paper = "largest % drop for many variations (Peg/Hole Shape, Sensor Noise the exceptions), both panels"
    rows = summary[(summary["experiment"] == "modality_ablation") & (summary["condition"] != "canonical")]
    rows = rows.assign(pct_error=_pct_errors(summary[summary["experiment"] == "modality_ablation"]))
    means, partial = _complete_panels(_modality_means(summary), {"no_touch"})
    means = means[means.notna().sum(axis=1) >= 2]
    if means.empty:
        return _row(finding, paper, "", NOT_RUN)
    verdicts, parts = [], []
    for panel in means.index:
        pct = rows[rows["train_set"] == panel].pivot(index="condition", columns="modalities", values="pct_change_mean")
        err = rows[rows["train_set"] == panel].pivot(index="condition", columns="modalities", values="pct_error")
        others = [m for m in pct.columns if m != "no_touch"]
        lowest, separated = [], 0
        for cond in pct.index:
            runner_up = pct.loc[cond, others].idxmin() if pct.loc[cond, others].notna().any() else None
            if runner_up is None or pd.isna(pct.loc[cond, "no_touch"]):
                continue
            gap = pct.loc[cond, runner_up] - pct.loc[cond, "no_touch"]
            if gap > 0:
                lowest.append(cond)
                separated += gap > _margin(err.loc[cond, "no_touch"], err.loc[cond, runner_up])
        total = len(pct.index)
        mean = ", ".join(f"{m} {v:.2f}" for m, v in means.loc[panel].dropna().sort_values(kind="stable").items())
        parts.append(f"{panel}: lowest in {len(lowest)} of {total} ({', '.join(lowest) or '-'}; {separated} "
                     f"separated); mean success {mean}")  # fmt: skip
        if 2 * len(lowest) <= total:
            verdicts.append("no")
        elif 2 * separated > total:
            verdicts.append("yes")
        else:
            verdicts.append(f"within noise (lowest in {len(lowest)} of {total}, separated in {separated})")
    ours = "; ".join(parts + [f"{panel}: not run" for panel in partial])
    return _row(finding, paper, ours, _worst_verdict(verdicts))


def no_vision_close(summary: pd.DataFrame) -> dict:
    finding, paper = "No Vision close to the full model", "comparable or better % change than the full model"
    means, partial = _complete_panels(_modality_means(summary), {"full", "no_vision", "no_touch"})
    if means.empty:
        return _row(finding, paper, "", NOT_RUN)
    ours = "; ".join(
        [f"{panel}: full {r['full']:.2f}, no_vision {r['no_vision']:.2f}, no_touch {r['no_touch']:.2f}"
         for panel, r in means.iterrows()] + [f"{panel}: not run" for panel in partial]
    )  # fmt: skip
    errors = _modality_errors(summary)
    verdicts = []
    for panel, r in means.iterrows():
        gap = abs(r["no_touch"] - r["full"]) - abs(r["no_vision"] - r["full"])
        margin = _margin(errors.loc[panel, "no_vision"], errors.loc[panel, "no_touch"])
        verdicts.append(_judge(gap > 0, gap, margin))
    return _row(finding + " (nearer it than No Touch)", paper, ours, _worst_verdict(verdicts))


def _worst_verdict(verdicts: list[str]) -> str:
    """One verdict over panels: ``no`` if any panel fails, else the first within noise, else ``yes``."""
    if "no" in verdicts:
        return "no"
    return next((v for v in verdicts if v != "yes"), "yes")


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

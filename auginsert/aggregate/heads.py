"""Each policy head against the baseline head, per training set and condition, with the findings' margins.

    auginsert heads results/aggregate/policy_heads/success.csv   # Markdown table

Judged on the per-seed success table of an experiment with a ``head`` column (``policy_heads``):
for every (training set, head other than the baseline, condition), the head's seed-mean success
and the baseline's on the same training set, condition and episodes, their gap and the half-width
of its 95 % interval (:func:`auginsert.stats.difference`: seeds the independent units, paired by
seed id when both heads have the same seeds, a t-interval over seeds floored at the binomial
variance of each seed's episodes). ``verdict`` is ``better`` / ``worse`` when the interval
excludes 0, else ``within noise``. The same for the fraction of
episodes ended by the F/T limit (``limit_failure_rate``), whose binomial variance is the same.
Imports neither torch nor MuJoCo.
"""

from __future__ import annotations

import pandas as pd

from auginsert.stats import difference, success_values, verdict
from auginsert.utils.numbers import fmt

BASELINE = "perceiver_bc"
COLUMNS = ("train_set", "head", "condition", "success", "baseline_success", "gap", "margin", "verdict",
           "limit_failures", "baseline_limit_failures", "limit_gap", "limit_margin", "limit_verdict")  # fmt: skip


def compare(success: pd.DataFrame, baseline: str = BASELINE, experiment: str = "policy_heads") -> pd.DataFrame:
    """One row per (train_set, head, condition) of the heads other than ``baseline`` in ``experiment``'s
    rows (module docstring)."""
    if "head" not in success.columns:
        raise ValueError("the success table has no head column (an aggregate made before policy heads?)")
    success = success[success["experiment"] == experiment]
    if success.empty:
        raise ValueError(f"the success table has no rows of experiment {experiment!r}")
    if baseline not in set(success["head"]):
        raise ValueError(f"the success table has no rows of the baseline head {baseline!r}")
    limits = success.assign(successes=success["limit_failures"])  # the same binomial estimate, of trips
    rows = []
    for (train_set, head), group in success.groupby(["train_set", "head"], sort=False):
        if head == baseline:
            continue
        base = success[(success["train_set"] == train_set) & (success["head"] == baseline)]
        conditions = sorted(group["condition"].unique(), key=lambda c: (c != "canonical", c == "all_variations", c))
        for condition in conditions:
            if condition not in set(base["condition"]):
                continue
            a, b = success_values(group, [condition]), success_values(base, [condition])
            gap = difference(a, b)
            la = success_values(limits.loc[group.index], [condition])
            lb = success_values(limits.loc[base.index], [condition])
            lgap = difference(la, lb)
            rows.append({
                "train_set": train_set, "head": head, "condition": condition, "success": a.value,
                "baseline_success": b.value, "gap": gap.value, "margin": gap.margin,
                "verdict": verdict(gap, "better", "worse"), "limit_failures": la.value,
                "baseline_limit_failures": lb.value, "limit_gap": lgap.value, "limit_margin": lgap.margin,
                "limit_verdict": verdict(lgap, "more", "fewer"),
            })  # fmt: skip
    return pd.DataFrame(rows, columns=COLUMNS)


def to_markdown(table: pd.DataFrame) -> str:
    """The comparison as a Markdown table (rates to 2 decimals)."""
    lines = ["| training set | head | condition | success (BC-MLP) | gap, 95% +- | verdict | F/T-limit failures "
             "(BC-MLP) | gap, 95% +- | verdict |", "|---" * 9 + "|"]  # fmt: skip
    for r in table.itertuples():
        lines.append(f"| {r.train_set} | {r.head} | {r.condition} | {fmt(r.success)} ({fmt(r.baseline_success)}) | "
                     f"{fmt(r.gap, sign=True)}, {fmt(r.margin)} | {r.verdict} | {fmt(r.limit_failures)} "
                     f"({fmt(r.baseline_limit_failures)}) | {fmt(r.limit_gap, sign=True)}, {fmt(r.limit_margin)} | "
                     f"{r.limit_verdict} |")  # fmt: skip
    return "\n".join(lines)


def to_markdown_wide(table: pd.DataFrame, labels: dict | None = None) -> str:
    """One row per (training set, head), one column per condition: ``success (gap to BC-MLP)``, the
    gap in bold where it exceeds its 95 % margin; then the same row of F/T-limit failures."""
    labels = labels or {}
    conditions = list(dict.fromkeys(table["condition"]))
    lines = ["| training set | head | | " + " | ".join(labels.get(c, c) for c in conditions) + " |",
             "|---" * (len(conditions) + 3) + "|"]  # fmt: skip
    for (train_set, head), rows in table.groupby(["train_set", "head"], sort=False):
        rows = rows.set_index("condition")
        for what, value, gap, margin in (
            ("success", "success", "gap", "margin"),
            ("F/T-limit failures", "limit_failures", "limit_gap", "limit_margin"),
        ):
            cells = []
            for c in conditions:
                r = rows.loc[c]
                delta = f"{fmt(r[gap], sign=True)}"
                cells.append(f"{fmt(r[value])} ({f'**{delta}**' if abs(r[gap]) > r[margin] else delta})")
            lines.append(f"| {labels.get(train_set, train_set)} | {labels.get(head, head)} | {what} | "
                         + " | ".join(cells) + " |")  # fmt: skip
    return "\n".join(lines)


if __name__ == "__main__":  # python -m auginsert.aggregate.heads: the console command's verb
    import sys

    from auginsert.cli import main

    sys.exit(main(["heads", *sys.argv[1:]]))

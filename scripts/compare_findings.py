"""Two runs' findings side by side: each finding's verdict, effect and margin per run (markdown).

    .venv/bin/python scripts/compare_findings.py A B [--names scripted keyboard] [--success EXPERIMENT]

``A`` and ``B`` are each a run's ``results/aggregate/findings.csv``, or a ``success.csv`` (the
workflow-wide one or one experiment's, e.g. ``aggregate/modality_ablation/success.csv`` of a run
that made only that target), whose findings are judged here as the aggregate stage would
(``auginsert.aggregate.findings``). Prints one row per finding: for each run, whether it holds, its
effect and its margin (95 % half-width) and what the run measured (``ours``). With ``--success``
(success tables only) it prints, below, each model of that experiment in both runs, one row per
model and run, its seed-mean success per condition (seeds counted).
"""

from __future__ import annotations

import argparse
import pathlib

import pandas as pd

from auginsert.aggregate import summary_table
from auginsert.aggregate.findings import findings_table
from auginsert.utils.numbers import fmt


def read(path: pathlib.Path) -> tuple[pd.DataFrame, pd.DataFrame | None]:
    """A run's findings, and its success table where ``path`` is one (else None)."""
    frame = pd.read_csv(path, keep_default_na=False, na_values=[""])
    if "finding" in frame:
        return frame, None
    if not {"experiment", "condition", "success_rate", "seed"} <= set(frame):
        raise SystemExit(f"{path}: neither a findings.csv nor a success.csv (columns {list(frame)})")
    return findings_table(frame), frame


def table(runs: dict[str, pd.DataFrame]) -> str:
    """Markdown: a row per finding (in the first run's order), verdict / effect / margin per run."""
    names = list(runs)
    head = "| finding | " + " | ".join(f"{n}: holds (effect, margin) | {n}: measured" for n in names) + " |"
    lines = [head, "|---" * (1 + 2 * len(names)) + "|"]
    indexed = {n: df.set_index("finding") for n, df in runs.items()}
    for finding in runs[names[0]]["finding"]:
        cells = []
        for n in names:
            row = indexed[n].loc[finding] if finding in indexed[n].index else None
            if row is None:
                cells += ["-", "-"]
                continue
            effect = "" if pd.isna(row["effect"]) else f" ({row['effect']:.3g}, {row['margin']:.3g})"
            ours = "-" if pd.isna(row["ours"]) else str(row["ours"]).replace("|", "/")
            cells += [f"{row['holds']}{effect}", ours]
        lines.append(f"| {finding} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def success_markdown(runs: dict[str, pd.DataFrame], experiment: str) -> str:
    """Markdown: a row per (model of ``experiment``, run), its seed-mean success per condition."""
    summaries = {n: summary_table(s[s["experiment"] == experiment]) for n, s in runs.items()}
    empty = [n for n, s in summaries.items() if s.empty]
    if empty:
        raise SystemExit(f"no model of experiment {experiment!r} in {', '.join(empty)}")
    table = pd.concat([s.assign(run=n, order=i) for i, (n, s) in enumerate(summaries.items())])
    table["later"] = table["train_set"] != "none"  # the canonical-data models first
    conditions = ["canonical", *sorted(set(table["condition"]) - {"canonical"})]
    lines = ["| model | run | seeds | " + " | ".join(conditions) + " |", "|---" * (3 + len(conditions)) + "|"]
    keys = ["later", "train_set", "k", "modalities", "head", "order", "run"]
    for (_, train_set, k, modalities, head, _, run), rows in table.groupby(keys):
        label = f"{train_set}/k{k}/{modalities}" + ("" if head == "perceiver_bc" else f" ({head})")
        rate = rows.set_index("condition")["success_mean"]
        cells = [fmt(rate[c]) if c in rate else "-" for c in conditions]
        lines.append(f"| {label} | {run} | {rows['n_seeds'].max()} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("a", type=pathlib.Path)
    parser.add_argument("b", type=pathlib.Path)
    parser.add_argument("--names", nargs=2, default=["A", "B"])
    parser.add_argument("--success", metavar="EXPERIMENT", help="also each model's success per condition")
    args = parser.parse_args()
    (fa, sa), (fb, sb) = read(args.a), read(args.b)
    print(table({args.names[0]: fa, args.names[1]: fb}))
    if args.success:
        if sa is None or sb is None:
            raise SystemExit("--success needs two success.csv files, not findings.csv")
        print("\n" + success_markdown({args.names[0]: sa, args.names[1]: sb}, args.success))


if __name__ == "__main__":
    main()

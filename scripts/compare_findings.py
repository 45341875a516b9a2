"""Two runs' findings side by side: each finding's verdict, effect and margin per run (markdown).

    .venv/bin/python scripts/compare_findings.py A/findings.csv B/findings.csv [--names scripted keyboard]

Reads ``results/aggregate/findings.csv`` of two runs (e.g. two demo sources) and prints one row
per finding: for each run, whether it holds, its effect and its margin (95 % half-width, as
``auginsert.aggregate.findings`` computed them) and what the run measured (``ours``).
"""

from __future__ import annotations

import argparse

import pandas as pd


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("a")
    parser.add_argument("b")
    parser.add_argument("--names", nargs=2, default=["A", "B"])
    args = parser.parse_args()
    print(table({args.names[0]: pd.read_csv(args.a), args.names[1]: pd.read_csv(args.b)}))


if __name__ == "__main__":
    main()

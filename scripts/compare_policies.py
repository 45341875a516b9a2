"""Policies side by side from benchmark gap tables: success per condition, with each gap to canonical.

    .venv/bin/python scripts/compare_policies.py results/aggregate/benchmark/gaps.csv \
        results/benchmark/lerobot_act/gaps.csv [--heads "perceiver_bc base k6" robomimic_bc lerobot_act]

Reads every ``gaps.csv`` given (the benchmark's, ``auginsert.benchmark.gap_table``: one row per
head and condition), keeps ``--heads`` (default: all, in file order) and prints one markdown row
per head: its seeds and episodes per condition, then per condition the success and, beside it, the
gap to the head's canonical with its 95 % margin when the gap is separated (``drop`` / ``rise``).
"""

from __future__ import annotations

import argparse
import pathlib
import sys

import pandas as pd

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from auginsert.utils.numbers import fmt  # noqa: E402


def table(gaps: pd.DataFrame, heads: list[str] | None = None) -> str:
    """The markdown table of the module docstring."""
    heads = heads or list(dict.fromkeys(gaps["head"]))
    unknown = [h for h in heads if h not in set(gaps["head"])]
    if unknown:
        raise SystemExit(f"compare_policies: no head {unknown}; the tables hold {sorted(set(gaps['head']))}")
    conditions = list(dict.fromkeys(gaps["condition"]))
    conditions = ["canonical", *[c for c in conditions if c != "canonical"]]
    lines = ["| policy | seeds x episodes | " + " | ".join(conditions) + " |",
             "|---|---|" + "---|" * len(conditions)]  # fmt: skip
    for head in heads:
        rows = gaps[gaps["head"] == head].set_index("condition")
        first = rows.iloc[0]
        cells = []
        for c in conditions:
            if c not in rows.index:
                cells.append("-")
                continue
            r = rows.loc[c]
            text = fmt(r["success"])
            if isinstance(r["verdict"], str) and r["verdict"] in ("drop", "rise"):
                text += f" ({fmt(r['gap'], sign=True)}, 95% +-{fmt(r['margin'])})"
            cells.append(text)
        per_seed = int(first["n_episodes"]) // max(int(first["n_seeds"]), 1)
        lines.append(f"| {head} | {int(first['n_seeds'])} x {per_seed} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("gaps", nargs="+", type=pathlib.Path)
    parser.add_argument("--heads", nargs="+")
    args = parser.parse_args()
    gaps = pd.concat([pd.read_csv(p) for p in args.gaps], ignore_index=True)
    print(table(gaps, args.heads), end="")


if __name__ == "__main__":
    main()

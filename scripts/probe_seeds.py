"""Seed means of learning-probe runs and each setting's paired gap to a reference setting.

    .venv/bin/python scripts/probe_seeds.py PROBE.json ... [--against full] [--keys varied_1500 rollout_success]

Reads the rows of ``benchmarks/learning_probe.py --json`` files (one file per seed, or several
seeds in one), groups them by modalities (the settings must not differ otherwise: one model, one
normalisation), and prints per setting and key the seed mean, then the gap to ``--against`` seed by
seed with its 95 % t-interval over seeds (``auginsert.stats``, as every margin in the project; a
rollout success rate is floored at its binomial variance over the run's rollouts) and whether the
interval excludes 0 (bold).
"""

from __future__ import annotations

import argparse
import json
import pathlib

import pandas as pd

from auginsert import stats
from auginsert.utils.numbers import fmt


def load(paths: list[pathlib.Path]) -> tuple[pd.DataFrame, int]:
    """Every row of the files, one per (modalities, seed), and the rollouts per run."""
    rows, rollouts = [], set()
    for path in paths:
        data = json.loads(path.read_text())
        rollouts.add(data["args"]["rollouts"])
        for row in data["rows"]:
            other = (json.dumps(row["model"], sort_keys=True), row["input_scaling"], row["normalize"])
            rows.append({**row, "setting": other, "seed": row.get("seed", 0)})
    table = pd.DataFrame(rows)
    if table["setting"].nunique() > 1:
        raise SystemExit(f"the files mix models or normalisations: {sorted(set(table['setting']))}")
    if len(rollouts) > 1:
        raise SystemExit(f"the files' runs have different rollout counts: {sorted(rollouts)}")
    twice = table[table.duplicated(["modalities", "seed"])]
    if len(twice):
        raise SystemExit(f"a (modalities, seed) appears twice: {twice[['modalities', 'seed']].values.tolist()}")
    return table.set_index(["modalities", "seed"]), rollouts.pop()


def seed_values(table: pd.DataFrame, modalities: str, key: str, rollouts: int) -> stats.SeedValues:
    values = table.loc[modalities, key].astype(float)
    if key == "rollout_success":
        return stats.rates(values * rollouts, pd.Series(rollouts, index=values.index))
    return stats.SeedValues(values, pd.Series(0.0, index=values.index))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("probes", nargs="+", type=pathlib.Path)
    parser.add_argument("--against", default="full", help="the reference setting (modalities)")
    parser.add_argument("--keys", nargs="+", default=["valid_1500", "rollout_success"])
    args = parser.parse_args()
    table, rollouts = load(args.probes)
    settings = list(dict.fromkeys(table.index.get_level_values("modalities")))
    if args.against not in settings:
        raise SystemExit(f"--against {args.against!r} is not in the files: {settings}")
    print("| modalities | seeds | " + " | ".join(f"{k} (gap to {args.against}, 95% +-)" for k in args.keys) + " |")
    print("|---" * (len(args.keys) + 2) + "|")
    for name in settings:
        cells = []
        for key in args.keys:
            value = seed_values(table, name, key, rollouts)
            cell = fmt(value.value, 4)
            if name != args.against:
                gap = stats.difference(value, seed_values(table, args.against, key, rollouts))
                mark = "**" if gap.above(0) or gap.below(0) else ""
                cell += f" ({mark}{fmt(gap.value, 4, sign=True)}{mark}, {fmt(gap.margin, 4)})"
            cells.append(cell)
        seeds = ",".join(str(s) for s in table.loc[name].index)
        print(f"| {name} | {seeds} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()

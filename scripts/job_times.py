"""Job times of a workflow run by rule, from the benchmark files Snakemake wrote under ``logs/``.

    .venv/bin/python scripts/job_times.py [WORKDIR]

Reads every ``WORKDIR/logs/<stage>/<rule>/*.benchmark.tsv`` (``logs/<stage>/<rule>.benchmark.tsv``
for a rule with one job) and prints, per rule, the jobs, their summed wall seconds, summed CPU
seconds and the longest job; then the totals. The summed wall time of all jobs over the run's
wall time says how full the cores were kept.
"""

from __future__ import annotations

import argparse
import pathlib

import pandas as pd


def job_times(workdir: pathlib.Path) -> pd.DataFrame:
    """One row per rule: jobs, wall_s, cpu_s, longest_s (sorted by wall_s, largest first)."""
    rows = []
    for path in sorted((workdir / "logs").rglob("*.benchmark.tsv")):
        rule = path.parent.name if path.parent.parent != workdir / "logs" else path.name.split(".")[0]
        table = pd.read_csv(path, sep="\t")
        rows.append({"rule": rule, "wall_s": float(table["s"].iloc[-1]), "cpu_s": float(table["cpu_time"].iloc[-1])})
    if not rows:
        raise SystemExit(f"no benchmark files under {workdir / 'logs'}")
    jobs = pd.DataFrame(rows)
    out = jobs.groupby("rule").agg(jobs=("wall_s", "size"), wall_s=("wall_s", "sum"), cpu_s=("cpu_s", "sum"),
                                   longest_s=("wall_s", "max"))  # fmt: skip
    return out.sort_values("wall_s", ascending=False)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("workdir", nargs="?", type=pathlib.Path, default=pathlib.Path("."))
    table = job_times(parser.parse_args().workdir)
    print("| rule | jobs | wall s (sum) | CPU s (sum) | longest job s |")
    print("|---|---|---|---|---|")
    for rule, r in table.iterrows():
        print(f"| {rule} | {int(r.jobs)} | {r.wall_s:.0f} | {r.cpu_s:.0f} | {r.longest_s:.0f} |")
    print(f"| all | {table.jobs.sum()} | {table.wall_s.sum():.0f} | {table.cpu_s.sum():.0f} | |")


if __name__ == "__main__":
    main()

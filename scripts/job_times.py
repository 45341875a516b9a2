"""Job times of a workflow run by rule, from the benchmark files Snakemake wrote under ``logs/``.

    .venv/bin/python scripts/job_times.py [WORKDIR]
    .venv/bin/python scripts/job_times.py WORKDIR --project REFERENCE.md --shared 'seed[01]$'

Reads every ``WORKDIR/logs/<stage>/<rule>/*.benchmark.tsv`` (``logs/<stage>/<rule>.benchmark.tsv``
for a rule with one job) and prints, per rule, the jobs, their summed wall seconds, summed CPU
seconds and the longest job; then the totals. The summed wall time of all jobs over the run's
wall time says how full the cores were kept.

``--project`` projects the run onto the machine of another run whose job-times table (this
script's output, e.g. docs/measurements/demo_sources/demo_sources_keyboard_1500_job_times.md) is given: per
rule, the reference's summed wall seconds over this run's summed wall seconds of the same jobs
(those whose name matches ``--shared`` for the rules of many models, all jobs of the others)
scale this run's jobs of that rule; the sum over ``--fill`` busy cores is the projected wall time.
"""

from __future__ import annotations

import argparse
import math
import pathlib

import pandas as pd


def jobs_of(workdir: pathlib.Path) -> pd.DataFrame:
    """One row per job: rule, job (the benchmark file's name), wall_s, cpu_s."""
    rows = []
    for path in sorted((workdir / "logs").rglob("*.benchmark.tsv")):
        rule = path.parent.name if path.parent.parent != workdir / "logs" else path.name.split(".")[0]
        table = pd.read_csv(path, sep="\t")
        rows.append({"rule": rule, "job": path.name.removesuffix(".benchmark.tsv"),
                     "wall_s": float(table["s"].iloc[-1]), "cpu_s": float(table["cpu_time"].iloc[-1])})  # fmt: skip
    if not rows:
        raise SystemExit(f"no benchmark files under {workdir / 'logs'}")
    return pd.DataFrame(rows)


def project(jobs: pd.DataFrame, reference: pathlib.Path, shared: str, fill: float) -> pd.DataFrame:
    """Per rule: this run's wall seconds, the ratio to the reference's same jobs, the projection."""
    ref = {}
    for line in reference.read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 3 and cells[1].isdigit() and cells[0] != "all":
            ref[cells[0]] = (int(cells[1]), float(cells[2]))
    rows = []
    for rule, group in jobs.groupby("rule"):
        many = rule in ref and ref[rule][0] < len(group)
        same = group[group["job"].str.contains(shared, regex=True)] if many else group
        ratio = ref[rule][1] / same["wall_s"].sum() if rule in ref and len(same) == ref[rule][0] else math.nan
        rows.append(
            {
                "rule": rule,
                "jobs": len(group),
                "wall_s": group["wall_s"].sum(),
                "same_jobs": len(same),
                "ratio": ratio,
                "projected_s": group["wall_s"].sum() * (1.0 if math.isnan(ratio) else ratio),
            }
        )
    out = pd.DataFrame(rows).sort_values("projected_s", ascending=False)
    out.attrs["hours"] = out["projected_s"].sum() / fill / 3600
    return out


def job_times(workdir: pathlib.Path) -> pd.DataFrame:
    """One row per rule: jobs, wall_s, cpu_s, longest_s (sorted by wall_s, largest first)."""
    jobs = jobs_of(workdir)
    out = jobs.groupby("rule").agg(jobs=("wall_s", "size"), wall_s=("wall_s", "sum"), cpu_s=("cpu_s", "sum"),
                                   longest_s=("wall_s", "max"))  # fmt: skip
    return out.sort_values("wall_s", ascending=False)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("workdir", nargs="?", type=pathlib.Path, default=pathlib.Path("."))
    parser.add_argument("--project", type=pathlib.Path, help="another run's job-times table to project onto")
    parser.add_argument("--shared", default=r"seed[01]$", help="the jobs both runs have, for rules of many models")
    parser.add_argument("--fill", type=float, default=1.98, help="busy cores of the projected run")
    args = parser.parse_args()
    if args.project:
        out = project(jobs_of(args.workdir), args.project, args.shared, args.fill)
        print("| rule | jobs | wall s | jobs shared with the reference | reference / this | projected s |")
        print("|---|---|---|---|---|---|")
        for r in out.itertuples():
            print(f"| {r.rule} | {r.jobs} | {r.wall_s:.0f} | {r.same_jobs} | {r.ratio:.2f} | {r.projected_s:.0f} |")
        print(f"\nprojected: {out['projected_s'].sum():.0f} job-seconds, {out.attrs['hours']:.2f} h on "
              f"{args.fill} busy cores (rules without a ratio kept at this run's times)")  # fmt: skip
        return
    table = job_times(args.workdir)
    print("| rule | jobs | wall s (sum) | CPU s (sum) | longest job s |")
    print("|---|---|---|---|---|")
    for rule, r in table.iterrows():
        print(f"| {rule} | {int(r.jobs)} | {r.wall_s:.0f} | {r.cpu_s:.0f} | {r.longest_s:.0f} |")
    print(f"| all | {table.jobs.sum()} | {table.wall_s.sum():.0f} | {table.cpu_s.sum():.0f} | |")


if __name__ == "__main__":
    main()

"""The aggregate stage on what has been evaluated so far: the tables and findings of a partial run.

    auginsert progress [--config config/config.yaml] [--results results]
        [--scale laptop] [--out results/aggregate_so_far]

While a long ``snakemake`` run is under way (or after a run of a few targets), this resolves the
experiments of the config at its scale exactly as the workflow does, keeps every member whose
evaluation tables all exist under ``--results/evaluate``, and writes ``success.csv``,
``summary.csv`` and ``findings.csv`` of those members to ``--out`` (never into
``results/aggregate``, which belongs to the workflow). It prints the findings as Markdown and the
training runs still missing; a finding whose models are missing reads ``not run``.
"""

from __future__ import annotations

import pathlib
from collections.abc import Mapping

from auginsert import plan
from auginsert.aggregate import success_table, summary_table, write_csv
from auginsert.aggregate.findings import findings_table, to_markdown


def evaluated_members(config: Mapping, results: pathlib.Path, scale: str | None = None) -> tuple[list[dict], list]:
    """(members whose every evaluation table exists, as the aggregate stage's ``runs``; the
    training runs with a table missing) of the experiments of ``config`` at ``scale``."""
    resolved = plan.resolve({**config, "scale": scale or config["scale"]})  # as the workflow resolves it
    done, missing = [], set()
    for exp in resolved.experiments.values():
        for m in exp.members:
            tables = [results / "evaluate" / m.run.path / f"{c}.csv" for c in exp.conditions]
            if all(t.is_file() for t in tables):
                done.append(m.record(tables))
            else:
                missing.add(m.run)
    return done, sorted(missing)


def run(config: Mapping, results: pathlib.Path, out: pathlib.Path, scale: str | None = None) -> tuple[str, list]:
    """Write the three tables of the evaluated members to ``out``; (findings Markdown, missing runs)."""
    members, missing = evaluated_members(config, results, scale)
    if not members:
        raise ValueError(f"no experiment member has all its evaluation tables under {results / 'evaluate'}")
    out.mkdir(parents=True, exist_ok=True)
    success = success_table(members)
    summary = summary_table(success)
    findings = findings_table(success)
    write_csv(success, out / "success.csv")
    write_csv(summary, out / "summary.csv")
    write_csv(findings, out / "findings.csv")
    return to_markdown(findings), missing


if __name__ == "__main__":  # python -m auginsert.aggregate.progress: the console command's verb
    import sys

    from auginsert.cli import main

    sys.exit(main(["progress", *sys.argv[1:]]))

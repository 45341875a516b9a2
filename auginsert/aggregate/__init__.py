"""aggregate: evaluation tables -> one tidy success table and a per-seed summary (paper §VI).

Imports neither torch nor MuJoCo (only the standard library, NumPy and pandas), so it runs
anywhere the CSVs are.

Interface:

* input: ``runs``, one mapping per (experiment, model) with ``experiment``, ``train_set``,
  ``k``, ``modalities``, ``seed`` (the experiment's view of the model) and ``tables`` (the
  evaluation CSVs of that model, one per condition, written by ``auginsert.evaluate``);
* ``success.csv``: one row per (experiment, train_set, k, modalities, seed, condition)
  with ``n_episodes, successes, success_rate`` (the authors' rule: success on the step the peg
  is in even if the F/T limit trips on it), ``strict_successes, strict_success_rate`` (success
  with no F/T limit crossed on any step) and ``model`` (the trained run it came from: every run
  with k = 0 is the canonical-data run ``none/k0/...``, trained once);
* ``summary.csv``: one row per (experiment, train_set, k, modalities, condition) with
  ``n_seeds``, ``n_episodes`` (over all seeds), ``success_mean``, ``success_std``, ``strict_success_mean``,
  ``strict_success_std`` and the paper's % success-rate change,
  ``pct_change_mean``/``pct_change_std`` of 100 (condition - canonical) / canonical computed per
  seed (NaN where the seed's canonical success is 0). Standard deviations are over seeds, ddof 0
  (the authors' population std; 0 for one seed);
* ``findings.csv`` (workflow-wide only): the paper's qualitative findings judged on the per-seed
  success table, seeds as the independent units (``auginsert.aggregate.findings``): finding, paper,
  ours, holds, effect, margin.
"""

from __future__ import annotations

import pathlib
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from auginsert.aggregate.findings import findings_table
from auginsert.utils.atomic import atomic_path

KEYS = ("experiment", "train_set", "k", "modalities", "seed", "condition")
SUCCESS_COLUMNS = (*KEYS, "n_episodes", "successes", "success_rate", "strict_successes", "strict_success_rate", "model")
GROUP = ("experiment", "train_set", "k", "modalities", "condition")
SUMMARY_COLUMNS = (*GROUP, "n_seeds", "n_episodes", "success_mean", "success_std", "strict_success_mean",
                   "strict_success_std", "pct_change_mean", "pct_change_std")  # fmt: skip
CANONICAL = "canonical"
_TABLE_COLUMNS = ("train_set", "k", "modalities", "seed", "condition", "success", "strict_success")


def read_table(path: pathlib.Path) -> pd.DataFrame:
    """One evaluation CSV, checked for the columns aggregation needs."""
    try:
        table = pd.read_csv(path, keep_default_na=False)
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as err:
        raise ValueError(f"evaluation table {path} cannot be read: {err}") from err
    missing = [c for c in _TABLE_COLUMNS if c not in table.columns]
    if missing:
        raise ValueError(f"evaluation table {path} lacks columns {missing}")
    if table.empty:
        raise ValueError(f"evaluation table {path} has no episodes")
    if table["condition"].nunique() != 1:
        raise ValueError(f"evaluation table {path} mixes conditions {sorted(table['condition'].unique())}")
    return table


def success_table(runs: Sequence[Mapping]) -> pd.DataFrame:
    """The tidy success table (see the module docstring)."""
    rows = []
    for run in runs:
        for path in run["tables"]:
            table = read_table(pathlib.Path(path))
            first = table.iloc[0]
            if int(first["seed"]) != int(run["seed"]) or first["modalities"] != run["modalities"]:
                raise ValueError(f"{path}: holds model {dict(first[list(_TABLE_COLUMNS[:4])])}, expected {dict(run)}")
            successes = int(table["success"].astype(int).sum())
            strict = int(table["strict_success"].astype(int).sum())
            rows.append({
                "experiment": run["experiment"], "train_set": run["train_set"], "k": int(run["k"]),
                "modalities": run["modalities"], "seed": int(run["seed"]), "condition": first["condition"],
                "n_episodes": len(table), "successes": successes, "success_rate": successes / len(table),
                "strict_successes": strict, "strict_success_rate": strict / len(table),
                "model": f"{first['train_set']}/k{first['k']}/{first['modalities']}/seed{first['seed']}",
            })  # fmt: skip
    out = pd.DataFrame(rows, columns=SUCCESS_COLUMNS)
    dupes = out[out.duplicated(list(KEYS), keep=False)]
    if not dupes.empty:
        raise ValueError(f"aggregate: the same (experiment, model, condition) appears twice:\n{dupes}")
    return out.sort_values(list(KEYS), kind="stable").reset_index(drop=True)


def summary_table(success: pd.DataFrame) -> pd.DataFrame:
    """Mean and std over seeds of the success rate (authors' rule and strict) and of the % change from canonical."""
    model_keys = ["experiment", "train_set", "k", "modalities", "seed"]
    canonical = success[success["condition"] == CANONICAL][[*model_keys, "success_rate"]]
    per_seed = success.merge(canonical.rename(columns={"success_rate": "canonical_rate"}), on=model_keys, how="left")
    base = per_seed["canonical_rate"].to_numpy(float)  # NaN where a model has no canonical row
    with np.errstate(divide="ignore", invalid="ignore"):
        pct = 100.0 * (per_seed["success_rate"].to_numpy(float) - base) / base
    per_seed["pct_change"] = np.where(base > 0, pct, np.nan)
    grouped = per_seed.groupby(list(GROUP), sort=True)
    out = pd.DataFrame({
        "n_seeds": grouped["seed"].nunique(),
        "n_episodes": grouped["n_episodes"].sum(),
        "success_mean": grouped["success_rate"].mean(),
        "success_std": grouped["success_rate"].std(ddof=0),
        "strict_success_mean": grouped["strict_success_rate"].mean(),
        "strict_success_std": grouped["strict_success_rate"].std(ddof=0),
        "pct_change_mean": grouped["pct_change"].mean(),
        "pct_change_std": grouped["pct_change"].std(ddof=0),
    }).reset_index()  # fmt: skip
    return out[list(SUMMARY_COLUMNS)]


def write_csv(frame: pd.DataFrame, path: pathlib.Path) -> None:
    """Atomic CSV write (a kill never leaves a half table)."""
    with atomic_path(path) as tmp:
        frame.to_csv(tmp, index=False, float_format="%.6g")


def run(runs: Sequence[Mapping], success_csv: pathlib.Path, summary_csv: pathlib.Path) -> pd.DataFrame:
    """Write ``success.csv`` and ``summary.csv`` for ``runs``; returns the summary."""
    success = success_table(runs)
    summary = summary_table(success)
    write_csv(success, success_csv)
    write_csv(summary, summary_csv)
    return summary


def combine(
    success_csvs: Sequence[pathlib.Path],
    success_csv: pathlib.Path,
    summary_csv: pathlib.Path,
    findings_csv: pathlib.Path | None = None,
) -> None:
    """Concatenate per-experiment success tables into the workflow-wide pair (and the findings check)."""
    frames = [pd.read_csv(p, keep_default_na=False) for p in success_csvs]
    success = pd.concat(frames, ignore_index=True).sort_values(list(KEYS), kind="stable").reset_index(drop=True)
    summary = summary_table(success)
    write_csv(success, success_csv)
    write_csv(summary, summary_csv)
    if findings_csv is not None:
        write_csv(findings_table(success), findings_csv)

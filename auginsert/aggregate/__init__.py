"""aggregate: evaluation tables -> one tidy success table and a per-seed summary (paper §VI).

Imports neither torch nor MuJoCo (only the standard library, NumPy and pandas), so it runs
anywhere the CSVs are.

Interface:

* input: ``runs``, one mapping per (experiment, model) with ``experiment``, ``train_set``,
  ``k``, ``modalities``, ``seed`` (the experiment's view of the model), ``head`` (its model type;
  default ``perceiver_bc``), ``model`` (its run's folder; default the tables' model columns) and
  ``tables`` (the evaluation CSVs of that model, one per condition, written by ``auginsert.evaluate``);
* ``success.csv``: one row per (experiment, train_set, k, modalities, head, seed, condition)
  with ``n_episodes, successes, success_rate`` (the authors' rule: success on the step the peg
  is in even if the F/T limit trips on it), ``strict_successes, strict_success_rate`` (success
  with no F/T limit crossed on any step), ``limit_failures, limit_failure_rate`` (episodes ended
  by the force or torque limit without success), ``peak_force_n`` (mean over episodes of the
  episode's peak insertion force, N), ``success_steps`` (mean steps of the successful episodes;
  empty without one) and ``model`` (the trained run it came from: every run with k = 0 is the
  canonical-data run ``none/k0/...``, trained once);
* ``summary.csv``: one row per (experiment, train_set, k, modalities, head, condition) with
  ``n_seeds``, ``n_episodes`` (over all seeds), ``success_mean``, ``success_std``, ``strict_success_mean``,
  ``strict_success_std``, the paper's % success-rate change,
  ``pct_change_mean``/``pct_change_std`` of 100 (condition - canonical) / canonical computed per
  seed (NaN where the seed's canonical success is 0; the mean and std are over the seeds where it is
  defined, which ``pct_change_seeds`` counts), and ``limit_failure_*``, ``peak_force_*``,
  ``success_steps_*`` (mean and std over seeds of the per-seed values). Standard deviations are
  over seeds, ddof 0 (the authors' population std; 0 for one seed);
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

KEYS = ("experiment", "train_set", "k", "modalities", "head", "seed", "condition")
SUCCESS_COLUMNS = (*KEYS, "n_episodes", "successes", "success_rate", "strict_successes", "strict_success_rate",
                   "limit_failures", "limit_failure_rate", "peak_force_n", "success_steps", "model")  # fmt: skip
GROUP = ("experiment", "train_set", "k", "modalities", "head", "condition")
# per-seed column -> its summary columns' stem (mean and std over seeds)
CONTACT = {"limit_failure_rate": "limit_failure", "peak_force_n": "peak_force", "success_steps": "success_steps"}
SUMMARY_COLUMNS = (*GROUP, "n_seeds", "n_episodes", "success_mean", "success_std", "strict_success_mean",
                   "strict_success_std", "pct_change_mean", "pct_change_std", "pct_change_seeds",
                   *(f"{stem}_{stat}" for stem in CONTACT.values() for stat in ("mean", "std")))  # fmt: skip
CANONICAL = "canonical"
DEFAULT_HEAD = "perceiver_bc"  # a run mapping without ``head`` (the paper's Perceiver-IO + BC-MLP)
LIMIT_FAILURES = ("force_limit", "torque_limit")
_TABLE_COLUMNS = ("train_set", "k", "modalities", "seed", "condition", "success", "strict_success", "steps",
                  "failure", "peak_force_n")  # fmt: skip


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
            success = table["success"].astype(int).to_numpy()
            strict = int(table["strict_success"].astype(int).sum())
            limit = int(table["failure"].isin(LIMIT_FAILURES).sum())
            steps = table["steps"].astype(float).to_numpy()[success == 1]
            rows.append({
                "experiment": run["experiment"], "train_set": run["train_set"], "k": int(run["k"]),
                "modalities": run["modalities"], "head": run.get("head", DEFAULT_HEAD), "seed": int(run["seed"]),
                "condition": first["condition"], "n_episodes": len(table), "successes": int(success.sum()),
                "success_rate": success.sum() / len(table), "strict_successes": strict,
                "strict_success_rate": strict / len(table), "limit_failures": limit,
                "limit_failure_rate": limit / len(table),
                "peak_force_n": float(table["peak_force_n"].astype(float).mean()),
                "success_steps": float(steps.mean()) if len(steps) else np.nan,
                "model": run.get("model")
                or f"{first['train_set']}/k{first['k']}/{first['modalities']}/seed{first['seed']}",
            })  # fmt: skip
    out = pd.DataFrame(rows, columns=SUCCESS_COLUMNS)
    dupes = out[out.duplicated(list(KEYS), keep=False)]
    if not dupes.empty:
        raise ValueError(f"aggregate: the same (experiment, model, condition) appears twice:\n{dupes}")
    return out.sort_values(list(KEYS), kind="stable").reset_index(drop=True)


def summary_table(success: pd.DataFrame) -> pd.DataFrame:
    """Mean and std over seeds of the success rate (authors' rule and strict) and of the % change from canonical."""
    model_keys = ["experiment", "train_set", "k", "modalities", "head", "seed"]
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
        "pct_change_seeds": grouped["pct_change"].count(),  # seeds with canonical success > 0
    })  # fmt: skip
    for column, stem in CONTACT.items():
        out[f"{stem}_mean"], out[f"{stem}_std"] = grouped[column].mean(), grouped[column].std(ddof=0)
    out = out.reset_index()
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
    findings_html: pathlib.Path | None = None,
) -> None:
    """Concatenate per-experiment success tables into the workflow-wide pair (and the findings check)."""
    frames = [pd.read_csv(p, keep_default_na=False, na_values=[""]) for p in success_csvs]
    success = pd.concat(frames, ignore_index=True).sort_values(list(KEYS), kind="stable").reset_index(drop=True)
    summary = summary_table(success)
    write_csv(success, success_csv)
    write_csv(summary, summary_csv)
    if findings_csv is not None:
        write_csv(findings_table(success), findings_csv)
    if findings_html is not None:  # the report shows HTML inline; a CSV only as a download
        write_html(findings_table(success), findings_html, "The paper's findings on this run")


def write_html(frame: pd.DataFrame, path: pathlib.Path, title: str) -> None:
    """``frame`` as a self-contained HTML table (for the report), written atomically."""
    from auginsert.utils.numbers import fmt

    shown = frame.copy()
    for column in shown.select_dtypes("number"):
        shown[column] = [("" if pd.isna(v) else fmt(v, 3)) for v in shown[column]]
    style = ("body{font-family:sans-serif;font-size:13px;margin:12px}table{border-collapse:collapse}"
             "td,th{border:1px solid #ccc;padding:4px 6px;vertical-align:top;text-align:left}")  # fmt: skip
    body = shown.to_html(index=False, escape=True, border=0)
    with atomic_path(pathlib.Path(path)) as tmp:
        tmp.write_text(f"<!doctype html><meta charset='utf-8'><title>{title}</title><style>{style}</style>"
                       f"<h3>{title}</h3>{body}\n")  # fmt: skip

"""aggregate: tidy success rows, seed statistics and % change, without torch or MuJoCo."""

import csv
import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from auginsert import aggregate, evaluate


def _table(path, model, condition, successes, crossed=()):
    """An evaluation table as the evaluate stage writes it; episodes in ``crossed`` crossed a limit."""
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=evaluate.COLUMNS, lineterminator="\n")
        writer.writeheader()
        for i, s in enumerate(successes):
            over = i in crossed
            writer.writerow({**model, "condition": condition, "episode": i, "episode_seed": json.dumps([1, 4, i, 0]),
                             "success": s, "steps": 10, "failure": "" if s else "horizon",
                             "strict_success": int(s and not over), "limit_crossed": int(over),
                             "peak_force_n": 120.0 if over else 40.0, "peak_torque_nm": 1.0, "variations": "{}",
                             "initial": "{}"})  # fmt: skip
    return path


@pytest.fixture
def runs(tmp_path):
    """Two seeds of one model: canonical 4/4 (one over the force limit) and 2/4, grasp 1/4 and 0/4."""
    out = []
    for seed, (canon, grasp) in {0: ([1, 1, 1, 1], [1, 0, 0, 0]), 1: ([1, 1, 0, 0], [0, 0, 0, 0])}.items():
        model = {"train_set": "none", "k": 0, "modalities": "full", "seed": seed}
        tables = [_table(tmp_path / f"c{seed}.csv", model, "canonical", canon, crossed=(0,) if seed == 0 else ()),
                  _table(tmp_path / f"g{seed}.csv", model, "grasp_pose", grasp)]  # fmt: skip
        out.append({"experiment": "augmentations", "train_set": "base", "k": 0, "modalities": "full", "seed": seed,
                    "tables": tables})  # fmt: skip
    return out


def test_success_rows_and_seed_summary(runs, tmp_path):
    summary = aggregate.run(runs, tmp_path / "success.csv", tmp_path / "summary.csv")
    success = pd.read_csv(tmp_path / "success.csv")
    assert list(success.columns) == list(aggregate.SUCCESS_COLUMNS) and len(success) == 4
    row = success[(success.seed == 1) & (success.condition == "canonical")].iloc[0]
    assert (row.n_episodes, row.successes, row.success_rate, row.model) == (4, 2, 0.5, "none/k0/full/seed1")
    assert row.train_set == "base" and row.k == 0  # the experiment's view of the canonical-data run
    assert (row.strict_successes, row.strict_success_rate) == (2, 0.5)
    grasp = summary.set_index("condition").loc["grasp_pose"]
    assert grasp.n_seeds == 2 and grasp.success_mean == pytest.approx(0.125)
    assert grasp.success_std == pytest.approx(0.125)  # population std over seeds
    assert grasp.pct_change_mean == pytest.approx((-75.0 - 100.0) / 2)  # per seed: (0.25-1)/1, (0-0.5)/0.5
    assert grasp.pct_change_std == pytest.approx(12.5)
    canon = summary.set_index("condition").loc["canonical"]
    assert canon.pct_change_mean == 0 and canon.success_mean == pytest.approx(0.75)
    # seed 0: 4/4 by the authors' rule, 3/4 strict (one success crossed the force limit); seed 1: 2/4 both
    assert canon.strict_success_mean == pytest.approx(0.625) and canon.strict_success_std == pytest.approx(0.125)


def test_contact_columns_per_seed_and_over_seeds(runs, tmp_path):
    """Limit failures, peak force and steps to success: per seed in success.csv, mean/std in summary.csv."""
    grasp_seed0 = runs[0]["tables"][1]
    table = pd.read_csv(grasp_seed0, keep_default_na=False)
    table.loc[1, "failure"], table.loc[2, "failure"] = "force_limit", "torque_limit"  # 2 of the 3 failures
    table.loc[0, "steps"] = 30
    table.to_csv(grasp_seed0, index=False)
    for run in runs:
        run["head"], run["model"] = "perceiver_act", f"heads/perceiver_act/none/k0/full/seed{run['seed']}"
    summary = aggregate.run(runs, tmp_path / "success.csv", tmp_path / "summary.csv")
    success = pd.read_csv(tmp_path / "success.csv").set_index(["seed", "condition"])
    assert (success["head"] == "perceiver_act").all() and success.loc[(1, "grasp_pose"), "model"].startswith("heads/")
    assert success.loc[(0, "grasp_pose"), ["limit_failures", "limit_failure_rate"]].tolist() == [2, 0.5]
    assert success.loc[(0, "grasp_pose"), "success_steps"] == 30  # the one success's steps
    assert np.isnan(success.loc[(1, "grasp_pose"), "success_steps"])  # no success: undefined
    assert success.loc[(0, "canonical"), "peak_force_n"] == pytest.approx((120 + 3 * 40) / 4)
    grasp = summary.set_index("condition").loc["grasp_pose"]
    assert grasp.limit_failure_mean == pytest.approx(0.25) and grasp.limit_failure_std == pytest.approx(0.25)
    assert grasp.success_steps_mean == 30  # over the seeds that have one
    combined = tmp_path / "all_success.csv"
    aggregate.combine([tmp_path / "success.csv"], combined, tmp_path / "all_summary.csv")
    assert pd.read_csv(tmp_path / "all_summary.csv").success_steps_mean.notna().any()  # empty cells read as NaN


def test_zero_canonical_success_gives_no_percent_change(tmp_path):
    model = {"train_set": "none", "k": 0, "modalities": "full", "seed": 0}
    run = {"experiment": "e", "train_set": "none", "k": 0, "modalities": "full", "seed": 0,
           "tables": [_table(tmp_path / "c.csv", model, "canonical", [0, 0]),
                      _table(tmp_path / "g.csv", model, "grasp_pose", [1, 0])]}  # fmt: skip
    summary = aggregate.summary_table(aggregate.success_table([run]))
    assert np.isnan(summary.set_index("condition").loc["grasp_pose", "pct_change_mean"])
    assert summary.set_index("condition").loc["grasp_pose", "pct_change_seeds"] == 0


def test_percent_change_counts_the_seeds_it_averages(runs, tmp_path):
    """A seed with canonical success 0 leaves the mean, and pct_change_seeds says so."""
    canonical_seed1 = runs[1]["tables"][0]
    table = pd.read_csv(canonical_seed1, keep_default_na=False)
    table["success"] = 0
    table.to_csv(canonical_seed1, index=False)
    grasp = aggregate.run(runs, tmp_path / "s.csv", tmp_path / "m.csv").set_index("condition").loc["grasp_pose"]
    assert (grasp.n_seeds, grasp.pct_change_seeds, grasp.pct_change_mean) == (2, 1, -75.0)


def test_combine_concatenates_experiments(runs, tmp_path):
    aggregate.run(runs, tmp_path / "a/success.csv", tmp_path / "a/summary.csv")
    other = [{**r, "experiment": "canonical", "train_set": "none"} for r in runs]
    aggregate.run(other, tmp_path / "b/success.csv", tmp_path / "b/summary.csv")
    aggregate.combine([tmp_path / "a/success.csv", tmp_path / "b/success.csv"], tmp_path / "s.csv", tmp_path / "m.csv")
    assert set(pd.read_csv(tmp_path / "m.csv").experiment) == {"canonical", "augmentations"}
    assert len(pd.read_csv(tmp_path / "s.csv")) == 8


def test_combine_judges_the_findings_on_the_seeds(runs, tmp_path):
    other = [{**r, "experiment": "canonical", "train_set": "none"} for r in runs]
    aggregate.run(other, tmp_path / "b/success.csv", tmp_path / "b/summary.csv")
    aggregate.combine([tmp_path / "b/success.csv"], tmp_path / "s.csv", tmp_path / "m.csv", tmp_path / "f.csv")
    findings = pd.read_csv(tmp_path / "f.csv", keep_default_na=False)
    assert list(findings.columns) == ["finding", "paper", "ours", "holds", "effect", "margin"]
    assert findings.loc[0, "ours"] == "0.75 (2 seeds, 8 episodes)" and findings.loc[0, "holds"] == "no"


def test_bad_tables_are_named(runs, tmp_path):
    (tmp_path / "empty.csv").write_text("")
    with pytest.raises(ValueError, match="empty.csv"):
        aggregate.read_table(tmp_path / "empty.csv")
    (tmp_path / "cols.csv").write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="lacks columns"):
        aggregate.read_table(tmp_path / "cols.csv")
    runs[0]["seed"] = 5  # a table that belongs to another model
    with pytest.raises(ValueError, match="expected"):
        aggregate.success_table(runs)


def test_aggregate_and_figures_import_neither_torch_nor_mujoco():
    code = ("import sys, auginsert.aggregate, auginsert.figures; "
            "print(sorted(m for m in ('torch', 'mujoco', 'robosuite') if m in sys.modules))")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"

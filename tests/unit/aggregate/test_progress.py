"""Findings of a partial run: members with all their evaluation tables, the rest listed as missing."""

import pathlib

import pandas as pd
import pytest
import yaml

from auginsert.aggregate import progress

ROOT = pathlib.Path(__file__).resolve().parents[3]


def _write_tables(results, run_path, conditions, success):
    train_set, k, modalities, seed = run_path.split("/")
    folder = results / "evaluate" / run_path
    folder.mkdir(parents=True)
    for condition in conditions:
        pd.DataFrame({"train_set": train_set, "k": int(k[1:]), "modalities": modalities, "seed": int(seed[4:]),
                      "condition": condition, "success": [success, 1], "strict_success": [success, 1],
                      "steps": [60, 70], "failure": ["" if success else "horizon", ""], "peak_force_n": [30.0, 40.0]}
                     ).to_csv(folder / f"{condition}.csv", index=False)  # fmt: skip


def test_only_fully_evaluated_members_are_aggregated(tmp_path):
    config = yaml.safe_load((ROOT / "config/config.yaml").read_text())
    members, missing = progress.evaluated_members(config, tmp_path / "results", "smoke")
    assert members == [] and "none/k0/full/seed0" in [r.path for r in missing]
    conditions = ["canonical", "peg_hole_shape", "body_shape", "grasp_pose", "scene_appearance", "camera_pose",
                  "sensor_noise", "all_variations"]  # fmt: skip
    _write_tables(tmp_path / "results", "none/k0/full/seed0", conditions, 1)
    _write_tables(tmp_path / "results", "base/k1/full/seed0", conditions[:3], 1)  # incomplete: left out
    markdown, missing = progress.run(config, tmp_path / "results", tmp_path / "out", "smoke")
    assert "base/k1/full/seed0" in [r.path for r in missing] and "none/k0/full/seed0" not in [r.path for r in missing]
    success = pd.read_csv(tmp_path / "out/success.csv")
    assert set(success["model"]) == {"none/k0/full/seed0"} and (success["n_episodes"] == 2).all()
    findings = pd.read_csv(tmp_path / "out/findings.csv", keep_default_na=False)
    assert findings.loc[0, "holds"].startswith("within noise")  # 2 of 2: not enough episodes to call it
    assert findings.loc[3, "holds"] == "not run"
    assert "| canonical success high" in markdown


def test_nothing_evaluated_is_an_error_naming_the_folder(tmp_path):
    config = yaml.safe_load((ROOT / "config/config.yaml").read_text())
    with pytest.raises(ValueError, match="no experiment member has all its evaluation tables"):
        progress.run(config, tmp_path / "results", tmp_path / "out", "smoke")

"""scripts/lever_table.py: a lever's before/after table from train_lever.py's outputs."""

import importlib.util
import logging
import pathlib

import pandas as pd
import pytest
import yaml

from auginsert import train
from auginsert.config import TrainConfig
from auginsert.evaluate import COLUMNS
from auginsert.variations.catalog import load_catalog

ROOT = pathlib.Path(__file__).resolve().parents[2]
SPEC = importlib.util.spec_from_file_location("lever_table", ROOT / "scripts/lever_table.py")
lever_table = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(lever_table)
TINY = {"type": "perceiver_bc", "dim": 32, "heads": 4, "latents": 4, "latent_depth": 1, "head_hidden": [16, 8, 32, 16],
        "actor_hidden": [32]}  # fmt: skip


def _run(out, dataset, caplog, steps):
    catalog = load_catalog(yaml.safe_load((ROOT / "config/config.yaml").read_text())["variations"])
    entries = [e for f in catalog.train_sets["noise"] for e in catalog.factors[f].entries("train")]
    cfg = TrainConfig.from_dict({"modalities": "no_vision", "k": 1, "seed": 0, "steps": steps, "batch_size": 8,
                                 "lr": 1e-3, "eval_every": 2, "rollout_episodes": 0, "rollout_seed": 5,
                                 "rollout_envs": 2, "rollout_workers": 0, "model": TINY, "precision": "fp32",
                                 "threads": 1})  # fmt: skip
    caplog.clear()
    with caplog.at_level(logging.INFO, logger="auginsert.train.loop"):
        train.run(cfg, dataset, entries, out)
    (out / "train.log").write_text(caplog.text)  # what train_lever.py's job log holds


def test_a_row_per_run_with_its_rounds_time_and_the_held_out_conditions_all_runs_share(tiny_dataset, tmp_path,
                                                                                      caplog):  # fmt: skip
    for name, steps in (("before", 4), ("after", 2)):
        _run(tmp_path / name, tiny_dataset, caplog, steps)
    rows = [dict.fromkeys(COLUMNS, 0) | {"condition": "canonical", "success": s, "failure": f}
            for s, f in ((1, ""), (0, "force_limit"), (0, "horizon"), (1, ""))]  # fmt: skip
    for name in ("before", "after"):
        (tmp_path / name / "evaluate").mkdir()
        pd.DataFrame(rows, columns=COLUMNS).to_csv(tmp_path / name / "evaluate/canonical.csv", index=False)
    pd.DataFrame(rows, columns=COLUMNS).to_csv(tmp_path / "before/evaluate/grasp_pose.csv", index=False)
    runs = {n: lever_table.read_run(tmp_path / n) for n in ("before", "after")}
    assert runs["before"]["selected"]["step"] == 4 and runs["after"]["selected"]["step"] == 2
    s_per_step = runs["before"]["s_per_step"]  # read from the rounds' log lines (whole seconds; NaN without)
    assert s_per_step == s_per_step and 0.0 <= s_per_step < 30.0  # a number, whatever the machine's load
    text = lever_table.table(runs).splitlines()
    assert "canonical: success (F/T-limit endings)" in text[0] and "grasp_pose" not in text[0]  # shared only
    assert text[2].startswith("| before | 4 | 2: - (0, ") and "| 0.50 (0.25) | 0.500 | 0.250 |" in text[2]
    points = lever_table.curves(runs["before"])
    assert points["selection"] == []  # no rollouts in these rounds
    steps = [s for s, _ in points["valid_loss"]]
    assert steps == sorted(steps) and steps[-1] == 4 and all(v > 0 for _, v in points["valid_loss"])
    lever_table.plot(runs, tmp_path / "curves.png")
    assert (tmp_path / "curves.png").read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(SystemExit, match="metrics.jsonl"):
        lever_table.read_run(tmp_path / "missing")

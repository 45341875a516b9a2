"""The evaluate stage on a tiny trained model: one row per episode, same seed same rows, checks."""

import csv
import json
import pathlib

import pytest
import torch
import yaml

from auginsert import augment, demos, evaluate, rollout
from auginsert.config import AugmentConfig, DemosConfig, EvaluateConfig, TrainConfig
from auginsert.models import load_checkpoint
from auginsert.train import loop
from auginsert.variations.catalog import load_catalog

ROOT = pathlib.Path(__file__).resolve().parents[3]
VARIATIONS = yaml.safe_load((ROOT / "config/config.yaml").read_text())["variations"]
CATALOG = load_catalog(VARIATIONS)
TINY = {"type": "perceiver_bc", "dim": 32, "heads": 4, "latents": 4, "latent_depth": 2,
        "head_hidden": [16, 8, 32, 16], "actor_hidden": [32, 32]}  # fmt: skip
MODEL = {"train_set": "none", "k": 0, "modalities": "no_vision", "seed": 0}


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    """A tiny no-vision policy trained for 4 steps on two canonical demos."""
    out = tmp_path_factory.mktemp("evaluate")
    demos.run(DemosConfig(source="scripted", seed=2, n_train=2, n_valid=1), out / "demos.hdf5")
    aug = AugmentConfig(train_set="none", entries=(), copies=0, seed=3, max_attempts=1, shards=1)
    summary = augment.run_shard(aug, out / "demos.hdf5", 0, out / "shard.hdf5")
    augment.merge([out / "shard.hdf5"], [summary], out / "dataset.hdf5", out / "summary.json")
    cfg = TrainConfig.from_dict({
        "modalities": "no_vision", "k": 0, "seed": 0, "steps": 4, "batch_size": 8, "lr": 1e-3, "eval_every": 4,
        "rollout_episodes": 1, "rollout_seed": 5, "rollout_envs": 1, "rollout_workers": 0, "model": TINY,
        "precision": "fp32", "threads": 1})  # fmt: skip
    loop.run(cfg, out / "dataset.hdf5", [], out / "train")
    return out / "train/checkpoint.pt"


def _cfg(condition, **over):
    return EvaluateConfig.from_dict({"condition": condition, "episodes": 3, "seed": 7, "envs": 2,
                                              "precision": "fp32", "device": "cpu", **over})  # fmt: skip


def test_one_row_per_episode_with_its_variation_values(checkpoint, tmp_path, caplog):
    with caplog.at_level("INFO", logger="auginsert.evaluate"):
        result = evaluate.run(
            _cfg("grasp_pose"), checkpoint, CATALOG.condition("grasp_pose"), MODEL, tmp_path / "grasp_pose.csv"
        )
    assert "policy on cpu (" in caplog.text and "rollouts: MUJOCO_GL=" in caplog.text  # the device and renderer
    rows = evaluate.read_rows(tmp_path / "grasp_pose.csv")
    assert len(rows) == 3 == result["episodes"]
    assert [int(r["episode"]) for r in rows] == [0, 1, 2]
    for row in rows:
        assert row["condition"] == "grasp_pose" and row["modalities"] == "no_vision" and row["train_set"] == "none"
        assert int(row["steps"]) >= 1 and row["success"] in ("0", "1")
        assert (row["failure"] == "") == (row["success"] == "1")
        over = float(row["peak_force_n"]) > 100.0 or float(row["peak_torque_nm"]) > 6.0
        assert row["limit_crossed"] == str(int(over)) and float(row["peak_force_n"]) > 0.0  # the pre-load at least
        assert row["strict_success"] == str(int(row["success"] == "1" and not over))
        assert json.loads(row["episode_seed"]) == [7, 4, int(row["episode"]), 0]
        (key,) = row["variations"]  # the grasp factor's one entry, named <factor>/<entry>
        assert key.startswith("grasp_pose/") and set(row["variations"][key]) >= {"peg", "hole"}
    meta = json.loads((tmp_path / "grasp_pose.json").read_text())
    assert meta["model"] == MODEL and meta["episodes"] == 3 and meta["provenance"]["seed"] == 7
    assert meta["provenance"]["device"] == "cpu" and meta["config"]["device"] == "cpu"
    assert meta["selected"]["step"] == 4
    assert meta["strict_success_rate"] == result["strict_success_rate"] <= result["success_rate"]


def test_a_long_evaluation_logs_its_episodes_done(checkpoint, tmp_path, caplog, monkeypatch):
    monkeypatch.setattr(rollout, "PROGRESS_EVERY_S", 0.0)  # a line every step instead of every minute
    with caplog.at_level("INFO", logger="auginsert.rollout"):
        evaluate.run(_cfg("canonical"), checkpoint, CATALOG.condition("canonical"), MODEL, tmp_path / "c.csv")
    progress = [r.getMessage() for r in caplog.records if r.name == "auginsert.rollout"]
    assert progress[0].startswith("rollouts: 0 / 3 episodes done (0 successes), ")
    assert progress[-1].startswith("rollouts: 2 / 3 episodes done") and progress[-1].endswith("policy steps/s")


def test_same_seed_same_table_and_every_model_meets_the_same_episodes(checkpoint, tmp_path):
    evaluate.run(_cfg("all_variations"), checkpoint, CATALOG.condition("all_variations"), MODEL, tmp_path / "a.csv")
    evaluate.run(
        _cfg("all_variations", envs=3),
        checkpoint,
        CATALOG.condition("all_variations"),
        {**MODEL, "seed": 1},
        tmp_path / "b.csv",
    )
    evaluate.run(_cfg("all_variations"), checkpoint, CATALOG.condition("all_variations"), MODEL, tmp_path / "c.csv")
    a, b = evaluate.read_rows(tmp_path / "a.csv"), evaluate.read_rows(tmp_path / "b.csv")
    assert [r["variations"] for r in a] == [r["variations"] for r in b]  # the batch does not change episodes
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "c.csv").read_bytes()  # same config, same bytes
    assert len({json.dumps(r["variations"], sort_keys=True) for r in a}) == 3


def test_a_training_instance_in_a_stored_table_is_caught():
    condition = CATALOG.condition("peg_hole_shape")
    train_value = {"peg_hole_shape/peg_hole_shape": {"shape": "key"}}
    with pytest.raises(AssertionError, match="peg_hole_shape"):
        evaluate.check_rows(condition, [{"condition": "peg_hole_shape", "variations": train_value}])
    evaluate.check_rows(condition, [{"condition": "peg_hole_shape",
                                   "variations": {"peg_hole_shape/peg_hole_shape": {"shape": "arrow"}}}])  # fmt: skip


def test_bad_checkpoints_are_refused_by_name(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.pt"):
        load_checkpoint(tmp_path / "missing.pt")
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="junk.pt"):
        load_checkpoint(tmp_path / "junk.pt")
    torch.save({"model": {}}, tmp_path / "partial.pt")
    with pytest.raises(ValueError, match="lacks"):
        load_checkpoint(tmp_path / "partial.pt")


def test_an_unknown_condition_or_bad_config_is_refused(checkpoint, tmp_path):
    with pytest.raises(KeyError, match="unknown evaluation condition"):
        CATALOG.condition("grasp")
    with pytest.raises(ValueError, match="condition 'canonical' given for evaluate.condition 'grasp_pose'"):
        evaluate.run(_cfg("grasp_pose"), checkpoint, CATALOG.condition("canonical"), MODEL, tmp_path / "x.csv")
    with pytest.raises(ValueError, match="unknown key"):
        EvaluateConfig.from_dict({"condition": "canonical", "episode": 3, "seed": 0})
    assert not (tmp_path / "x.csv").exists()


def test_a_table_with_foreign_columns_is_refused(tmp_path):
    path = tmp_path / "t.csv"
    with open(path, "w", newline="") as f:
        csv.writer(f).writerows([["a", "b"], [1, 2]])
    with pytest.raises(ValueError, match="not an evaluation table"):
        evaluate.read_rows(path)


def test_videos_on_a_switch(checkpoint, tmp_path):
    from PIL import Image

    cfg = _cfg("camera_pose", episodes=1, videos=1, video_every=10)
    evaluate.run(
        cfg, checkpoint, CATALOG.condition("camera_pose"), MODEL, tmp_path / "camera_pose.csv", tmp_path / "videos"
    )
    (gif,) = (tmp_path / "videos").glob("*.gif")
    with Image.open(gif) as clip:
        assert clip.n_frames >= 2 and clip.size == (320 + 252, 240)  # wrist view scaled x3 | front view


def test_one_job_for_several_conditions_writes_the_tables_each_alone_writes(checkpoint, tmp_path):
    # structural variations first, so the canonical and noise episodes after them run in envs that
    # compiled other shapes and bodies: the tables must still be the ones a fresh job writes
    names = ["peg_hole_shape", "body_shape", "canonical", "sensor_noise", "all_variations"]
    results = evaluate.run_conditions(_cfg("canonical"), checkpoint, [CATALOG.condition(c) for c in names], MODEL,
                                      [tmp_path / "model" / f"{c}.csv" for c in names])  # fmt: skip
    assert list(results) == names
    for c in names:
        alone = evaluate.run(_cfg(c), checkpoint, CATALOG.condition(c), MODEL, tmp_path / "alone" / f"{c}.csv")
        assert results[c] == alone
        assert (tmp_path / "model" / f"{c}.csv").read_bytes() == (tmp_path / "alone" / f"{c}.csv").read_bytes(), c
        meta = json.loads((tmp_path / "model" / f"{c}.json").read_text())
        assert meta["config"]["condition"] == c and meta["episodes"] == 3


def test_several_conditions_need_one_table_each(checkpoint, tmp_path):
    with pytest.raises(ValueError, match="2 conditions for 1 tables"):
        evaluate.run_conditions(_cfg("canonical"), checkpoint, [CATALOG.condition("canonical"),
                                CATALOG.condition("grasp_pose")], MODEL, [tmp_path / "a.csv"])  # fmt: skip
    assert not (tmp_path / "a.csv").exists()


TINY_DIFFUSION = {"type": "perceiver_diffusion", "dim": 32, "heads": 4, "latents": 4, "latent_depth": 1,
                  "head_hidden": [16, 8, 32, 16], "down_dims": [16, 32], "groups": 4, "step_embed": 16,
                  "horizon": 4, "action_steps": 2}  # fmt: skip


TINY_ACT = {"type": "perceiver_act", "dim": 32, "heads": 4, "latents": 4, "latent_depth": 1,
            "head_hidden": [16, 8, 32, 16], "horizon": 6, "action_steps": 6, "cvae_layers": 1}  # fmt: skip


@pytest.mark.parametrize("head", [TINY_DIFFUSION, TINY_ACT], ids=lambda h: h["type"])
def test_a_chunking_head_evaluates_the_same_alone_or_beside_other_conditions(checkpoint, tmp_path, head):
    # a 4-step run of the head on the fixture's dataset (the BC checkpoint's folder holds it)
    cfg = TrainConfig.from_dict({
        "modalities": "no_vision", "k": 0, "seed": 0, "steps": 4, "batch_size": 8, "lr": 1e-3, "eval_every": 4,
        "rollout_episodes": 1, "rollout_seed": 5, "rollout_envs": 1, "rollout_workers": 0, "model": head,
        "precision": "fp32", "threads": 1})  # fmt: skip
    loop.run(cfg, checkpoint.parents[1] / "dataset.hdf5", [], tmp_path / "train")
    chunked = tmp_path / "train/checkpoint.pt"
    names = ["body_shape", "sensor_noise"]
    evaluate.run_conditions(_cfg("canonical"), chunked, [CATALOG.condition(c) for c in names], MODEL,
                            [tmp_path / "model" / f"{c}.csv" for c in names])  # fmt: skip
    for c in names:
        evaluate.run(_cfg(c), chunked, CATALOG.condition(c), MODEL, tmp_path / "alone" / f"{c}.csv")
        assert (tmp_path / "model" / f"{c}.csv").read_bytes() == (tmp_path / "alone" / f"{c}.csv").read_bytes(), c
    rows = evaluate.read_rows(tmp_path / "model/sensor_noise.csv")
    assert len(rows) == 3 and all(float(r["peak_force_n"]) > 0 for r in rows)
    cfg_video = _cfg("camera_pose", episodes=1, videos=1, video_every=20)
    evaluate.run(cfg_video, chunked, CATALOG.condition("camera_pose"), MODEL, tmp_path / "cp.csv", tmp_path / "v")
    assert len(list((tmp_path / "v").glob("*.gif"))) == 1


def test_the_benchmark_of_a_workflow_checkpoint_is_its_evaluation(checkpoint, tmp_path):
    """The same episodes and the same actions through the policy protocol: the same rows."""
    from auginsert import benchmark

    evaluate.run(_cfg("grasp_pose"), checkpoint, CATALOG.condition("grasp_pose"), MODEL, tmp_path / "e.csv")
    cfg = benchmark.BenchmarkConfig(policy="auginsert.benchmark.examples:workflow_checkpoint",
                                    kwargs={"path": str(checkpoint)}, name="none", conditions=("grasp_pose",),
                                    episodes=3, seed=7, envs=2)  # fmt: skip
    benchmark.run(cfg, VARIATIONS, tmp_path / "b")
    ours, theirs = evaluate.read_rows(tmp_path / "e.csv"), evaluate.read_rows(tmp_path / "b/grasp_pose.csv")
    assert ours == theirs

"""benchmark: a policy written outside the repo, on the evaluation's episodes and tables; every bad
input named (the simulator runs for real, without cameras: the policies here see no image)."""

import dataclasses
import json
import logging
import pathlib
import textwrap

import numpy as np
import pandas as pd
import pytest
import yaml

from auginsert import benchmark, evaluate
from auginsert.benchmark.__main__ import main
from auginsert.rollout import INVALID_ACTION, PRIVILEGED_KEYS, plan_episodes
from auginsert.variations.catalog import load_catalog

ROOT = pathlib.Path(__file__).resolve().parents[3]
CONFIG = yaml.safe_load((ROOT / "config/config.yaml").read_text())
OUTSIDE = """
import numpy as np

import os
import pathlib
import signal
import time

SEEN, RESETS, SEEDS = [], [], []
FLAKY = [True]  # "flaky": the second condition raises while this holds


class Mine:
    def __init__(self, gain=1.0, mode="ok"):
        self.gain, self.mode = gain, mode

    def reset(self, episode, seed=None):
        RESETS.append(episode)
        SEEDS.append(seed)

    def act(self, observations, episodes):
        SEEN.append(sorted(observations))
        b = len(episodes)
        if self.mode == "flaky" and FLAKY[0] and RESETS.count(0) > 1:
            raise RuntimeError("flaky policy broke in the second condition")
        if self.mode == "hang":
            time.sleep(30)
        if self.mode == "tensor":
            import torch

            return torch.zeros((b, 3), device="meta")  # numpy cannot read it, as a CUDA tensor
        if self.mode == "kill_worker" and len(SEEN) == 3:
            for pid in os.listdir("/proc"):
                if pid.isdigit():
                    try:
                        cmd = pathlib.Path(f"/proc/{pid}/cmdline").read_bytes()
                    except OSError:
                        continue
                    if b"auginsert.rollout.worker" in cmd:
                        os.kill(int(pid), signal.SIGKILL)
            time.sleep(0.5)
        if self.mode == "shape":
            return np.zeros((b, 2))
        if self.mode == "dtype":
            return np.array([["a", "b", "c"]] * b)
        if self.mode == "range":
            return np.full((b, 3), 3.0)
        if self.mode == "raise":
            raise RuntimeError("my policy broke")
        if self.mode == "nan":
            out = np.zeros((b, 3))
            out[[e % 2 == 0 for e in episodes]] = np.nan  # even episodes get NaN on their first step
            return out
        return np.tile([0.0, self.gain, 0.0], (b, 1))  # push straight in (world +y)


def make(**kwargs):
    return Mine(**kwargs)


class Queued:
    # one action queue for the whole batch, cleared by reset (as LeRobot's ACT and Diffusion keep
    # theirs); each queued action is tagged with the episodes of the call that filled it

    modalities = "no_vision"

    def __init__(self):
        self.queue, self.mixed = [], []

    def reset(self, episode):
        self.queue = []

    def act(self, observations, episodes):
        if not self.queue:
            self.queue = [list(episodes)] * 4  # a chunk of 4 steps for the rows of this call
        tags = self.queue.pop(0)
        self.mixed.append(tags != list(episodes))
        return np.tile([0.0, 1.0, 0.0], (len(episodes), 1))


QUEUED = []


def queued():
    QUEUED.append(Queued())
    return QUEUED[-1]


def broken():
    raise ValueError("no weights at /nowhere")
"""


@pytest.fixture()
def outside(tmp_path, monkeypatch):
    """A policy module written outside the repo, importable as ``my_lab.policies``."""
    package = tmp_path / "lab" / "my_lab"
    package.mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "policies.py").write_text(textwrap.dedent(OUTSIDE))
    monkeypatch.syspath_prepend(str(tmp_path / "lab"))
    import importlib

    module = importlib.import_module("my_lab.policies")
    module.SEEN.clear()
    module.RESETS.clear()
    module.SEEDS.clear()
    module.FLAKY[0] = True
    module.QUEUED.clear()
    yield module
    import sys

    for name in [m for m in sys.modules if m.startswith("my_lab")]:
        del sys.modules[name]


def _cfg(**over):
    base = {"policy": "my_lab.policies:make", "modalities": "no_vision", "conditions": ("canonical",), "episodes": 3,
            "envs": 2, "seed": CONFIG["evaluate"]["seed"]}  # fmt: skip
    return benchmark.BenchmarkConfig(**{**base, **over})


def test_an_outside_policy_meets_the_evaluations_episodes_and_sees_only_its_keys(outside, tmp_path):
    out = tmp_path / "mine"
    benchmark.run(_cfg(kwargs={"gain": 1.0}, name="mine", conditions=("grasp_pose",)), CONFIG["variations"], out)
    assert {tuple(k) for k in outside.SEEN} == {("ft_history", "proprio")}  # no image, no state
    assert outside.RESETS == [0, 1, 2, 0, 1, 2]  # canonical (always run: gaps are to it), then grasp_pose
    catalog = load_catalog(CONFIG["variations"])
    for condition in ("canonical", "grasp_pose"):
        rows = evaluate.read_rows(out / f"{condition}.csv")
        plan = plan_episodes(catalog.condition(condition).variation_set(), CONFIG["evaluate"]["seed"], "evaluate", 3)
        assert [r["variations"] for r in rows] == [json.loads(json.dumps(v)) for v, _ in plan]  # the same episodes
        assert {r["train_set"] for r in rows} == {"mine"} and {r["modalities"] for r in rows} == {"no_vision"}
        meta = json.loads((out / f"{condition}.json").read_text())
        assert meta["benchmark"]["kwargs"] == {"gain": 1.0} and meta["benchmark"]["privileged"] is False
    gaps = pd.read_csv(out / "gaps.csv")
    assert list(gaps.condition) == ["canonical", "grasp_pose"] and gaps.margin.notna().tolist() == [False, True]
    summary = (out / "summary.md").read_text()
    assert "| grasp_pose |" in summary and (out / "benchmark.png").stat().st_size > 5000
    with pytest.raises(FileExistsError, match="already holds tables"):
        benchmark.run(_cfg(), CONFIG["variations"], out)  # nothing computed is overwritten silently


def test_the_privileged_reference_sees_the_state_and_says_so(tmp_path):
    out = tmp_path / "ref"
    cfg = _cfg(policy="auginsert.benchmark.examples:privileged_scripted", modalities="", episodes=2)
    with pytest.raises(benchmark.PolicyError, match="declares privileged = True .* --privileged"):
        benchmark.run(cfg, CONFIG["variations"], out)  # one rule: the caller declares it, command and config alike
    cfg = dataclasses.replace(cfg, privileged=True)
    result = benchmark.run(cfg, CONFIG["variations"], out)
    assert result["canonical"]["success"] == 1.0  # the demonstrator, on the truth
    success = pd.read_csv(out / "success.csv")
    assert set(success["head"]) == {"privileged_scripted (privileged)"}
    assert "privileged" in (out / "summary.md").read_text().splitlines()[0]
    assert json.loads((out / "canonical.json").read_text())["benchmark"]["privileged"] is True


def test_a_nan_action_fails_its_episode_and_the_run_goes_on(outside, tmp_path, caplog):
    out = tmp_path / "nan"
    with caplog.at_level(logging.WARNING, logger="auginsert.benchmark"):
        benchmark.run(_cfg(kwargs={"mode": "nan"}), CONFIG["variations"], out)
    rows = evaluate.read_rows(out / "canonical.csv")
    assert [r["failure"] for r in rows] == [INVALID_ACTION, "horizon", INVALID_ACTION]
    assert [int(r["steps"]) for r in rows] == [0, 200, 0] and "not finite" in caplog.text
    assert json.loads((out / "canonical.json").read_text())["invalid_action_rows"] == 2


@pytest.mark.parametrize("mode, message", [
    ("shape", r"actions of shape \(2, 2\), expected \(2, 3\)"),
    ("dtype", "actions of dtype <U1, expected floats"),
    ("range", r"an action of magnitude 3; actions are in \[-1, 1\]"),
    ("raise", r"raised in act\(\): RuntimeError: my policy broke"),
    ("tensor", r"act\(\) returned a torch.Tensor that is not an array .* \.cpu\(\)\.numpy\(\)"),
    ("hang", r"policy 'make': act\(\) did not return within 1 s"),
])  # fmt: skip
def test_a_wrong_action_or_a_raising_or_hanging_policy_is_named(outside, tmp_path, caplog, mode, message):
    with (
        caplog.at_level(logging.ERROR, logger="auginsert.benchmark"),
        pytest.raises(benchmark.PolicyError, match=message),
    ):
        cfg = _cfg(kwargs={"mode": mode}, out_of_range="refuse", timeout_s=1.0 if mode == "hang" else 60.0)
        benchmark.run(cfg, CONFIG["variations"], tmp_path / mode)
    if mode == "raise":
        assert "Traceback" in caplog.text and "my policy broke" in caplog.text
    assert not (tmp_path / mode).exists()  # no result for a rerun to refuse


def test_out_of_range_actions_are_clipped_and_counted(outside, tmp_path):
    out = tmp_path / "clip"
    benchmark.run(_cfg(kwargs={"mode": "range"}, episodes=2), CONFIG["variations"], out)
    gaps = pd.read_csv(out / "gaps.csv")
    meta = json.loads((out / "canonical.json").read_text())
    steps = sum(int(r["steps"]) for r in evaluate.read_rows(out / "canonical.csv"))
    assert meta["clipped_action_rows"] == steps == int(gaps.clipped_action_rows[0]) and steps > 0
    assert int(gaps.invalid_action_rows[0]) == 0
    assert f"| 0 / {steps} |" in (out / "summary.md").read_text()


def test_a_failed_run_leaves_no_result_and_the_rerun_keeps_what_it_finished(outside, tmp_path, caplog):
    out = tmp_path / "flaky"
    cfg = _cfg(kwargs={"mode": "flaky"}, conditions=("canonical", "grasp_pose"), episodes=2)
    with pytest.raises(benchmark.PolicyError, match="flaky policy broke"):
        benchmark.run(cfg, CONFIG["variations"], out)
    assert not out.exists() and (tmp_path / "flaky.partial" / "canonical.csv").exists()
    first = (tmp_path / "flaky.partial" / "canonical.csv").read_bytes()
    outside.FLAKY[0] = False
    outside.RESETS.clear()
    with caplog.at_level(logging.INFO, logger="auginsert.benchmark"):
        benchmark.run(cfg, CONFIG["variations"], out)
    assert "kept from an earlier run" in caplog.text and outside.RESETS == [0, 1]  # grasp_pose only
    assert (out / "canonical.csv").read_bytes() == first and (out / "grasp_pose.csv").exists()
    assert not (tmp_path / "flaky.partial").exists()


def test_each_episode_gets_its_own_policy_seed_whatever_the_batch(outside, tmp_path):
    for envs in (1, 3):
        outside.SEEDS.clear()
        benchmark.run(_cfg(envs=envs, episodes=3), CONFIG["variations"], tmp_path / f"b{envs}")
        seeds = list(outside.SEEDS)
        assert seeds == [benchmark.policy_seed(CONFIG["evaluate"]["seed"], "canonical", e) for e in range(3)]
    assert len(set(seeds)) == 3


def test_with_one_env_a_batch_level_action_queue_cannot_mix_episodes(outside, tmp_path):
    """The batch: one row per env; a finished env starts the next pending episode in its row and B
    shrinks at a condition's tail, so a policy whose state is one per batch runs with envs 1
    (docs/benchmark.md): B = 1 on every call, and reset before each episode's first action."""
    benchmark.run(_cfg(policy="my_lab.policies:queued", envs=1, episodes=3), CONFIG["variations"], tmp_path / "one")
    policy = outside.QUEUED[-1]
    assert len(policy.mixed) == sum(int(r["steps"]) for r in evaluate.read_rows(tmp_path / "one" / "canonical.csv"))
    assert not any(policy.mixed)  # every queued action was filled by the episode it is used in


def test_a_rollout_worker_that_dies_is_named(outside, tmp_path):
    from auginsert.rollout import RolloutError

    with pytest.raises(RolloutError, match=r"rollout worker 0 \(pid \d+\) died: exit code -9"):
        benchmark.run(_cfg(kwargs={"mode": "kill_worker"}, workers=1), CONFIG["variations"], tmp_path / "w")


@pytest.mark.parametrize("spec, message", [
    ("my_lab.nothing:make", "module 'my_lab.nothing' does not import: ModuleNotFoundError"),
    ("my_lab.policies:nope", "module 'my_lab.policies' has no 'nope'"),
    ("my_lab.policies", "expected 'package.module:factory'"),
    ("my_lab.policies:broken", "the factory raised ValueError: no weights at /nowhere"),
])  # fmt: skip
def test_a_factory_that_does_not_import_or_fails_is_named(outside, spec, message):
    with pytest.raises(benchmark.PolicyError, match=message):
        benchmark.build(spec)


def test_the_command_writes_the_summary_and_names_bad_input(outside, tmp_path, capsys):
    cfg = tmp_path / "config.yaml"
    cfg.write_text(yaml.safe_dump(CONFIG))
    args = ["--policy", "my_lab.policies:make", "--modalities", "no_vision", "--conditions", "canonical",
            "--episodes", "2", "--envs", "2", "--config", str(cfg)]  # fmt: skip
    assert main([*args, "--out", str(tmp_path / "a")]) == 0
    assert "| canonical | " in capsys.readouterr().out
    assert main([*args, "--out", str(tmp_path / "a")]) == 2  # refuses to overwrite
    assert "already holds tables" in capsys.readouterr().err
    assert main([*args, "--out", str(tmp_path / "b"), "--kwargs", '{"mode": "shape"}']) == 2
    assert "actions of shape" in capsys.readouterr().err
    assert main([*args, "--out", str(tmp_path / "c"), "--conditions", "gravity"]) == 2
    assert "unknown condition(s) ['gravity']" in capsys.readouterr().err
    assert not (tmp_path / "c").exists()


def test_privileged_keys_are_only_the_declared_ones():
    wrapped = benchmark.ProtocolPolicy(object(), "x", ("proprio",), privileged=True)
    assert wrapped.keys == ("proprio", *PRIVILEGED_KEYS)
    assert np.array_equal(wrapped.check([[0.5, -1.0, 1.0]], 1), [[0.5, -1.0, 1.0]])


def test_videos_are_the_evaluations_clips(tmp_path):
    out = tmp_path / "still"
    cfg = _cfg(policy="auginsert.benchmark.examples:hold_still", episodes=1, envs=1, videos=1, video_every=50)
    benchmark.run(cfg, CONFIG["variations"], out)
    gif = out / "videos" / "canonical" / "episode000.gif"
    assert gif.exists() and gif.read_bytes()[:6] == b"GIF89a"
    with pytest.raises(ValueError, match="videos of a privileged policy"):
        benchmark.run(dataclasses.replace(cfg, privileged=True), CONFIG["variations"], tmp_path / "ref")

"""benchmark: a policy written outside the repo, on the evaluation's episodes and tables; every bad
input named (the simulator runs for real, without cameras: the policies here see no image)."""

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

SEEN, RESETS = [], []


class Mine:
    def __init__(self, gain=1.0, mode="ok"):
        self.gain, self.mode = gain, mode

    def reset(self, episode):
        RESETS.append(episode)

    def act(self, observations, episodes):
        SEEN.append(sorted(observations))
        b = len(episodes)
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
])  # fmt: skip
def test_a_wrong_action_or_a_raising_policy_is_named(outside, tmp_path, caplog, mode, message):
    with (
        caplog.at_level(logging.ERROR, logger="auginsert.benchmark"),
        pytest.raises(benchmark.PolicyError, match=message),
    ):
        benchmark.run(_cfg(kwargs={"mode": mode}), CONFIG["variations"], tmp_path / mode)
    if mode == "raise":
        assert "Traceback" in caplog.text and "my policy broke" in caplog.text
    assert not list((tmp_path / mode).glob("*.csv"))  # no partial table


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

"""Rollout workers: one that exits before it connects, or never connects, is named (no wait for ever)."""

import pytest

from auginsert import rollout


def test_a_worker_that_exits_before_connecting_is_named(monkeypatch):
    monkeypatch.setattr(rollout, "WORKER_MODULE", "auginsert.no_such_worker")  # python -m fails at once
    with pytest.raises(rollout.RolloutError, match=r"exited with code 1 before it connected"):
        rollout.RolloutRunner([], n_envs=1, workers=1, use_images=False)


def test_a_worker_that_never_connects_times_out(monkeypatch, tmp_path):
    (tmp_path / "sleepy_worker.py").write_text("import time\ntime.sleep(60)\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    monkeypatch.setattr(rollout, "WORKER_MODULE", "sleepy_worker")
    monkeypatch.setattr(rollout, "WORKER_START_TIMEOUT_S", 1.0)
    with pytest.raises(rollout.RolloutError, match=r"did not connect within 1.0 s"):
        rollout.RolloutRunner([], n_envs=1, workers=1, use_images=False)

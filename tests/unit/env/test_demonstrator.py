"""The scripted demonstrator succeeds like a careful teleoperator, in contact, and proves every peg fits its hole."""

import itertools

import numpy as np
import pytest

from auginsert.env import Structure
from auginsert.env.demonstrator import DemonstratorParams, ScriptedDemonstrator, run_episode
from auginsert.env.objects import SHAPES

PEG_BODIES = ["cube", "cylinder", "octagonal", "cube-thin", "cylinder-thin", "octagonal-thin"]
HOLE_BODIES = ["cube", "cylinder", "octagonal"]


def test_canonical_demos_succeed_in_contact(env_noimg):
    results = [run_episode(env_noimg, np.random.default_rng(seed)) for seed in range(12)]
    assert all(r["strict_success"] for r in results), [(r["failure"], r["steps"]) for r in results]
    assert all(10 < r["steps"] < 80 for r in results)
    assert all(np.abs(r["actions"]).max() <= 1.0 for r in results)
    steps = np.array([r["steps"] for r in results])
    contact = np.sum([r["contact"] * r["steps"] for r in results]) / steps.sum()
    assert contact >= 0.5  # the paper's task stays in contact for most of its duration (issue 14)


def test_insertion_command_is_smooth_in_the_lateral_error():
    """No jump of the push when the lateral error crosses a threshold, and no state but the last pose."""
    hole_rot, ft = np.eye(3), np.zeros(12)
    pushes = []
    for err in np.linspace(0.0, 0.01, 401):  # 25 um steps, across both alignment thresholds
        demo = ScriptedDemonstrator()
        pose = np.array([err, 0.09, 0.0])
        demo.act(pose, hole_rot, ft)  # the same pose twice: the peg is at rest
        pushes.append(-demo.act(pose, hole_rot, ft)[1])
    pushes = np.array(pushes)
    params = DemonstratorParams()
    assert pushes[0] == pytest.approx(params.push_speed) and pushes[-1] == pytest.approx(0.0)
    assert np.abs(np.diff(pushes)).max() < 0.02


def test_demonstrator_is_deterministic(env_noimg):
    a = run_episode(env_noimg, np.random.default_rng(7))["actions"]
    b = run_episode(env_noimg, np.random.default_rng(7))["actions"]
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("shape", sorted(SHAPES))
def test_every_shape_mates_in_every_body_pairing(env_noimg, shape):
    try:
        for k, (peg_body, hole_body) in enumerate(itertools.product(PEG_BODIES, HOLE_BODIES)):
            env_noimg.set_structure(Structure(shape=shape, peg_body=peg_body, hole_body=hole_body))
            result = run_episode(env_noimg, np.random.default_rng(k))
            assert result["strict_success"], (shape, peg_body, hole_body, result["failure"], result["steps"])
    finally:
        env_noimg.set_structure(Structure())

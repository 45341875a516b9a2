"""The scripted demonstrator succeeds like a careful teleoperator and proves every peg fits its hole."""

import itertools

import numpy as np
import pytest

from auginsert.env import Structure
from auginsert.env.demonstrator import run_episode
from auginsert.env.objects import SHAPES

PEG_BODIES = ["cube", "cylinder", "octagonal", "cube-thin", "cylinder-thin", "octagonal-thin"]
HOLE_BODIES = ["cube", "cylinder", "octagonal"]


def test_canonical_demos_succeed(env_noimg):
    results = [run_episode(env_noimg, np.random.default_rng(seed)) for seed in range(12)]
    assert all(r["success"] for r in results), [(r["failure"], r["steps"]) for r in results]
    assert all(10 < r["steps"] < 80 for r in results)
    assert all(np.abs(r["actions"]).max() <= 1.0 for r in results)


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
            assert result["success"], (shape, peg_body, hole_body, result["failure"], result["steps"])
    finally:
        env_noimg.set_structure(Structure())

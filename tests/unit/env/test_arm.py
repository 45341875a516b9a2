"""The arms' Cartesian spring-damper: the authors' measured stiffness and settling."""

import mujoco
import numpy as np
import pytest

from auginsert.env import InitialCondition, constants
from auginsert.env.model import authors_settle_s, settle_time_s, settling_damping


def test_the_authors_osc_settles_to_90_percent_in_14_to_15_steps():
    assert 14 <= authors_settle_s() * constants.CONTROL_HZ <= 15


@pytest.mark.parametrize(("k", "mass"), [(4200.0, 30.0), (8000.0, 194.0), (810.0, 41.0)])
def test_settling_damping_matches_the_target_or_is_critical(k, mass):
    damping = settling_damping(k, mass, authors_settle_s())
    critical = 2.0 * np.sqrt(k * mass)
    assert damping >= critical
    if damping > critical:
        assert settle_time_s(k, mass, damping) == pytest.approx(authors_settle_s(), abs=1e-3)
    else:  # too soft for its mass: even critical damping settles later
        assert settle_time_s(k, mass, critical) > authors_settle_s()


@pytest.mark.parametrize(("name", "axis", "expected_n_m"), [("peg", 0, 4200.0), ("hole", 2, 810.0), ("peg", 1, 8000.0)])
def test_held_object_stiffness_out_of_contact(env_noimg, name, axis, expected_n_m):
    env_noimg.reset(InitialCondition((0.0, 0.005, 0.0), (0.5, 0.5, 0.5)))
    env_noimg.shift_target("peg", [0.0, -0.03, 0.0])
    env_noimg.shift_target("hole", [0.0, 0.03, 0.0])
    for _ in range(40):
        env_noimg.step(np.zeros(3))
    body = mujoco.mj_name2id(env_noimg.mj_model, mujoco.mjtObj.mjOBJ_BODY, name)
    start = env_noimg.object_pose(name)[axis]
    env_noimg.mj_data.xfrc_applied[body, axis] = 10.0
    try:
        moved = []
        for _ in range(40):  # 2 s
            env_noimg.step(np.zeros(3))
            moved.append(env_noimg.object_pose(name)[axis] - start)
    finally:
        env_noimg.mj_data.xfrc_applied[body] = 0.0
    moved = np.array(moved)
    assert 10.0 / moved[-1] == pytest.approx(expected_n_m, rel=0.05)
    assert moved.max() <= moved[-1] * 1.005  # overdamped: no overshoot
    assert 13 <= np.argmax(moved >= 0.9 * moved[-1]) + 1 <= 21  # authors: 14-15 steps; z is slower (README)

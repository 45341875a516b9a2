"""Envs of one process share a render context per structure; pictures equal unshared ones."""

import numpy as np

from auginsert.env import InitialCondition, make_env
from auginsert.env.render import _SHARED, MultiCameraRenderer

START = InitialCondition((0.02, 0.001, -0.02), (0.4, 0.5, 0.6))


def test_shared_context_renders_like_an_own_one():
    a, b = make_env(seed=0), make_env(seed=1)
    try:
        assert a.renderer_wrist._con is b.renderer_wrist._con  # one context for the canonical structure
        b.mj_model.mat_rgba[:] = [0.9, 0.1, 0.1, 1.0]  # edits of one copy must not leak into the other
        obs_a, obs_b = a.reset(START), b.reset(START)
        own = MultiCameraRenderer(a.mj_model, a.renderer_wrist.cameras, 84, 84)
        try:
            views = (obs_a["left_wrist_rgb"], obs_a["right_wrist_rgb"])
            for mine, shared in zip(own.render(a.mj_data), views, strict=True):
                np.testing.assert_array_equal(mine, shared)
        finally:
            own.close()
        assert not np.array_equal(obs_a["left_wrist_rgb"], obs_b["left_wrist_rgb"])
    finally:
        key = a.renderer_wrist._key
        users = _SHARED[key][1]  # a, b and any env another test holds
        a.close()
        assert _SHARED[key][1] == users - 1
        b.close()
    assert _SHARED[key][1] == users - 2 if users > 2 else key not in _SHARED  # freed with its last user


def test_switching_structures_in_one_gl_context_keeps_pictures():
    from auginsert.env.model import Structure

    env = make_env(seed=0)
    try:
        first = env.reset(START)["left_wrist_rgb"]
        env.set_structure(Structure(shape="cross", peg_body="cylinder", hole_body="cylinder"))
        other = env.reset(START)["left_wrist_rgb"]
        env.set_structure(Structure())
        again = env.reset(START)["left_wrist_rgb"]
    finally:
        env.close()
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first, other)

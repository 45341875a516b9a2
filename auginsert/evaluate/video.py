"""Rollout clips: left wrist view beside the front view, as animated GIFs (Pillow, no codec needed)."""

from __future__ import annotations

import pathlib
from collections.abc import Mapping, Sequence

import mujoco
import numpy as np
from PIL import Image

from auginsert.env import constants as const
from auginsert.env import make_env
from auginsert.variations.base import VariationSet

FRONT_SIZE = (240, 320)  # (H, W)
FPS = 20
TINT = {True: np.array([0, 200, 0]), False: np.array([220, 0, 0])}
# A free camera in front of the insertion point, close enough to see the peg enter the hole.
FRONT_CAMERA = {"distance": 0.45, "azimuth": 180.0, "elevation": -20.0}


def front_camera() -> mujoco.MjvCamera:
    """The free camera of the clips' front view (``FRONT_CAMERA``, looking at the insertion point)."""
    cam = mujoco.MjvCamera()
    cam.lookat[:] = const.INSERTION_POINT
    cam.distance, cam.azimuth, cam.elevation = (FRONT_CAMERA[k] for k in ("distance", "azimuth", "elevation"))
    return cam


def _frame(wrist: np.ndarray, front: np.ndarray) -> np.ndarray:
    """Wrist view scaled to the front view's height, side by side."""
    scale = FRONT_SIZE[0] // wrist.shape[0] + 1
    big = np.repeat(np.repeat(wrist, scale, 0), scale, 1)[: FRONT_SIZE[0]]
    return np.concatenate([big, front], axis=1)


def record(policy, entries: Sequence[Mapping], plan: Sequence, out_dir: pathlib.Path, every: int) -> list[pathlib.Path]:
    """Roll ``policy`` (batch of one) over ``plan``'s episodes in this process; one GIF per episode."""
    out_dir.mkdir(parents=True, exist_ok=True)
    env = make_env(use_images=True)
    varset = VariationSet.from_entries("video", entries)
    paths = []
    for i, (values, initial) in enumerate(plan):
        varset.apply(env, values)
        obs = env.reset(initial)
        renderer, cam = mujoco.Renderer(env.mj_model, *FRONT_SIZE), front_camera()

        def front(renderer=renderer, cam=cam) -> np.ndarray:
            renderer.update_scene(env.mj_data, cam)
            return renderer.render()

        frames, done, t, info = [], False, 0, {"success": False}
        while not done:
            if t % every == 0:
                frames.append(_frame(obs["left_wrist_rgb"], front()))
            action = policy.act({k: v[None] for k, v in obs.items()}, [i], [t])[0]
            obs, _, done, info = env.step(action)
            t += 1
        last = _frame(obs["left_wrist_rgb"], front()).astype(np.float32)
        frames.append((0.6 * last + 0.4 * TINT[bool(info["success"])]).astype(np.uint8))
        renderer.close()
        path = out_dir / f"episode{i:03d}.gif"
        images = [Image.fromarray(f) for f in frames]
        durations = [1000 // FPS] * (len(images) - 1) + [1000]
        images[0].save(path, save_all=True, append_images=images[1:], duration=durations, loop=0)
        paths.append(path)
    env.close()
    return paths

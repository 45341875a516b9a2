"""Rollout clips: left wrist view beside the front view, as animated GIFs (Pillow, no codec needed)."""

from __future__ import annotations

import pathlib
from collections.abc import Mapping, Sequence

import mujoco
import numpy as np
from PIL import Image

from auginsert.env import make_env
from auginsert.env.render import MultiCameraRenderer
from auginsert.variations.base import VariationSet

FRONT_SIZE = (240, 320)  # (H, W)
FPS = 20
TINT = {True: np.array([0, 200, 0]), False: np.array([220, 0, 0])}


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
        front = mujoco.mj_name2id(env.mj_model, mujoco.mjtObj.mjOBJ_CAMERA, "frontview")
        renderer = MultiCameraRenderer(env.mj_model, [front], *FRONT_SIZE)
        frames, done, t, info = [], False, 0, {"success": False}
        while not done:
            if t % every == 0:
                frames.append(_frame(obs["left_wrist_rgb"], renderer.render(env.mj_data)[0]))
            action = policy({k: v[None] for k, v in obs.items()})[0]
            obs, _, done, info = env.step(action)
            t += 1
        last = _frame(obs["left_wrist_rgb"], renderer.render(env.mj_data)[0]).astype(np.float32)
        frames.append((0.6 * last + 0.4 * TINT[bool(info["success"])]).astype(np.uint8))
        renderer.close()
        path = out_dir / f"episode{i:03d}.gif"
        images = [Image.fromarray(f) for f in frames]
        durations = [1000 // FPS] * (len(images) - 1) + [1000]
        images[0].save(path, save_all=True, append_images=images[1:], duration=durations, loop=0)
        paths.append(path)
    env.close()
    return paths

"""Pictures of the scene for people: the shape x body catalogue and the canonical wrist views.

Used by ``auginsert gallery`` (a docs picture) and the env rules of the workflow.
"""

from __future__ import annotations

import pathlib
from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from auginsert.env import constants as const  # noqa: E402
from auginsert.env.insertion import InitialCondition, InsertionEnv  # noqa: E402
from auginsert.env.model import Structure  # noqa: E402
from auginsert.env.objects import SHAPES  # noqa: E402
from auginsert.env.render import MultiCameraRenderer  # noqa: E402

GALLERY_BODIES = (("cube", "cube"), ("cylinder", "cylinder"), ("octagonal", "octagonal"), ("cube-thin", "cube"))
CANONICAL_START = InitialCondition((0.02, 0.0, 0.02), (0.5, 0.5, 0.5))


def _object_close_up(env: InsertionEnv, size: tuple[int, int]) -> np.ndarray:
    """Peg pulled back 4 cm from the hole so its tip and the hole's opening are both visible."""
    env.reset(InitialCondition((0.0, 0.0, 0.0), (0.5, 0.5, 0.5)))
    env.shift_target("peg", [0.0, -0.045, 0.0])
    env.shift_target("hole", [0.0, 0.01, 0.0])
    for _ in range(15):
        mujoco.mj_step(env.mj_model, env.mj_data, nstep=const.SUBSTEPS)
    # from the front, facing the hole's opening
    return free_view(env, size, const.INSERTION_POINT + [0.0, 0.01, 0.0], 0.27, 155.0, -22.0)


def free_view(
    env: InsertionEnv, size: tuple[int, int], lookat: np.ndarray, distance: float, azimuth: float, elevation: float
) -> np.ndarray:
    """(H, W, 3) uint8 image of the visual geoms from a free camera (degrees, metres)."""
    cam = mujoco.MjvCamera()
    cam.lookat[:] = lookat
    cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
    renderer = mujoco.Renderer(env.mj_model, *size)
    opt = mujoco.MjvOption()
    opt.geomgroup[:] = 0
    opt.geomgroup[1] = 1
    opt.sitegroup[:] = 0
    renderer.update_scene(env.mj_data, cam, opt)
    image = renderer.render()
    renderer.close()
    return image


def catalogue(env: InsertionEnv, shapes: Sequence[str] = tuple(SHAPES), size: tuple[int, int] = (150, 200)) -> dict:
    """Close-ups keyed by (shape, peg body, hole body)."""
    out = {}
    for shape in shapes:
        for peg_body, hole_body in GALLERY_BODIES:
            env.set_structure(Structure(shape=shape, peg_body=peg_body, hole_body=hole_body))
            out[shape, peg_body, hole_body] = _object_close_up(env, size)
    env.set_structure(Structure())
    return out


def canonical_views(env: InsertionEnv) -> dict[str, np.ndarray]:
    """Both 84x84 wrist views and a 480x640 front view of a canonical start."""
    obs = env.reset(CANONICAL_START)
    front = mujoco.mj_name2id(env.mj_model, mujoco.mjtObj.mjOBJ_CAMERA, "frontview")
    renderer = MultiCameraRenderer(env.mj_model, [front], 480, 640)
    view = renderer.render(env.mj_data)[0]
    renderer.close()
    return {"left_wrist_rgb": obs["left_wrist_rgb"], "right_wrist_rgb": obs["right_wrist_rgb"], "front": view}


def render_gallery(path: pathlib.Path, seed: int = 0) -> pathlib.Path:
    """Write the gallery PNG: shape x body catalogue on top, canonical views below."""
    env = InsertionEnv(seed=seed)
    views = canonical_views(env)
    closeups = catalogue(env)
    env.close()
    rows, cols = len(SHAPES), len(GALLERY_BODIES)
    fig = plt.figure(figsize=(2.0 * cols + 0.6, 1.5 * rows + 2.6), dpi=110, layout="constrained")
    grid = fig.add_gridspec(rows + 1, cols, height_ratios=[1.0] * rows + [1.6])
    for r, shape in enumerate(SHAPES):
        for c, (peg_body, hole_body) in enumerate(GALLERY_BODIES):
            ax = fig.add_subplot(grid[r, c])
            ax.imshow(closeups[shape, peg_body, hole_body])
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(f"peg {peg_body} / hole {hole_body}", fontsize=7)
            if c == 0:
                ax.set_ylabel(shape, fontsize=8)
    bottom = grid[rows, :].subgridspec(1, 3, width_ratios=[1, 1, 1.6])
    for i, (key, title) in enumerate(
        (
            ("left_wrist_rgb", "left wrist (peg arm)"),
            ("right_wrist_rgb", "right wrist (hole arm)"),
            ("front", "front view"),
        )
    ):
        ax = fig.add_subplot(bottom[0, i])
        ax.imshow(views[key], interpolation="nearest")
        ax.set_title(f"canonical start: {title}", fontsize=7)
        ax.axis("off")
    fig.suptitle("auginsert: 9 peg/hole shapes x bodies (rows x columns) and the canonical start", fontsize=9)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    return path

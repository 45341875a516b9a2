"""Offscreen RGB rendering of several cameras at once, with per-camera frustum culling.

For speed (docs/environment.md, Speed): no reflection, no shadows, no MSAA (set in the model) and culling. MuJoCo
draws every geom for every camera and llvmpipe is vertex-bound, so geoms whose bounding sphere lies
outside a camera's frustum are moved to a hidden group while that camera's scene is built (the
picture is unchanged). All cameras are drawn side by side into one framebuffer and read back with
a single ``mjr_readPixels``, which saves one GPU sync and readback per extra camera.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

HIDDEN_GROUP = 5
VISIBLE_GROUPS = (1,)  # robosuite visual meshes, our object visuals and the floor
# Shared by the renderers of a process: one GL context per framebuffer size ((w, h) -> [gl, users]; the
# first MuJoCo context made in a GL context costs ~0.35 s under llvmpipe, later ones ~0.06 s), and one
# MjrContext (uploaded meshes and textures) per share key, i.e. per compiled model (key -> [con, users]).
_GL: dict[tuple[int, int], list] = {}
_SHARED: dict[tuple, list] = {}


def _acquire(table: dict, key, make):
    if key not in table:
        table[key] = [make(), 0]
    table[key][1] += 1
    return table[key][0]


def _release(table: dict, key, free) -> None:
    table[key][1] -= 1
    if table[key][1] == 0:
        free(table.pop(key)[0])


class MultiCameraRenderer:
    """Renders ``cameras`` of one model into (H, W, 3) uint8 images, upright (row 0 at the top).

    Args:
        model: the compiled model (``vis.global_.offwidth`` must be >= ``width * len(cameras)``).
        cameras: camera ids, rendered in this order.
        height, width: image size in pixels.
        share: a key naming the compiled model ``model`` is a copy of (the env uses its structure and
            base XML): renderers of this process with the same key and size share one MuJoCo render
            context. All renderers of one framebuffer size share one GL context.
    """

    def __init__(
        self, model: mujoco.MjModel, cameras: Sequence[int], height: int, width: int, share: object = None
    ) -> None:
        self.model = model
        self.cameras = list(cameras)
        self.height, self.width = height, width
        self._size = (width * len(self.cameras), height)
        self._gl = _acquire(_GL, self._size, lambda: mujoco.GLContext(*self._size))
        self._gl.make_current()
        self._key = None if share is None else (share, *self._size)
        if self._key is None:
            self._con = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        else:
            self._con = _acquire(
                _SHARED, self._key, lambda: mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
            )
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._con)
        self._opt = mujoco.MjvOption()
        self._opt.geomgroup[:] = 0
        for g in VISIBLE_GROUPS:
            self._opt.geomgroup[g] = 1
        self._opt.sitegroup[:] = 0
        self._scenes = [mujoco.MjvScene(model, maxgeom=2000) for _ in self.cameras]
        for scn in self._scenes:
            scn.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
            scn.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._drawn = np.flatnonzero(np.isin(model.geom_group, VISIBLE_GROUPS))
        self._group = model.geom_group.copy()
        self._rect = mujoco.MjrRect(0, 0, width * len(self.cameras), height)
        self._pixels = np.empty((height, width * len(self.cameras), 3), dtype=np.uint8)

    def render(self, data: mujoco.MjData) -> list[np.ndarray]:
        """One image per camera, in the order of ``cameras``."""
        self._gl.make_current()
        # The GL context may hold several MuJoCo contexts (one per structure): draw into this one's buffer.
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._con)
        for i, (cam, scn) in enumerate(zip(self.cameras, self._scenes, strict=True)):
            culled = self._drawn[~self._in_view(data, cam)]
            self.model.geom_group[culled] = HIDDEN_GROUP
            self._cam.fixedcamid = cam
            try:
                mujoco.mjv_updateScene(self.model, data, self._opt, None, self._cam, mujoco.mjtCatBit.mjCAT_ALL, scn)
            finally:
                self.model.geom_group[culled] = self._group[culled]
            mujoco.mjr_render(mujoco.MjrRect(i * self.width, 0, self.width, self.height), scn, self._con)
        mujoco.mjr_readPixels(self._pixels, None, self._rect, self._con)
        upright = self._pixels[::-1]
        return [upright[:, i * self.width : (i + 1) * self.width].copy() for i in range(len(self.cameras))]

    def gl_strings(self) -> dict[str, str]:
        """``GL_VENDOR``, ``GL_RENDERER`` and ``GL_VERSION`` of the context this renderer draws in
        (e.g. ``NVIDIA Corporation`` / ``NVIDIA H100 ...`` or ``Mesa`` / ``llvmpipe (LLVM ...)``)."""
        from OpenGL import GL  # PyOpenGL, MuJoCo's own EGL and OSMesa bindings use it

        self._gl.make_current()
        names = {"vendor": GL.GL_VENDOR, "renderer": GL.GL_RENDERER, "version": GL.GL_VERSION}
        return {key: (GL.glGetString(name) or b"?").decode(errors="replace") for key, name in names.items()}

    def _in_view(self, data: mujoco.MjData, camera: int) -> np.ndarray:
        rot = data.cam_xmat[camera].reshape(3, 3)  # columns: camera x (right), y (up), z (backward)
        rel = (data.geom_xpos[self._drawn] - data.cam_xpos[camera]) @ rot
        radius = self.model.geom_rbound[self._drawn]
        radius = np.where(radius > 0, radius, np.inf)  # planes (rbound 0) are always drawn
        half_v = math.radians(self.model.cam_fovy[camera]) / 2
        half_h = math.atan(math.tan(half_v) * self.width / self.height)
        depth = -rel[:, 2]
        ok = depth > -radius
        for half, coord in ((half_h, rel[:, 0]), (half_v, rel[:, 1])):
            ok &= np.abs(coord) * math.cos(half) - depth * math.sin(half) < radius  # inside side plane
        return ok

    def close(self) -> None:
        """Release the contexts (shared ones are freed with their last user)."""
        if self._gl is None:
            return
        self._gl.make_current()
        if self._key is None:
            self._con.free()
        else:
            _release(_SHARED, self._key, lambda con: con.free())
        _release(_GL, self._size, lambda gl: gl.free())
        self._gl = None

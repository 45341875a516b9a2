"""Offscreen wrist-camera rendering with per-camera frustum culling (performance facts §5).

MuJoCo draws every geom for every camera and llvmpipe is vertex-bound, so geoms whose bounding
sphere lies outside a camera's view frustum are moved to a hidden geom group while that camera's
scene is built. The picture is unchanged (only invisible geoms are skipped).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

HIDDEN_GROUP = 5
VISIBLE_GROUPS = (1,)  # robosuite visual meshes, our object visuals and the floor


class WristRenderer:
    """Renders RGB images of named cameras of one model.

    Args:
        model: the compiled model (its ``vis.quality.offsamples`` should be 0).
        height, width: image size in pixels.
    """

    def __init__(self, model: mujoco.MjModel, height: int, width: int) -> None:
        self.model = model
        self._renderer = mujoco.Renderer(model, height, width)
        self._opt = mujoco.MjvOption()
        self._opt.geomgroup[:] = 0
        for g in VISIBLE_GROUPS:
            self._opt.geomgroup[g] = 1
        self._opt.geomgroup[HIDDEN_GROUP] = 0
        self._opt.sitegroup[:] = 0
        scn = self._renderer.scene
        scn.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        scn.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        self._drawn = np.flatnonzero(np.isin(model.geom_group, VISIBLE_GROUPS))
        self._group = model.geom_group.copy()
        self._aspect = width / height

    def render(self, data: mujoco.MjData, camera: int) -> np.ndarray:
        """(H, W, 3) uint8 image from camera id ``camera``, upright (row 0 at the top)."""
        culled = self._drawn[~self._in_view(data, camera)]
        self.model.geom_group[culled] = HIDDEN_GROUP
        try:
            self._renderer.update_scene(data, camera=camera, scene_option=self._opt)
        finally:
            self.model.geom_group[culled] = self._group[culled]
        return self._renderer.render()

    def _in_view(self, data: mujoco.MjData, camera: int) -> np.ndarray:
        rot = data.cam_xmat[camera].reshape(3, 3)  # columns: camera x (right), y (up), -z (forward)
        rel = (data.geom_xpos[self._drawn] - data.cam_xpos[camera]) @ rot  # camera coordinates
        radius = self.model.geom_rbound[self._drawn]
        radius = np.where(radius > 0, radius, np.inf)  # planes (rbound 0) are always drawn
        half_v = math.radians(self.model.cam_fovy[camera]) / 2
        half_h = math.atan(math.tan(half_v) * self._aspect)
        depth = -rel[:, 2]
        ok = depth > -radius
        for half, coord in ((half_h, rel[:, 0]), (half_v, rel[:, 1])):
            # distance from the frustum side plane: |coord| cos - depth sin < radius
            ok &= np.abs(coord) * math.cos(half) - depth * math.sin(half) < radius
        return ok

    def close(self) -> None:
        """Free the GL context."""
        self._renderer.close()

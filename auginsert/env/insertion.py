"""The dual-arm peg-in-hole environment (paper §III, §IV-A; the authors' env).

A robosuite ``TwoArmEnv`` whose model comes from :mod:`auginsert.env.model` and whose control,
reset and observation paths are our own: one ``mj_step(nstep=25)`` per action with the Cartesian
controller inside MuJoCo, a reset that re-solves the start pose by IK on a cached model instead of
recompiling, and two culled 84x84 wrist renders per step.

Interface (used by every later stage):

* ``reset() -> obs`` and ``step(action) -> (obs, reward, done, info)``; ``step`` before the first
  ``reset`` or after ``done`` raises ``RuntimeError`` (an episode is over when it says so).
* ``action``: (3,) float in [-1, 1], world-frame delta of the peg arm's target, 3 mm per unit; the
  target is clipped to ``WORKSPACE_HALF_M`` of its nominal centre.
* ``obs`` keys:
    - ``left_wrist_rgb``, ``right_wrist_rgb``: (84, 84, 3) uint8, upright;
    - ``ft_history``: (32, 12) float32, oldest row first, rows [left F xyz (N), left T xyz (N m),
      right F, right T], each in its own sensor (``ft_frame`` site) frame, gravity of gripper +
      object removed by a per-episode bias, padded with the first real reading;
    - ``proprio``: (14,) float32, [left eef pos (world, m), left eef quat (xyzw), right pos, right
      quat], eef = the gripper's ``grip_site``.
* ``info``: ``success`` (bool), ``failure`` (None, ``"force_limit"``, ``"torque_limit"`` or
  ``"horizon"``), ``ft`` (12,) noise-free wrench, ``peg_pose`` / ``hole_pose`` (7,) world
  position + quaternion (wxyz), ``peg_in_hole`` (3,) peg centre in the hole's frame, and the
  strict reading as data: ``limit`` (the limit this step's wrench crosses, or None),
  ``limit_crossed`` (any step so far, the reset reading included), ``peak_force_n`` /
  ``peak_torque_nm`` (largest |component| so far), ``strict_success`` (success with no limit
  crossed).

Success and failure follow the authors' evaluation: the episode succeeds on the first
step the success geometry holds, even if that step's wrench crosses a limit; a force (> 100 N)
or torque (> 6 N m) limit crossed on step ``s`` fails the episode on step ``max(s, 10)`` unless
the geometry holds by then (their check looks at the 32-row noise-free history from step 10 on,
so an early crossing is still seen at step 10). We test |component| where the authors test the
signed max per component: a lateral jam or a twist is as unsafe to one side as to the other (the
compressive insertion force reads positive on both arms, so for it the two readings agree).
"""

from __future__ import annotations

import copy
import os
from collections import OrderedDict
from functools import lru_cache
from typing import Any, Protocol

import mujoco
import numpy as np
from robosuite.environments.manipulation.two_arm_env import TwoArmEnv
from robosuite.models.arenas import EmptyArena
from robosuite.models.tasks import ManipulationTask
from robosuite.utils.binding_utils import MjSim

from auginsert.env import constants as const
from auginsert.env import kinematics
from auginsert.env.ids import ElementIds
from auginsert.env.model import Structure, axial_stiffness, build_model
from auginsert.env.objects import BODY_LENGTH_M, PEG_LENGTH_M
from auginsert.env.render import MultiCameraRenderer
from auginsert.env.task import Grasp, InitialCondition, limit_crossed, outcome
from auginsert.utils.blas import single_threaded_blas

SETTLE_STEPS = 8  # control steps with the real targets before the episode starts (in contact)
START_GAP_M = 0.0002  # IK leaves this gap so the first contact is not an interpenetration impulse
CONTACT_DISTANCE_M = BODY_LENGTH_M + PEG_LENGTH_M  # centre distance when the peg tip meets the hole face


_MASS_FIELDS = ("body_mass", "body_inertia", "body_ipos", "body_iquat")


class ObservationNoise(Protocol):
    """Sensor noise the env applies to what it returns (never to ``info`` or the failure check)."""

    def reset(self) -> None:
        """Restart the noise stream (called at every env reset, so episodes are reproducible)."""

    def perturb_ft(self, row: np.ndarray) -> np.ndarray:
        """Noisy copy of a new (12,) F/T reading; it enters the history and stays there."""

    def perturb(self, obs: dict[str, np.ndarray]) -> None:
        """Perturb the outgoing observation dict in place (``ft_history`` is already noisy)."""


CANONICAL_STRUCTURE = Structure()
NO_GRASP_OFFSET = Grasp()


@lru_cache(maxsize=32)
def _compiled(base_xml: str, structure: Structure) -> mujoco.MjModel:
    return build_model(base_xml, structure)


class InsertionEnv(TwoArmEnv):
    """Two UR5e + Robotiq 2F-85: robot0 (left) holds the peg, robot1 (right) the hole object.

    Args:
        seed: seeds the generator of initial conditions.
        structure: shape and bodies (a model rebuild, cached per value).
        peg_grasp, hole_grasp: grasp offsets (runtime, no rebuild).
        use_images: render the wrist cameras (False: the image keys are absent).
        image_size: wrist image height = width, pixels.
        horizon: steps before the episode fails with ``"horizon"``.
        step_after_done: let ``step`` go on after ``done`` (measurement probes such as
            ``benchmarks/arm_check.py`` that watch the peg bottom out after success).
    """

    def __init__(
        self,
        seed: int = 0,
        structure: Structure = CANONICAL_STRUCTURE,
        peg_grasp: Grasp = NO_GRASP_OFFSET,
        hole_grasp: Grasp = NO_GRASP_OFFSET,
        use_images: bool = True,
        image_size: int = 84,
        horizon: int = const.HORIZON,
        step_after_done: bool = False,
    ) -> None:
        single_threaded_blas()  # the controller's numerics independent of the launch (auginsert.utils.blas)
        self._in_episode, self._step_after_done = False, step_after_done
        self.structure = structure
        self.grasps = {"peg": peg_grasp, "hole": hole_grasp}
        self.use_images = use_images
        self.image_size = image_size
        self._rng = np.random.default_rng(seed)
        self._sims: dict[Structure, tuple[MjSim, MultiCameraRenderer | None]] = {}
        self._edits: dict[Structure, dict[tuple[str, int], np.ndarray]] = {}
        self._noise: list[ObservationNoise] = []
        self._pending_structure: Structure | None = None
        self._base_xml: str | None = None
        self.renderer_wrist: MultiCameraRenderer | None = None
        super().__init__(
            robots=["UR5e", "UR5e"], env_configuration="parallel", gripper_types="Robotiq85Gripper",
            base_types="NullMount", initialization_noise=None, use_camera_obs=False, has_renderer=False,
            has_offscreen_renderer=False, control_freq=const.CONTROL_HZ, horizon=horizon, ignore_done=True,
            hard_reset=False, renderer="mujoco", seed=seed,
        )  # fmt: skip

    # ----------------------------------------------------------------- robosuite model hooks
    def _load_model(self) -> None:
        super()._load_model()
        self.model = ManipulationTask(mujoco_arena=EmptyArena(), mujoco_robots=[r.robot_model for r in self.robots])

    def _initialize_sim(self, xml_string: str | None = None) -> None:
        if self._base_xml is None:
            self._base_xml = xml_string or self.model.get_xml()
        self._activate(self.structure)
        self.initialize_time(self.control_freq)

    def _activate(self, structure: Structure) -> None:
        if structure not in self._sims:
            model = copy.copy(_compiled(self._base_xml, structure))
            ids = ElementIds(model)
            size, key = self.image_size, (structure, hash(self._base_xml))  # same key: same meshes and textures
            renderer = MultiCameraRenderer(model, ids.cameras, size, size, share=key) if self.use_images else None
            self._sims[structure] = (MjSim(model), renderer)
        self.sim, self.renderer_wrist = self._sims[structure]
        self.structure = structure
        self._ids = ElementIds(self.sim.model._model)

    def renderer_info(self) -> str:
        """One line for the job log: ``MUJOCO_GL`` and which OpenGL implementation draws the cameras
        (EGL picks the NVIDIA driver on a GPU node where its EGL vendor library is installed, else
        Mesa's llvmpipe on the CPU)."""
        platform = os.environ.get("MUJOCO_GL", "?")
        if self.renderer_wrist is None:
            return f"MUJOCO_GL={platform}, no cameras rendered (the policy reads no images)"
        gl = self.renderer_wrist.gl_strings()
        return f"MUJOCO_GL={platform}, GL_VENDOR {gl['vendor']!r}, GL_RENDERER {gl['renderer']!r}, GL {gl['version']}"

    def close(self) -> None:
        """Free the GL contexts of every cached structure."""
        for _, renderer in self._sims.values():
            if renderer is not None:
                renderer.close()
        self._sims.clear()

    def _setup_observables(self) -> OrderedDict:
        return OrderedDict()  # observations are computed in _observe, not by robosuite observables

    def reward(self, action: Any = None) -> float:
        """Sparse task: always 0 (success is reported in ``info``)."""
        return 0.0

    def _check_success(self) -> bool:
        return bool(np.all(np.abs(self.peg_in_hole()) < const.SUCCESS_TOL_M))

    # ----------------------------------------------------------------- accessors
    @property
    def mj_model(self) -> mujoco.MjModel:
        """The compiled model of the current structure."""
        return self.sim.model._model

    @property
    def mj_data(self) -> mujoco.MjData:
        """The simulation state."""
        return self.sim.data._data

    def object_pose(self, name: str) -> np.ndarray:
        """(7,) world position + quaternion (wxyz) of ``"peg"`` or ``"hole"``."""
        body = self._ids.body[name]
        return np.concatenate([self.mj_data.xpos[body], self.mj_data.xquat[body]])

    def object_rotation(self, name: str) -> np.ndarray:
        """(3, 3) world rotation of ``"peg"`` or ``"hole"`` (columns = object axes)."""
        return self.mj_data.xmat[self._ids.body[name]].reshape(3, 3).copy()

    def peg_in_hole(self) -> np.ndarray:
        """(3,) peg centre in the hole object's frame, metres."""
        d, peg, hole = self.mj_data, self._ids.body["peg"], self._ids.body["hole"]
        return d.xmat[hole].reshape(3, 3).T @ (d.xpos[peg] - d.xpos[hole])

    def wrench(self) -> np.ndarray:
        """(12,) noise-free F/T [left F, left T, right F, right T] in sensor frames, bias removed."""
        return self.mj_data.sensordata[self._ids.ft_adr] - self._ft_bias

    def target(self, name: str) -> np.ndarray:
        """(3,) world position of the controller target of ``"peg"`` or ``"hole"``."""
        return self._targets[name].copy()

    def shift_target(self, name: str, delta_m: np.ndarray) -> None:
        """Move the controller target of ``"peg"`` or ``"hole"`` by a world-frame ``delta_m`` (3,)."""
        self._targets[name] = self._targets[name] + np.asarray(delta_m, dtype=float)
        self._apply_targets()

    def set_grasp(self, name: str, grasp: Grasp) -> None:
        """Change a grasp offset (runtime); takes effect at the next reset."""
        self.grasps = {**self.grasps, name: grasp}

    def set_structure(self, structure: Structure) -> None:
        """Change shape/bodies; the next reset switches to that (cached) model."""
        self._pending_structure = structure

    @property
    def next_structure(self) -> Structure:
        """The structure the next reset will use."""
        return self._pending_structure or self.structure

    # ----------------------------------------------------------------- runtime variation hooks
    def edit_model(self, field: str, row: int, value: np.ndarray | float) -> None:
        """Set ``model.<field>[row] = value`` on the next structure's model, remembering the
        nominal value so :meth:`clear_variations` can restore it (no recompilation)."""
        self._activate_pending()
        arr = getattr(self.mj_model, field)
        edits = self._edits.setdefault(self.structure, {})
        edits.setdefault((field, row), np.array(arr[row], copy=True))
        arr[row] = value
        if field in _MASS_FIELDS:
            mujoco.mj_setConst(self.mj_model, self.mj_data)

    @property
    def next_model(self) -> mujoco.MjModel:
        """The compiled model of the next structure (switches to it now)."""
        self._activate_pending()
        return self.mj_model

    def nominal_value(self, field: str, row: int) -> np.ndarray:
        """``model.<field>[row]`` of the next structure before any :meth:`edit_model`."""
        self._activate_pending()
        edits = self._edits.get(self.structure, {})
        value = edits.get((field, row), getattr(self.mj_model, field)[row])
        return np.array(value, copy=True)

    def set_floor(self, texture: str) -> None:
        """Switch the floor to one of ``constants.FLOOR_TEXTURES`` (runtime)."""
        if texture not in const.FLOOR_TEXTURES:
            raise KeyError(f"unknown floor texture {texture!r}; loaded: {list(const.FLOOR_TEXTURES)}")
        mat = mujoco.mj_name2id(self.mj_model, mujoco.mjtObj.mjOBJ_MATERIAL, f"floor_{texture}")
        self.edit_model("geom_matid", self._ids.floor_geom, mat)

    def add_noise(self, noise: ObservationNoise) -> None:
        """Perturb observations (never ``info`` or the failure check) from the next reset on."""
        self._noise.append(noise)

    def clear_variations(self) -> None:
        """Back to the canonical task: nominal model values, no grasp offset, no noise."""
        for structure, edits in self._edits.items():
            model = self._sims[structure][0].model._model
            for (field, row), value in edits.items():
                getattr(model, field)[row] = value
            if any(field in _MASS_FIELDS for field, _ in edits):
                mujoco.mj_setConst(model, self._sims[structure][0].data._data)
        self._edits.clear()
        self.grasps = {name: NO_GRASP_OFFSET for name in const.OBJECTS}
        self._noise = []
        self.set_structure(CANONICAL_STRUCTURE)

    def _activate_pending(self) -> None:
        pending = self._pending_structure
        if pending is not None and pending != self.structure:
            self._activate(pending)
            self._reset_internal()
        self._pending_structure = None

    # ----------------------------------------------------------------- episode
    def reset(self, initial: InitialCondition | None = None) -> dict[str, np.ndarray]:
        """Start an episode settled and in contact; ``initial`` defaults to a fresh sample."""
        self._activate_pending()
        self.initial = initial if initial is not None else InitialCondition.sample(self._rng)
        m, d = self.mj_model, self.mj_data
        mujoco.mj_resetData(m, d)
        for name in const.OBJECTS:
            pos, rot = self.grasps[name].mount()
            m.body_pos[self._ids.body[name]] = pos
            mujoco.mju_mat2Quat(m.body_quat[self._ids.body[name]], rot.ravel())
        self._targets = dict(zip(const.OBJECTS, self.initial.targets(), strict=True))
        self._place_by_ik()
        self._apply_targets()
        d.ctrl[self._ids.gripper_act] = 0.0
        mujoco.mj_forward(m, d)
        self._ft_bias = np.zeros(12)
        self._ft_bias = self._gravity_bias()
        for _ in range(SETTLE_STEPS):
            mujoco.mj_step(m, d, nstep=const.SUBSTEPS)
        d.time = 0.0
        self.timestep = 0
        self.done, self._in_episode = False, True
        for noise in self._noise:
            noise.reset()
        self._peak, self._first_limit = (0.0, 0.0), None
        ft = self.wrench()
        self._record_wrench(ft)
        self._history = np.repeat(self._noisy_ft(ft)[None], const.FT_HISTORY, axis=0)
        return self._observe()

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, dict[str, Any]]:
        """Move the peg target by ``3 mm * clip(action, -1, 1)`` and simulate 50 ms."""
        action = np.asarray(action, dtype=float)
        if action.shape != (3,) or not np.all(np.isfinite(action)):
            raise ValueError(f"action must be a finite (3,) array, got {action!r}")
        if not self._in_episode or (self.done and not self._step_after_done):
            raise RuntimeError("step() " + ("after done: call reset()" if self._in_episode else "before reset()"))
        target = self._targets["peg"] + const.ACTION_SCALE_M * np.clip(action, -1.0, 1.0)
        self._targets["peg"] = np.clip(target, const.PEG_CENTRE - const.WORKSPACE_HALF_M,
                                       const.PEG_CENTRE + const.WORKSPACE_HALF_M)  # fmt: skip
        self._apply_targets()
        mujoco.mj_step(self.mj_model, self.mj_data, nstep=const.SUBSTEPS)
        self.timestep += 1
        ft = self.wrench()
        self._history = np.roll(self._history, -1, axis=0)
        self._history[-1] = self._noisy_ft(ft)
        limit = self._record_wrench(ft)
        success = self._check_success()
        failure = outcome(success, self._first_limit, self.timestep, self.horizon)
        self.done = success or failure is not None
        info = {
            "success": success, "failure": failure, "ft": ft,
            "peg_pose": self.object_pose("peg"), "hole_pose": self.object_pose("hole"),
            "peg_in_hole": self.peg_in_hole(), "limit": limit, "limit_crossed": self._first_limit is not None,
            "peak_force_n": self._peak[0], "peak_torque_nm": self._peak[1],
            "strict_success": success and self._first_limit is None,
        }  # fmt: skip
        return self._observe(), 0.0, self.done, info

    def _record_wrench(self, ft: np.ndarray) -> str | None:
        """Update the episode's peaks and first limit crossing; the limit ``ft`` crosses, or None."""
        limit, magnitude = limit_crossed(ft)
        self._peak = (max(self._peak[0], magnitude[0]), max(self._peak[1], magnitude[1]))
        if self._first_limit is None:
            self._first_limit = limit
        return limit

    # ----------------------------------------------------------------- internals
    def _apply_targets(self) -> None:
        for name, centre, frame in (
            ("peg", const.PEG_CENTRE, const.PEG_FRAME),
            ("hole", const.HOLE_CENTRE, const.HOLE_FRAME),
        ):
            self.mj_data.ctrl[self._ids.cart_act[name][:3]] = frame.T @ (self._targets[name] - centre)

    def _place_by_ik(self) -> None:
        """Joint positions at the spring equilibrium: objects just touching, each arm deflected
        back from its target by its share of the pre-load (so the start settles in a few steps)."""
        m, d = self.mj_model, self.mj_data
        gap = np.dot(self._targets["hole"] - self._targets["peg"], const.PEG_FRAME[:, 1])
        overlap = max(0.0, CONTACT_DISTANCE_M - gap)
        k = {name: axial_stiffness(name) for name in const.OBJECTS}
        preload = overlap / sum(1.0 / k[name] for name in const.OBJECTS)
        back = {name: preload / k[name] + START_GAP_M / 2 for name in const.OBJECTS}
        for arm, (name, frame) in enumerate((("peg", const.PEG_FRAME), ("hole", const.HOLE_FRAME))):
            d.qpos[self._ids.arm_qpos[arm]] = const.NOMINAL_QPOS[arm]
            pos = self._targets[name] - back[name] * frame[:, 1]
            kinematics.solve_ik(m, d, self._ids.site[name], self._ids.arm_dof[arm], pos, frame)
        d.qvel[:] = 0.0

    def _gravity_bias(self) -> np.ndarray:
        """Static F/T reading of gripper + object weight in each sensor frame, for this pose."""
        m, d = self.mj_model, self.mj_data
        bias = []
        for arm in range(2):
            body, site = self._ids.adapter[arm], self._ids.ft_site[arm]
            rot = d.site_xmat[site].reshape(3, 3)
            force_w = -m.body_subtreemass[body] * m.opt.gravity  # the wrist holds the subtree up
            torque_w = np.cross(d.subtree_com[body] - d.site_xpos[site], force_w)
            bias += [rot.T @ force_w, rot.T @ torque_w]
        return np.concatenate(bias)

    def _observe(self) -> dict[str, np.ndarray]:
        obs = {}
        if self.use_images:
            obs["left_wrist_rgb"], obs["right_wrist_rgb"] = self.renderer_wrist.render(self.mj_data)
        obs["ft_history"] = self._history.copy()
        obs["proprio"] = self._proprio()
        for noise in self._noise:
            noise.perturb(obs)
        return obs

    def _noisy_ft(self, ft: np.ndarray) -> np.ndarray:
        row = ft.astype(np.float32)
        for noise in self._noise:
            row = noise.perturb_ft(row)
        return row

    def _proprio(self) -> np.ndarray:
        d, parts = self.mj_data, []
        for site in self._ids.eef_site:
            quat = np.empty(4)
            mujoco.mju_mat2Quat(quat, d.site_xmat[site])
            parts += [d.site_xpos[site], quat[[1, 2, 3, 0]]]
        return np.concatenate(parts).astype(np.float32)


def make_env(seed: int = 0, **options: Any) -> InsertionEnv:
    """The canonical env (key shape, cube bodies, no grasp offset); ``options`` go to ``InsertionEnv``."""
    return InsertionEnv(seed=seed, **options)

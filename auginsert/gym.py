"""The task as a gymnasium environment: ``gymnasium.make("auginsert/PegInHole-v0", ...)``.

Registered when this module is imported; ``gymnasium.make("auginsert.gym:auginsert/PegInHole-v0")``
imports it first. Keyword arguments of :class:`PegInHoleEnv`:

* ``condition``: a held-out evaluation condition (``canonical``, a factor of the config's
  ``variations`` section, ``all_variations``), or ``train_set``: a training set (``none``,
  ``base``, ...) whose training instances are drawn instead (one of the two);
* ``modalities``: which observation keys the env returns (:mod:`auginsert.modalities`; ``full``:
  all four); images are rendered only when the setting reads them;
* ``config``: the workflow config (path or mapping) whose ``variations`` section and
  ``evaluate.seed`` are used; default: the repository's ``config/config.yaml``;
* ``episode_seed``: the base seed of ``options={"episode": i}`` (default: ``evaluate.seed`` for a
  condition, ``train.rollout_seed`` for a training set: the checkpoint-selection episodes);
* ``render_mode``: ``"rgb_array"`` (a 240x320 front view) or None; ``privileged``: also return the
  simulator's truth (:data:`auginsert.rollout.PRIVILEGED_KEYS`), for reference policies only.

Spaces: observations a ``Dict`` of ``left_wrist_rgb`` / ``right_wrist_rgb`` (84, 84, 3) uint8,
``ft_history`` (32, 12) float32 (N, N m, the sensors' frames, oldest row first) and ``proprio``
(14,) float32 (eef positions in m, quaternions xyzw), as in :mod:`auginsert.env.insertion`; the
action a (3,) ``Box`` in [-1, 1], the world-frame delta of the peg arm's target, 3 mm per unit, one
action per 50 ms (20 Hz). An action outside the box is clipped, as the env clips, and reported
(``info["action_clipped"]``); a non-finite one is a ``ValueError``.

``reset(seed=, options=)``: ``options={"episode": i}`` starts the benchmark's and the evaluation's
episode ``i`` of the condition (variation values and initial condition from
``episode_rng(episode_seed, "evaluate", i)``; ``"train"`` for a training set, the training's
selection rollouts: the draws of :func:`auginsert.rollout.plan_episodes`); otherwise both are drawn from the env's
``np_random`` (seeded by ``seed``, gymnasium's convention).

``step`` returns ``(obs, reward, terminated, truncated, info)``: reward 1 on the step the peg is
in (the authors' success rule), else 0; ``terminated`` at success or a force / torque limit,
``truncated`` at the 200-step horizon. ``info``: ``is_success``, ``success``, ``failure``
(``force_limit``, ``torque_limit``, ``horizon`` or None), ``strict_success``, ``limit_crossed``,
``peak_force_n``, ``peak_torque_nm``, ``action_clipped``, and, as ``reset``'s info also gives,
``condition``, ``episode`` (None when drawn from ``np_random``), ``variations`` (the sampled
values) and ``initial`` (the initial condition as a dict).
"""

from __future__ import annotations

import copy
import dataclasses
import pathlib
from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np
import yaml
from gymnasium import spaces

from auginsert import modalities as modality_table
from auginsert.utils.seeding import episode_rng

ENV_ID = "auginsert/PegInHole-v0"
DEFAULT_CONFIG = pathlib.Path(__file__).resolve().parents[1] / "config" / "config.yaml"
IMAGE_SHAPE = (84, 84, 3)
FT_SHAPE = (32, 12)
PROPRIO_DIM = 14
ACTION_DIM = 3
RENDER_FPS = 20


def _read_config(config: str | pathlib.Path | Mapping | None) -> Mapping:
    if isinstance(config, Mapping):
        return config
    path = pathlib.Path(config) if config is not None else DEFAULT_CONFIG
    if not path.is_file():
        raise FileNotFoundError(f"{ENV_ID}: config {path} not found (pass config= a workflow config path or mapping)")
    return yaml.safe_load(path.read_text())


def observation_space(setting: str, privileged: bool = False) -> spaces.Dict:
    """The observation space of a modality setting (its keys only)."""
    boxes = {
        "left_wrist_rgb": spaces.Box(0, 255, IMAGE_SHAPE, np.uint8),
        "right_wrist_rgb": spaces.Box(0, 255, IMAGE_SHAPE, np.uint8),
        "ft_history": spaces.Box(-np.inf, np.inf, FT_SHAPE, np.float32),
        "proprio": spaces.Box(-np.inf, np.inf, (PROPRIO_DIM,), np.float32),
    }
    chosen = {k: boxes[k] for k in modality_table.input_keys(setting)}
    if privileged:
        chosen |= {"state_peg_in_hole": spaces.Box(-np.inf, np.inf, (3,), np.float64),
                   "state_hole_rot": spaces.Box(-np.inf, np.inf, (3, 3), np.float64),
                   "state_ft": spaces.Box(-np.inf, np.inf, (12,), np.float64)}  # fmt: skip
    return spaces.Dict(chosen)


class PegInHoleEnv(gymnasium.Env):
    """The dual-arm peg-in-hole task under one condition (module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": RENDER_FPS}

    def __init__(self, condition: str | None = None, train_set: str | None = None, modalities: str = "full",
                 config: str | pathlib.Path | Mapping | None = None, episode_seed: int | None = None,
                 render_mode: str | None = None, privileged: bool = False) -> None:  # fmt: skip
        from auginsert.variations.catalog import load_catalog

        if condition is not None and train_set is not None:
            raise ValueError(f"{ENV_ID}: give condition= or train_set=, not both")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"{ENV_ID}: render_mode {render_mode!r}; supported: {self.metadata['render_modes']}")
        modality_table.check(modalities, f"{ENV_ID} modalities")
        cfg = _read_config(config)
        catalog = load_catalog(cfg["variations"])
        if train_set is not None:
            if train_set not in catalog.train_sets:
                raise ValueError(
                    f"{ENV_ID}: unknown training set {train_set!r}; configured: {sorted(catalog.train_sets)}"
                )
            self.varset, self.condition, self._stage = catalog.train_set(train_set), train_set, "train"
        else:
            name = condition or "canonical"
            if name not in catalog.eval_conditions:
                raise ValueError(f"{ENV_ID}: unknown condition {name!r}; configured: {catalog.eval_conditions}")
            self._held_out = catalog.condition(name)
            self.varset, self.condition, self._stage = self._held_out.variation_set(), name, "evaluate"
        default_seed = cfg["train"]["rollout_seed"] if train_set is not None else cfg["evaluate"]["seed"]
        self.episode_seed = int(default_seed if episode_seed is None else episode_seed)
        self.modalities, self.privileged, self.render_mode = modalities, privileged, render_mode
        self.keys = modality_table.input_keys(modalities)
        self.observation_space = observation_space(modalities, privileged)
        self.action_space = spaces.Box(-1.0, 1.0, (ACTION_DIM,), np.float32)
        self._env = None
        self._front = None
        self._episode_info: dict[str, Any] = {}

    @property
    def sim(self):
        """The underlying :class:`auginsert.env.InsertionEnv` (built at the first reset)."""
        if self._env is None:
            from auginsert.env import make_env

            self._env = make_env(use_images="vision" in modality_table.inputs(self.modalities))
        return self._env

    def reset(self, *, seed: int | None = None, options: Mapping | None = None) -> tuple[dict, dict]:
        from auginsert.env import InitialCondition

        super().reset(seed=seed)
        episode = (options or {}).get("episode")
        if episode is not None:
            if isinstance(episode, bool) or not isinstance(episode, int | np.integer) or episode < 0:
                raise ValueError(f"{ENV_ID}: options['episode'] must be an int >= 0, got {episode!r}")
            episode = int(episode)
            rng = episode_rng(self.episode_seed, self._stage, episode, 0)
        else:
            rng = self.np_random
        values = self.varset.sample(rng)
        initial = InitialCondition.sample(rng)
        if self._stage == "evaluate":
            self._held_out.check(values)  # never a disjoint factor's training instance
        self.varset.apply(self.sim, values)
        obs = self.sim.reset(initial)
        self._episode_info = {"condition": self.condition, "episode": episode, "variations": values,
                              "initial": dataclasses.asdict(initial)}  # fmt: skip
        return self._observation(obs, None), copy.deepcopy(self._episode_info)

    def step(self, action) -> tuple[dict, float, bool, bool, dict]:
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (ACTION_DIM,) or not np.isfinite(action).all():
            raise ValueError(f"{ENV_ID}: action must be a finite ({ACTION_DIM},) array, got {action!r}")
        clipped = bool(np.any(np.abs(action) > 1.0))
        obs, _, done, info = self.sim.step(np.clip(action, -1.0, 1.0))
        success, failure = bool(info["success"]), info["failure"]
        truncated = failure == "horizon"
        terminated = done and not truncated
        out = {"is_success": success, "success": success, "failure": failure,
               "strict_success": bool(info["strict_success"]), "limit_crossed": bool(info["limit_crossed"]),
               "peak_force_n": float(info["peak_force_n"]), "peak_torque_nm": float(info["peak_torque_nm"]),
               "action_clipped": clipped, **copy.deepcopy(self._episode_info)}  # fmt: skip
        return self._observation(obs, info), float(success), terminated, truncated, out

    def _observation(self, obs: Mapping, info: Mapping | None) -> dict[str, np.ndarray]:
        from auginsert.rollout import privileged_state

        out = {k: obs[k] for k in self.keys}
        return {**out, **privileged_state(self.sim, info)} if self.privileged else out

    def render(self) -> np.ndarray | None:
        """The front view (240, 320, 3) uint8 when ``render_mode="rgb_array"``, else None."""
        if self.render_mode is None:
            return None
        import mujoco

        from auginsert.evaluate.video import FRONT_SIZE, front_camera

        if self._front is None or self._front[0].model is not self.sim.mj_model:
            if self._front is not None:
                self._front[0].close()
            self._front = (mujoco.Renderer(self.sim.mj_model, *FRONT_SIZE), front_camera())
        renderer, camera = self._front
        renderer.update_scene(self.sim.mj_data, camera)
        return renderer.render()

    def close(self) -> None:
        if self._front is not None:
            self._front[0].close()
            self._front = None
        if self._env is not None:
            self._env.close()
            self._env = None


if ENV_ID not in gymnasium.registry:
    gymnasium.register(ENV_ID, entry_point=PegInHoleEnv, max_episode_steps=None, disable_env_checker=False)

"""Sensor variations (runtime, observations only; never the failure check): the paper's F/T and
proprioception noise, and a generic Gaussian noise on any observation key."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import mujoco
import numpy as np

from auginsert.variations.base import RUNTIME, Variation, register


@dataclasses.dataclass(frozen=True)
class SensorNoiseParams:
    """Zero-mean Gaussian std per axis, on both arms (paper: 5 N, 0.15 N m, 1 mm, 0.01 rad).

    F/T noise is added to each new reading, which then stays in the history (the authors' code);
    proprioception noise is drawn fresh each step: position offsets, and the quaternion turned by
    the rotation of Euler angles drawn per axis.
    """

    force_std_n: float
    torque_std_nm: float
    position_std_m: float
    rotation_std_rad: float

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            if getattr(self, f.name) < 0:
                raise ValueError(f"sensor_noise.{f.name} must be >= 0, got {getattr(self, f.name)}")


class _SensorNoiseModel:
    def __init__(self, params: SensorNoiseParams, seed: int) -> None:
        self.params, self.seed = params, seed
        self._ft_std = np.array([params.force_std_n] * 3 + [params.torque_std_nm] * 3, dtype=np.float32)
        self.reset()

    def reset(self) -> None:
        self.rng = np.random.default_rng(self.seed)

    def perturb_ft(self, row: np.ndarray) -> np.ndarray:
        return row + (self.rng.normal(size=12) * np.tile(self._ft_std, 2)).astype(np.float32)

    def perturb(self, obs: dict[str, np.ndarray]) -> None:
        proprio = obs["proprio"].astype(np.float64).reshape(2, 7)
        proprio[:, :3] += self.rng.normal(0.0, self.params.position_std_m, size=(2, 3))
        for arm in range(2):
            turn, wxyz, out = np.empty(4), proprio[arm, [6, 3, 4, 5]], np.empty(4)
            mujoco.mju_euler2Quat(turn, self.rng.normal(0.0, self.params.rotation_std_rad, size=3), "xyz")
            mujoco.mju_mulQuat(out, wxyz, turn)  # right-multiplied, as the authors
            proprio[arm, 3:] = out[[1, 2, 3, 0]]
        obs["proprio"] = proprio.reshape(14).astype(np.float32)


@register("sensor_noise", kind=RUNTIME, tags=("sensor", "noise"), params=SensorNoiseParams)
class SensorNoise(Variation):
    """Values: ``{"seed": int, <the stds>}`` (the seed drives the per-step noise stream)."""

    def sample(self, rng: np.random.Generator) -> dict:
        return {"seed": int(rng.integers(2**31)), **dataclasses.asdict(self.params)}

    def apply(self, env: Any, values: Mapping) -> None:
        env.add_noise(_SensorNoiseModel(self.params, values["seed"]))

    def contains(self, values: Mapping) -> bool:
        return all(values.get(k) == v for k, v in dataclasses.asdict(self.params).items())


@dataclasses.dataclass(frozen=True)
class ObservationNoiseParams:
    """Attributes:
    key: observation key (``ft_history`` noise enters each new row and stays in the history;
        uint8 images are clipped to [0, 255]).
    std: Gaussian std, a number or one per component of the key's last axis.
    """

    key: str
    std: float | tuple[float, ...]


class _KeyNoiseModel:
    def __init__(self, key: str, std: float | tuple[float, ...], seed: int) -> None:
        self.key, self.std, self.seed = key, np.asarray(std, dtype=np.float64), seed
        self.reset()

    def reset(self) -> None:
        self.rng = np.random.default_rng(self.seed)

    def perturb_ft(self, row: np.ndarray) -> np.ndarray:
        if self.key != "ft_history":
            return row
        return (row + self.rng.normal(size=row.shape) * self.std).astype(row.dtype)

    def perturb(self, obs: dict[str, np.ndarray]) -> None:
        if self.key == "ft_history" or self.key not in obs:
            return
        value = obs[self.key]
        noisy = value + self.rng.normal(size=value.shape) * self.std
        if value.dtype == np.uint8:
            noisy = np.clip(np.rint(noisy), 0, 255)
        obs[self.key] = noisy.astype(value.dtype)


@register("observation_noise", kind=RUNTIME, tags=("sensor", "noise", "generic"), params=ObservationNoiseParams)
class ObservationNoise(Variation):
    """Values: ``{"seed": int, "key": ..., "std": ...}``."""

    def sample(self, rng: np.random.Generator) -> dict:
        std = self.params.std
        return {
            "seed": int(rng.integers(2**31)),
            "key": self.params.key,
            "std": list(std) if isinstance(std, tuple) else std,
        }

    def apply(self, env: Any, values: Mapping) -> None:
        env.add_noise(_KeyNoiseModel(self.params.key, self.params.std, values["seed"]))

    def contains(self, values: Mapping) -> bool:
        std = self.params.std
        return values.get("key") == self.params.key and values.get("std") == (
            list(std) if isinstance(std, tuple) else std
        )

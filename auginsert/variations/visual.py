"""Visual variations (runtime, no rebuild): floor texture, object colour, lighting, camera pose."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import mujoco
import numpy as np

from auginsert.env import constants as const
from auginsert.variations.base import RUNTIME, Variation, register
from auginsert.variations.ranges import check_choices, check_range, uniform, within


@dataclasses.dataclass(frozen=True)
class FloorTextureParams:
    """Attributes:
    choices: floor textures (robosuite's, ``constants.FLOOR_TEXTURES``), drawn uniformly.
    """

    choices: tuple[str, ...]

    def __post_init__(self) -> None:
        check_choices("floor_texture.choices", self.choices, const.FLOOR_TEXTURES)


@register("floor_texture", kind=RUNTIME, tags=("visual", "scene"), params=FloorTextureParams)
class FloorTexture(Variation):
    """Values: ``{"texture": name}``."""

    def sample(self, rng: np.random.Generator) -> dict:
        return {"texture": str(rng.choice(self.params.choices))}

    def apply(self, env: Any, values: Mapping) -> None:
        env.set_floor(values["texture"])

    def contains(self, values: Mapping) -> bool:
        return values["texture"] in self.params.choices

    def disjoint_from(self, other: Variation) -> bool:
        return isinstance(other, FloorTexture) and not set(self.params.choices) & set(other.params.choices)


@dataclasses.dataclass(frozen=True)
class ObjectColourParams:
    """Attributes:
    rgb: [low, high] of every colour channel, drawn independently per object (authors: [0, 1]).
    objects: which objects are recoloured.
    """

    rgb: tuple[float, float]
    objects: tuple[str, ...] = const.OBJECTS

    def __post_init__(self) -> None:
        check_range("object_colour.rgb", self.rgb)
        check_choices("object_colour.objects", self.objects, const.OBJECTS)


@register("object_colour", kind=RUNTIME, tags=("visual", "scene"), params=ObjectColourParams)
class ObjectColour(Variation):
    """Values: ``{object: [r, g, b]}``."""

    def sample(self, rng: np.random.Generator) -> dict:
        return {obj: uniform(rng, self.params.rgb, size=3) for obj in self.params.objects}

    def apply(self, env: Any, values: Mapping) -> None:
        for obj, rgb in values.items():
            mat = mujoco.mj_name2id(env.next_model, mujoco.mjtObj.mjOBJ_MATERIAL, f"{obj}_mat")
            env.edit_model("mat_rgba", mat, [*rgb, 1.0])

    def contains(self, values: Mapping) -> bool:
        return set(values) == set(self.params.objects) and all(within(v, self.params.rgb) for v in values.values())


@dataclasses.dataclass(frozen=True)
class LightingParams:
    """Per scene light, relative to its nominal values (the authors' code).

    Attributes:
        direction_deg: the light direction turns about a random axis by an angle in [low, high]
            (authors: up to 0.5 rad = 28.6 deg).
        ambient, diffuse, specular: [low, high] added to each channel (authors: +-0.1).
        off_probability: chance that the light goes out (authors: 0.5); ours then falls back to
            ``off_ambient`` / ``off_diffuse``, the authors' headlight-only levels, since our
            headlight is folded into this light.
        off_ambient, off_diffuse: the fallback levels.
    """

    direction_deg: tuple[float, float]
    ambient: tuple[float, float]
    diffuse: tuple[float, float]
    specular: tuple[float, float]
    off_probability: float
    off_ambient: float
    off_diffuse: float

    def __post_init__(self) -> None:
        for name in ("direction_deg", "ambient", "diffuse", "specular"):
            check_range(f"lighting.{name}", getattr(self, name))
        if not 0.0 <= self.off_probability <= 1.0:
            raise ValueError(f"lighting.off_probability must be in [0, 1], got {self.off_probability}")


@register("lighting", kind=RUNTIME, tags=("visual", "scene"), params=LightingParams)
class Lighting(Variation):
    """Values: ``{"axis": [3], "angle_deg", "ambient": [3], "diffuse": [3], "specular": [3], "off"}``."""

    def sample(self, rng: np.random.Generator) -> dict:
        p = self.params
        axis = rng.normal(size=3)
        return {
            "axis": (axis / np.linalg.norm(axis)).tolist(), "angle_deg": uniform(rng, p.direction_deg),
            "ambient": uniform(rng, p.ambient, 3), "diffuse": uniform(rng, p.diffuse, 3),
            "specular": uniform(rng, p.specular, 3), "off": bool(rng.uniform() < p.off_probability),
        }  # fmt: skip

    def apply(self, env: Any, values: Mapping) -> None:
        p, model = self.params, env.next_model
        for light in range(model.nlight):
            direction = _rotate(env.nominal_value("light_dir", light), values["axis"], values["angle_deg"])
            env.edit_model("light_dir", light, direction / np.linalg.norm(direction))
            for field in ("ambient", "diffuse", "specular"):
                env.edit_model(f"light_{field}", light, env.nominal_value(f"light_{field}", light) + values[field])
            if values["off"]:
                env.edit_model("light_ambient", light, [p.off_ambient] * 3)
                env.edit_model("light_diffuse", light, [p.off_diffuse] * 3)

    def contains(self, values: Mapping) -> bool:
        p = self.params
        return (
            within(values["angle_deg"], p.direction_deg) and within(values["ambient"], p.ambient)
            and within(values["diffuse"], p.diffuse) and within(values["specular"], p.specular)
            and (p.off_probability > 0 or not values["off"])
        )  # fmt: skip


@dataclasses.dataclass(frozen=True)
class CameraPoseParams:
    """Attributes:
    translation_m: [low, high] added to each axis of the camera position (in its mount frame).
    rotation_deg: [low, high] of the angle of a rotation about a random axis (normalised
        Gaussian), applied in the camera frame.
    cameras: which cameras move (only the observed wrist cameras, unlike the authors' modder).
    """

    translation_m: tuple[float, float]
    rotation_deg: tuple[float, float]
    cameras: tuple[str, ...] = const.WRIST_CAMERAS

    def __post_init__(self) -> None:
        check_range("camera_pose.translation_m", self.translation_m)
        check_range("camera_pose.rotation_deg", self.rotation_deg)
        check_choices("camera_pose.cameras", self.cameras)


@register("camera_pose", kind=RUNTIME, tags=("visual", "camera"), params=CameraPoseParams)
class CameraPose(Variation):
    """Values: ``{camera: {"translation_m": [3], "axis": [3], "angle_deg"}}``."""

    def sample(self, rng: np.random.Generator) -> dict:
        out = {}
        for cam in self.params.cameras:
            axis = rng.normal(size=3)
            out[cam] = {
                "translation_m": uniform(rng, self.params.translation_m, 3),
                "axis": (axis / np.linalg.norm(axis)).tolist(), "angle_deg": uniform(rng, self.params.rotation_deg),
            }  # fmt: skip
        return out

    def apply(self, env: Any, values: Mapping) -> None:
        model = env.next_model
        for cam, v in values.items():
            cid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, cam)
            if cid < 0:
                raise KeyError(f"camera_pose: the model has no camera {cam!r}")
            env.edit_model("cam_pos", cid, env.nominal_value("cam_pos", cid) + v["translation_m"])
            turn, quat = np.empty(4), np.empty(4)
            mujoco.mju_axisAngle2Quat(turn, np.asarray(v["axis"]), np.radians(v["angle_deg"]))
            mujoco.mju_mulQuat(quat, env.nominal_value("cam_quat", cid), turn)
            env.edit_model("cam_quat", cid, quat)

    def contains(self, values: Mapping) -> bool:
        p = self.params
        return set(values) == set(p.cameras) and all(
            within(v["translation_m"], p.translation_m) and within(v["angle_deg"], p.rotation_deg)
            for v in values.values()
        )


def _rotate(vec: np.ndarray, axis: list[float], angle_deg: float) -> np.ndarray:
    quat, out = np.empty(4), np.empty(3)
    mujoco.mju_axisAngle2Quat(quat, np.asarray(axis, dtype=float), np.radians(angle_deg))
    mujoco.mju_rotVecQuat(out, np.asarray(vec, dtype=float), quat)
    return out

"""Grasp pose variation (paper §III-C): where the gripper holds each object."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from auginsert.env import Grasp
from auginsert.variations.base import RUNTIME, Variation, register
from auginsert.variations.ranges import check_choices, check_range, misses, uniform, within

OBJECTS = ("peg", "hole")


@dataclasses.dataclass(frozen=True)
class GraspPoseParams:
    """Per object, drawn independently for the peg and the hole.

    Attributes:
        x_m: shift along the finger pads [low, high] (paper: +-1.7 cm).
        z_m: object further out along the approach axis [low, high] (paper: [0, 1.4] cm).
        y_rot_deg: rotation about the finger-closing axis [low, high] (paper eval: +-10 deg;
            training instances have none: [0, 0]).
        z_rot_deg: roll about the insertion axis, one of these (paper: 0, 90, 180, 270).
        thin_peg_x_scale: factor on the peg's ``x_m`` when its body is thin (paper: 0.6).
        objects: which objects vary.
    """

    x_m: tuple[float, float]
    z_m: tuple[float, float]
    y_rot_deg: tuple[float, float]
    z_rot_deg: tuple[float, ...]
    thin_peg_x_scale: float
    objects: tuple[str, ...] = OBJECTS

    def __post_init__(self) -> None:
        for name in ("x_m", "z_m", "y_rot_deg"):
            check_range(f"grasp_pose.{name}", getattr(self, name))
        check_choices("grasp_pose.z_rot_deg", self.z_rot_deg)
        check_choices("grasp_pose.objects", self.objects, OBJECTS)
        if not 0.0 < self.thin_peg_x_scale <= 1.0:
            raise ValueError(f"grasp_pose.thin_peg_x_scale must be in (0, 1], got {self.thin_peg_x_scale}")


@register("grasp_pose", kind=RUNTIME, tags=("pose", "physical"), params=GraspPoseParams)
class GraspPose(Variation):
    """Values: ``{object: {x_m, z_m, y_rot_deg, z_rot_deg}}``; the peg's ``x_m`` is scaled on a thin
    peg when applied. The object's world pose stays fixed; the gripper moves on it."""

    def sample(self, rng: np.random.Generator) -> dict:
        p = self.params
        return {
            obj: {
                "x_m": uniform(rng, p.x_m),
                "z_m": uniform(rng, p.z_m),
                "y_rot_deg": uniform(rng, p.y_rot_deg),
                "z_rot_deg": float(rng.choice(p.z_rot_deg)),
            }  # fmt: skip
            for obj in p.objects
        }

    def apply(self, env: Any, values: Mapping) -> None:
        thin = env.next_structure.peg_body.endswith("-thin")
        for obj, v in values.items():
            scale = self.params.thin_peg_x_scale if obj == "peg" and thin else 1.0
            env.set_grasp(
                obj, Grasp(x_m=v["x_m"] * scale, z_m=v["z_m"], y_rot_deg=v["y_rot_deg"], z_rot_deg=v["z_rot_deg"])
            )

    def contains(self, values: Mapping) -> bool:
        p = self.params
        return set(values) == set(p.objects) and all(
            within(v["x_m"], p.x_m) and within(v["z_m"], p.z_m) and within(v["y_rot_deg"], p.y_rot_deg)
            and v["z_rot_deg"] in p.z_rot_deg
            for v in values.values()
        )  # fmt: skip

    def disjoint_from(self, other: Variation) -> bool:
        """Disjoint when draws of ``other`` almost surely miss one of this entry's ranges (a
        continuous y-rotation misses a training range of zero width; a zero-width one inside a
        training range does not) or their z-rotation sets do not meet."""
        if not isinstance(other, GraspPose):
            return False
        a, b = self.params, other.params
        ranges = any(misses(getattr(a, n), getattr(b, n)) for n in ("x_m", "z_m", "y_rot_deg"))
        return ranges or not set(a.z_rot_deg) & set(b.z_rot_deg)

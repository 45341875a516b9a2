"""Physical variations: peg/hole shape and body shape (structural), and a generic model-attribute
setter (runtime) so a new physical factor (friction, mass, damping...) is a config entry."""

from __future__ import annotations

import dataclasses
import fnmatch
from collections.abc import Mapping
from typing import Any

import mujoco
import numpy as np

from auginsert.env import objects
from auginsert.variations.base import RUNTIME, STRUCTURAL, Variation, register
from auginsert.variations.ranges import check_choices, check_range, uniform, within

BODIES = tuple(objects.BODIES)
PEG_BODIES = BODIES + tuple(f"{b}-thin" for b in BODIES)


@dataclasses.dataclass(frozen=True)
class PegHoleShapeParams:
    """Attributes:
    choices: shape names (``objects.SHAPES`` or keys of ``outlines``), drawn uniformly; peg and
        hole always share the shape.
    outlines: new shapes as data: name -> list of (x, z) points in mm.
    """

    choices: tuple[str, ...]
    outlines: dict[str, tuple[tuple[float, float], ...]] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        check_choices("peg_hole_shape.choices", self.choices, tuple(objects.SHAPES) + tuple(self.outlines))
        for name, points in self.outlines.items():
            objects.shape_outline(points)  # raises on an invalid polygon
            if name in objects.SHAPES:
                raise ValueError(f"peg_hole_shape.outlines: {name!r} is a built-in shape; pick another name")


@register("peg_hole_shape", kind=STRUCTURAL, tags=("physical", "shape"), params=PegHoleShapeParams)
class PegHoleShape(Variation):
    """Values: ``{"shape": name}``."""

    def sample(self, rng: np.random.Generator) -> dict:
        shape = str(rng.choice(self.params.choices))
        if shape in self.params.outlines:  # the points travel with the name: checks compare content
            return {"shape": shape, "outline": [list(p) for p in self.params.outlines[shape]]}
        return {"shape": shape}

    def apply(self, env: Any, values: Mapping) -> None:
        shape = values["shape"]
        env.set_structure(dataclasses.replace(env.next_structure, shape=shape, outline=self.params.outlines.get(shape)))

    def contains(self, values: Mapping) -> bool:
        """By outline, not name: a shape given as points equal to a choice's outline is that choice."""
        if "outline" not in values and values["shape"] not in objects.SHAPES:
            return values["shape"] in self.params.choices
        drawn = objects.shape_outline(values.get("outline", values["shape"]))
        return any(_same_outline(drawn, self._outline(c)) for c in self.params.choices)

    def disjoint_from(self, other: Variation) -> bool:
        """No outline of ``other`` equals one of ours (whatever either is called)."""
        if not isinstance(other, PegHoleShape):
            return False
        ours = [self._outline(c) for c in self.params.choices]
        return not any(_same_outline(other._outline(c), mine) for c in other.params.choices for mine in ours)

    def _outline(self, name: str):
        return objects.shape_outline(self.params.outlines.get(name, name))


def _same_outline(a, b) -> bool:
    """Two cross-sections cover the same area (to 0.1 % of it: rounding in the point lists)."""
    return a.symmetric_difference(b).area <= 1e-3 * max(a.area, b.area)


@dataclasses.dataclass(frozen=True)
class BodyShapeParams:
    """Attributes:
    peg: peg body choices (``cube``, ``cylinder``, ``octagonal``, or their ``-thin`` variants).
    hole: hole body choices (never thin). Peg and hole are drawn independently.
    """

    peg: tuple[str, ...]
    hole: tuple[str, ...]

    def __post_init__(self) -> None:
        check_choices("body_shape.peg", self.peg, PEG_BODIES)
        check_choices("body_shape.hole", self.hole, BODIES)


@register("body_shape", kind=STRUCTURAL, tags=("physical", "shape"), params=BodyShapeParams)
class BodyShape(Variation):
    """Values: ``{"peg_body": name, "hole_body": name}``."""

    def sample(self, rng: np.random.Generator) -> dict:
        return {"peg_body": str(rng.choice(self.params.peg)), "hole_body": str(rng.choice(self.params.hole))}

    def apply(self, env: Any, values: Mapping) -> None:
        env.set_structure(
            dataclasses.replace(env.next_structure, peg_body=values["peg_body"], hole_body=values["hole_body"])
        )

    def contains(self, values: Mapping) -> bool:
        return values["peg_body"] in self.params.peg and values["hole_body"] in self.params.hole

    def disjoint_from(self, other: Variation) -> bool:
        """(peg, hole) pairs cannot meet if either side's choices are disjoint."""
        if not isinstance(other, BodyShape):
            return False
        a, b = self.params, other.params
        return not set(a.peg) & set(b.peg) or not set(a.hole) & set(b.hole)


# MJCF element -> (MuJoCo object type, model field prefix)
ELEMENTS = {
    "body": (mujoco.mjtObj.mjOBJ_BODY, "body"),
    "geom": (mujoco.mjtObj.mjOBJ_GEOM, "geom"),
    "light": (mujoco.mjtObj.mjOBJ_LIGHT, "light"),
    "material": (mujoco.mjtObj.mjOBJ_MATERIAL, "mat"),
    "camera": (mujoco.mjtObj.mjOBJ_CAMERA, "cam"),
    "joint": (mujoco.mjtObj.mjOBJ_JOINT, "dof"),  # damping, armature, frictionloss live per dof
}
MODES = ("absolute", "scale", "offset")


@dataclasses.dataclass(frozen=True)
class ModelAttributeParams:
    """Set an attribute of named model elements from a range or a choice list.

    Attributes:
        element: one of ``body``, ``geom``, ``light``, ``material``, ``camera``, ``joint``.
        names: element names or shell patterns (``peg_col*``); one value is drawn per entry.
        attribute: MJCF attribute as a MuJoCo model field without prefix (``friction`` ->
            ``geom_friction``, ``mass`` -> ``body_mass``, ``rgba`` -> ``mat_rgba``, ``damping`` ->
            ``dof_damping``).
        component: index into a vector attribute (``friction`` 0 = sliding); None = all.
        range: [low, high] to draw uniformly from; or
        choices: values to draw from (exactly one of the two).
        mode: ``absolute`` (set), ``scale`` (multiply the nominal) or ``offset`` (add to it).
    """

    element: str
    names: tuple[str, ...]
    attribute: str
    range: tuple[float, float] | None = None
    choices: tuple[float, ...] | None = None
    component: int | None = None
    mode: str = "absolute"

    def __post_init__(self) -> None:
        check_choices("model_attribute.element", [self.element], tuple(ELEMENTS))
        check_choices("model_attribute.mode", [self.mode], MODES)
        check_choices("model_attribute.names", self.names)
        if (self.range is None) == (self.choices is None):
            raise ValueError("model_attribute needs exactly one of 'range' or 'choices'")
        if self.range is not None:
            check_range("model_attribute.range", self.range)
        else:
            check_choices("model_attribute.choices", self.choices)

    @property
    def field(self) -> str:
        """The MjModel field written."""
        return f"{ELEMENTS[self.element][1]}_{self.attribute}"


@register("model_attribute", kind=RUNTIME, tags=("physical", "generic"), params=ModelAttributeParams)
class ModelAttribute(Variation):
    """Values: ``{"values": [one number per ``names`` entry]}``."""

    def sample(self, rng: np.random.Generator) -> dict:
        p = self.params
        draw = (lambda: uniform(rng, p.range)) if p.range is not None else (lambda: float(rng.choice(p.choices)))
        return {"values": [draw() for _ in p.names]}

    def apply(self, env: Any, values: Mapping) -> None:
        p, model = self.params, env.next_model
        obj = ELEMENTS[p.element][0]
        if not hasattr(model, p.field):
            raise ValueError(f"model_attribute: MuJoCo models have no field {p.field!r} ({p.element}.{p.attribute})")
        all_names = [mujoco.mj_id2name(model, obj, i) or "" for i in range(_count(model, p.element))]
        for pattern, value in zip(p.names, values["values"], strict=True):
            ids = [i for i, n in enumerate(all_names) if fnmatch.fnmatchcase(n, pattern)]
            if not ids:
                raise KeyError(f"model_attribute: no {p.element} matches {pattern!r}")
            for i in ids:
                row = int(model.jnt_dofadr[i]) if p.element == "joint" else i
                env.edit_model(p.field, row, self._new_row(env.nominal_value(p.field, row), value))

    def _new_row(self, nominal: np.ndarray, value: float) -> np.ndarray:
        new = np.array(nominal, dtype=float, copy=True)
        target = new[..., self.params.component] if self.params.component is not None else new
        target = {"absolute": value, "scale": target * value, "offset": target + value}[self.params.mode]
        if self.params.component is not None:
            new[..., self.params.component] = target
            return new
        return np.broadcast_to(np.asarray(target, dtype=float), new.shape).copy()

    def contains(self, values: Mapping) -> bool:
        p = self.params
        vals = values["values"]
        ok = [within(v, p.range) if p.range is not None else v in p.choices for v in vals]
        return len(vals) == len(p.names) and all(ok)

    def same_target(self, other: Variation) -> bool:
        return isinstance(other, ModelAttribute) and (self.params.field, self.params.names) == (
            other.params.field,
            other.params.names,
        )

    def disjoint_from(self, other: Variation) -> bool:
        if not isinstance(other, ModelAttribute) or (self.params.field, self.params.names) != (
            other.params.field,
            other.params.names,
        ):
            return False
        a, b = self.params, other.params
        if a.choices is not None and b.choices is not None:
            return not set(a.choices) & set(b.choices)
        if a.range is not None and b.range is not None:
            return a.range[1] < b.range[0] or b.range[1] < a.range[0]
        return False


def _count(model: mujoco.MjModel, element: str) -> int:
    return {"body": model.nbody, "geom": model.ngeom, "light": model.nlight, "material": model.nmat,
            "camera": model.ncam, "joint": model.njnt}[element]  # fmt: skip

"""The variation registry and strict params parsing (no MuJoCo needed for most of it)."""

import dataclasses

import pytest

from auginsert import variations
from auginsert.variations import base


@dataclasses.dataclass(frozen=True)
class _DummyParams:
    scale: tuple[float, float]
    label: str = "x"


def test_register_build_and_reject_duplicates(monkeypatch):
    monkeypatch.setattr(base, "_REGISTRY", dict(base._REGISTRY))

    @variations.register("dummy_kind", kind=variations.RUNTIME, tags=("test",), params=_DummyParams)
    class Dummy(variations.Variation):
        def sample(self, rng):
            return {"v": float(rng.uniform(*self.params.scale))}

        def apply(self, env, values):
            pass

        def contains(self, values):
            return self.params.scale[0] <= values["v"] <= self.params.scale[1]

    assert "dummy_kind" in variations.names(tag="test")
    var = variations.build({"type": "dummy_kind", "scale": [1, 2]})
    assert isinstance(var, Dummy) and var.params.scale == (1.0, 2.0)
    with pytest.raises(ValueError, match="already registered"):
        variations.register("dummy_kind", kind=variations.RUNTIME, tags=(), params=_DummyParams)(Dummy)


def test_unknown_kind_lists_the_known_ones():
    with pytest.raises(KeyError, match=r"unknown variation kind 'grasp'.*grasp_pose"):
        variations.build({"type": "grasp"})
    with pytest.raises(ValueError, match="has no 'type'"):
        variations.build({"choices": ["key"]})


def test_params_errors_name_the_field():
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['choice'\]; allowed: \['choices', 'outlines'\]"):
        variations.build({"type": "peg_hole_shape", "choice": ["key"]})
    with pytest.raises(ValueError, match=r"missing key\(s\) \['hole'\]"):
        variations.build({"type": "body_shape", "peg": ["cube"]})
    with pytest.raises(ValueError, match=r"unknown choice\(s\) \['star'\]"):
        variations.build({"type": "peg_hole_shape", "choices": ["star"]})
    with pytest.raises(ValueError, match=r"low <= high"):
        variations.build({"type": "camera_pose", "translation_m": [0.04, -0.04], "rotation_deg": [0, 5]})
    with pytest.raises(ValueError, match="exactly one of 'range' or 'choices'"):
        variations.build({"type": "model_attribute", "element": "geom", "names": ["floor"], "attribute": "friction"})


def test_kinds_declare_rebuild_or_runtime():
    assert variations.get("peg_hole_shape").kind == variations.STRUCTURAL
    assert variations.get("body_shape").kind == variations.STRUCTURAL
    for name in ("grasp_pose", "lighting", "camera_pose", "sensor_noise", "floor_texture", "object_colour"):
        assert variations.get(name).kind == variations.RUNTIME


def test_set_members_draw_independent_streams():
    import numpy as np

    shape = {"type": "peg_hole_shape", "choices": ["key", "circle", "cross"]}
    colour = {"type": "object_colour", "rgb": [0.0, 1.0]}
    alone = variations.VariationSet.from_entries("a", [colour]).sample(np.random.default_rng(0))
    both = variations.VariationSet.from_entries("b", [shape, colour]).sample(np.random.default_rng(0))
    assert both["object_colour"] == alone["object_colour"]
    with pytest.raises(ValueError, match="duplicate entries"):
        variations.VariationSet.from_entries("c", [colour, colour])


def test_seeding_gives_independent_reproducible_streams():
    from auginsert.utils.seeding import episode_rng

    a = episode_rng(1, "augment", 3, 2).random(4)
    assert (a == episode_rng(1, "augment", 3, 2).random(4)).all()
    assert not (a == episode_rng(1, "augment", 3, 1).random(4)).any()
    assert not (a == episode_rng(1, "evaluate", 3, 2).random(4)).any()
    with pytest.raises(KeyError, match="unknown stage"):
        episode_rng(1, "augmentation", 0)

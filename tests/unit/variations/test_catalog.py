"""The variations: config section: the paper's instances, disjointness, and a factor added in YAML."""

import copy
import json
import pathlib

import numpy as np
import pytest
import yaml

from auginsert.variations.catalog import ALL_VARIATIONS, CANONICAL, load_catalog

ROOT = pathlib.Path(__file__).resolve().parents[3]
SECTION = yaml.safe_load((ROOT / "config/config.yaml").read_text())["variations"]


@pytest.fixture(scope="module")
def catalog():
    return load_catalog(SECTION)


def test_six_factors_and_derived_conditions(catalog):
    factors = ["grasp_pose", "peg_hole_shape", "body_shape", "scene_appearance", "camera_pose", "sensor_noise"]
    assert list(catalog.factors) == factors
    assert catalog.eval_conditions == [CANONICAL, *factors, ALL_VARIATIONS]
    assert catalog.eval_condition(CANONICAL).members == ()
    assert len(catalog.eval_condition(ALL_VARIATIONS).members) == 8
    assert {k for k, _ in catalog.train_set("base").members} == {
        "grasp_pose/grasp_pose", "peg_hole_shape/peg_hole_shape", "body_shape/body_shape"}  # fmt: skip


@pytest.mark.parametrize("factor", ["grasp_pose", "peg_hole_shape", "body_shape", "scene_appearance"])
def test_table1_factors_keep_train_and_eval_apart(catalog, factor):
    assert catalog.factors[factor].disjoint
    condition = catalog.condition(factor)
    varset = condition.variation_set()
    for seed in range(30):
        condition.check(varset.sample(np.random.default_rng(seed)))


def test_the_paper_instances(catalog):
    shapes = catalog.eval_condition("peg_hole_shape").members[0][1].params.choices
    assert set(shapes) == {"arrow", "u", "pentagon", "line", "hexagon", "diamond"}
    floors = catalog.eval_condition("scene_appearance").members[0][1].params.choices
    assert len(floors) == 14
    grasp = catalog.train_set("base").members[0][1].params
    assert grasp.y_rot_deg == (0.0, 0.0) and set(grasp.z_rot_deg) == {0, 90, 180, 270}


def test_overlapping_instances_of_a_disjoint_factor_are_refused():
    bad = copy.deepcopy(SECTION)
    bad["factors"]["peg_hole_shape"]["eval"][0]["choices"].append("key")
    with pytest.raises(ValueError, match="peg_hole_shape: training and evaluation instances overlap"):
        load_catalog(bad)


def test_errors_name_factor_and_entry():
    bad = copy.deepcopy(SECTION)
    bad["factors"]["camera_pose"]["eval"][0]["rotation"] = [0, 5]
    with pytest.raises(ValueError, match=r"camera_pose\.eval\[0\].*unknown key\(s\) \['rotation'\]"):
        load_catalog(bad)
    bad = copy.deepcopy(SECTION)
    bad["train_sets"]["base"].append("grasp")
    with pytest.raises(ValueError, match=r"train_sets\.base: unknown factor\(s\) \['grasp'\]"):
        load_catalog(bad)


NEW_FACTOR = """
object_friction:
  disjoint: true
  train:
    - {type: model_attribute, element: geom, names: ["peg_col*", "hole_col*"], attribute: friction,
       component: 0, range: [0.005, 0.02]}
  eval:
    - {type: model_attribute, element: geom, names: ["peg_col*", "hole_col*"], attribute: friction,
       component: 0, range: [0.2, 0.4]}
"""


def test_a_new_factor_purely_in_yaml_is_sampled_applied_and_recorded(env_noimg):
    section = copy.deepcopy(SECTION)
    section["factors"].update(yaml.safe_load(NEW_FACTOR))
    catalog = load_catalog(section)
    assert "object_friction" in catalog.eval_conditions
    varset = catalog.eval_condition("object_friction")
    values = varset.sample(np.random.default_rng(0))
    recorded = json.loads(json.dumps(values))  # episodes store their values as JSON
    peg_mu, hole_mu = recorded["object_friction/model_attribute"]["values"]
    assert 0.2 <= peg_mu <= 0.4 and 0.2 <= hole_mu <= 0.4
    try:
        varset.apply(env_noimg, recorded)
        env_noimg.reset()
        import mujoco

        geom = mujoco.mj_name2id(env_noimg.mj_model, mujoco.mjtObj.mjOBJ_GEOM, "peg_col0")
        assert env_noimg.mj_model.geom_friction[geom, 0] == pytest.approx(peg_mu)
        assert env_noimg.mj_model.geom_friction[geom, 1] == pytest.approx(0.3)  # other components kept
    finally:
        env_noimg.clear_variations()
        env_noimg.reset()
    assert env_noimg.mj_model.geom_friction[geom, 0] == pytest.approx(0.01)


def _cross_points_mm() -> list[list[float]]:
    from auginsert.env import objects

    coords = np.asarray(objects.shape_outline("cross").exterior.coords)[:-1] / objects.MM
    return [[round(float(x), 6), round(float(z), 6)] for x, z in coords]


def _grasp_point_eval(section):
    section["factors"]["grasp_pose"]["train"][0]["y_rot_deg"] = [-10.0, 10.0]
    section["factors"]["grasp_pose"]["eval"][0]["y_rot_deg"] = [0.0, 0.0]


def _renamed_training_shape(section):
    section["factors"]["peg_hole_shape"]["eval"] = [
        {"type": "peg_hole_shape", "choices": ["plus"], "outlines": {"plus": _cross_points_mm()}}
    ]


def _foreign_factor_trains_on_eval(section):
    section["factors"]["more_shapes"] = {"disjoint": False, "train": [{"type": "peg_hole_shape", "choices": ["arrow"]}],
                                         "eval": [{"type": "peg_hole_shape", "choices": ["arrow"]}]}  # fmt: skip
    section["train_sets"]["more"] = ["more_shapes"]


def _no_eval_instances(section):
    section["factors"]["camera_pose"]["eval"] = []


BROKEN_SECTIONS = [
    (_grasp_point_eval, "variations.factors.grasp_pose: training and evaluation instances overlap"),
    (_renamed_training_shape, "variations.factors.peg_hole_shape: training and evaluation instances overlap"),
    (
        _foreign_factor_trains_on_eval,
        "variations.train_sets.more: training entry 'more_shapes/peg_hole_shape' of "
        "factor 'more_shapes' overlaps the evaluation instances",
    ),  # fmt: skip
    (_no_eval_instances, "variations.factors.camera_pose.eval: no evaluation instance"),
]


@pytest.mark.parametrize(("edit", "message"), BROKEN_SECTIONS, ids=lambda v: getattr(v, "__name__", ""))
def test_unsound_instance_sets_are_refused_naming_the_field(edit, message):
    bad = copy.deepcopy(SECTION)
    edit(bad)
    with pytest.raises(ValueError, match=message.replace(".", r"\.").replace("(", r"\(")):
        load_catalog(bad)


def test_a_zero_width_range_is_disjoint_only_on_the_training_side(catalog):
    grasp = catalog.factors["grasp_pose"]  # the paper's: training [0, 0], evaluation +-10 deg, loads
    assert grasp.train[0]["y_rot_deg"] == [0.0, 0.0] and grasp.eval[0]["y_rot_deg"] == [-10.0, 10.0]
    section = copy.deepcopy(SECTION)
    _grasp_point_eval(section)
    section["factors"]["grasp_pose"]["disjoint"] = False  # loads; every evaluation episode is a training one
    flipped = load_catalog(section)
    values = flipped.eval_condition("grasp_pose").sample(np.random.default_rng(0))
    assert flipped.train_set("base").members[0][1].contains(values["grasp_pose/grasp_pose"])


def test_a_shape_given_as_points_is_compared_by_outline_not_name():
    section = copy.deepcopy(SECTION)
    _renamed_training_shape(section)
    section["factors"]["peg_hole_shape"]["disjoint"] = False
    shapes = load_catalog(section)
    values = shapes.eval_condition("peg_hole_shape").sample(np.random.default_rng(0))
    assert values["peg_hole_shape/peg_hole_shape"]["shape"] == "plus"
    assert shapes.train_set("base").members[1][1].contains(values["peg_hole_shape/peg_hole_shape"])

"""Contract tests over every registered variation kind (a new kind is covered with no new test code,
once it has an entry in kind_examples.yaml)."""

import json
import pathlib

import numpy as np
import pytest
import yaml

from auginsert import variations
from auginsert.env import InitialCondition

EXAMPLES = yaml.safe_load((pathlib.Path(__file__).parent / "kind_examples.yaml").read_text())
START = InitialCondition((0.02, -0.002, 0.02), (0.4, 0.5, 0.6))
KINDS = variations.names()


def test_every_kind_has_an_example():
    assert sorted(EXAMPLES) == KINDS


@pytest.mark.parametrize("kind", KINDS)
def test_builds_from_its_config_entry(kind):
    var = variations.build(EXAMPLES[kind])
    assert isinstance(var, variations.get(kind)) and var.kind in (variations.STRUCTURAL, variations.RUNTIME)


@pytest.mark.parametrize("kind", KINDS)
def test_sampling_is_seeded_pure_json_and_in_bounds(kind):
    var = variations.build(EXAMPLES[kind])
    draws = [var.sample(np.random.default_rng(seed)) for seed in range(12)]
    assert var.sample(np.random.default_rng(3)) == draws[3]
    assert len({json.dumps(d, sort_keys=True) for d in draws}) > 1  # different seeds, different values
    assert all(var.contains(d) for d in draws)
    json.dumps(draws)


@pytest.fixture(scope="module")
def canonical_reference(env):
    env.clear_variations()
    obs = env.reset(START)
    return obs, {f: getattr(env.mj_model, f).copy() for f in _FIELDS}


_FIELDS = ("geom_matid", "mat_rgba", "light_dir", "light_ambient", "light_diffuse", "light_specular", "cam_pos",
           "cam_quat", "geom_friction", "body_mass", "body_pos", "body_quat")  # fmt: skip


@pytest.mark.parametrize("kind", KINDS)
def test_apply_steps_cleanly_and_clearing_restores_the_canonical_env(env, canonical_reference, kind):
    ref_obs, ref_model = canonical_reference
    var = variations.build(EXAMPLES[kind])
    varset = variations.VariationSet("contract", ((kind, var),))
    for seed in range(2):
        varset.apply(env, varset.sample(np.random.default_rng(seed)))
        obs = env.reset(START)
        for _ in range(50):
            obs, _, done, info = env.step(np.array([0.3, 0.0, -0.3]))
            assert all(np.all(np.isfinite(v)) for v in obs.values()) and np.all(np.isfinite(info["ft"]))
            if done:
                break
    env.clear_variations()
    obs = env.reset(START)
    for field, value in ref_model.items():
        np.testing.assert_array_equal(getattr(env.mj_model, field), value, err_msg=field)
    for key, value in ref_obs.items():
        np.testing.assert_array_equal(obs[key], value, err_msg=key)

"""The keyboard operator: what it may see and say, its traits, and the keyboard demo source."""

import dataclasses
import hashlib
import json

import h5py
import numpy as np
import pytest

from auginsert import dataset as io
from auginsert import demos
from auginsert.config import DemosConfig
from auginsert.demos.collect import SUCCESS_HOLD_STEPS
from auginsert.demos.operator import LATERAL_AXES, KeyboardOperator, OperatorParams, OperatorTraits
from auginsert.demos.stats import explained, label_histogram
from auginsert.env import InitialCondition, make_env
from auginsert.env import constants as const
from auginsert.utils.seeding import episode_rng

HOLE_ROT = np.eye(3)  # truths below are given as world offsets


def _traits(**changes) -> OperatorTraits:
    traits = OperatorTraits.sample(OperatorParams(), np.random.default_rng(0))
    return dataclasses.replace(traits, **changes)


def _ramp(i):
    return np.full(12, 1e3 * i)


def _drive(traits, truths, seed=1, wrench=_ramp):
    op = KeyboardOperator(traits, np.random.default_rng(seed))
    return op, np.array([op.act(t, HOLE_ROT, ft=wrench(i)) for i, t in enumerate(truths)])


def _approach(n=60):
    """A peg offset that closes on the hole laterally, then goes in."""
    x = np.linspace(0.02, 0.0, n)
    y = np.where(np.arange(n) < n // 2, -0.0988, np.linspace(-0.0988, -0.078, n))
    return np.stack([x, y, -0.5 * x], axis=1)


def test_keys_are_what_a_keyboard_can_say():
    _, actions = _drive(_traits(), _approach())
    assert set(np.unique(actions)) <= {-1.0, 0.0, 1.0}


def test_it_sees_the_scene_a_reaction_delay_ago_with_its_bias_and_noise():
    traits = _traits(delay_steps=5, noise_m=(0.0, 0.0, 0.0), bias_m=(0.001, -0.002, 0.0005))
    truths = _approach()
    op, _ = _drive(traits, truths)
    seen = np.array(op._seen)
    np.testing.assert_allclose(seen[5:], truths[:-5] + traits.bias_m)
    np.testing.assert_allclose(seen[:5], np.repeat(truths[:1] + traits.bias_m, 5, axis=0))


def test_the_present_and_the_wrench_do_not_reach_its_keys():
    """Changing the last ``delay`` truths (and the wrench, always) changes no key before them."""
    traits, truths = _traits(delay_steps=4), _approach()
    _, actions = _drive(traits, truths)
    moved = truths.copy()
    moved[-4:] += 0.01
    _, again = _drive(traits, moved, wrench=lambda i: np.random.default_rng(i).normal(0.0, 500.0, 12))
    np.testing.assert_array_equal(actions, again)
    earlier = truths.copy()  # the check can fail: what it saw a delay ago does reach its keys
    earlier[:-4] += np.array([0.004, 0.0, -0.004])
    _, changed = _drive(traits, earlier)
    assert not np.array_equal(actions[4:], changed[4:])


def test_the_first_key_comes_after_the_reaction_delay():
    for delay in (4, 6):
        _, actions = _drive(_traits(delay_steps=delay), _approach())
        assert not actions[:delay].any() and actions[delay:].any()


def test_a_key_sends_its_press_then_repeats_after_the_repeat_delay():
    op = KeyboardOperator(_traits(max_taps=2, tap_interval_steps=3, repeat_delay_steps=10), np.random.default_rng(0))
    assert op.key_events(1) == [1.0]
    assert op.key_events(2) == [1.0, 0.0, 0.0, 1.0]  # two taps, three steps apart
    assert op.key_events(4) == [1.0] + [0.0] * 9 + [1.0] * 3  # held: press, delay, one event a step


def test_only_the_key_pressed_last_repeats():
    """A person who presses both lateral keys moves the first by one step; labels seldom hold two keys."""
    traits = _traits(one_axis=False, max_taps=1, repeat_delay_steps=10, noise_m=(0.0, 0.0, 0.0), bias_m=(0.0, 0.0, 0.0))
    truths = np.tile([0.015, -0.0988, -0.012], (40, 1))  # both off by 4-5 steps of motion, standing still
    op, actions = _drive(traits, truths)
    first = actions[traits.delay_steps :]
    x, z = first[:, 0], first[:, 2]
    assert op.log["holds"] >= 2  # the truth stands still, so the person tries again after watching
    assert x[0] == -1.0 and not x[1:14].any()  # the larger error: its press only
    assert z[0] == 0.0 and z[1] == 1.0 and not z[2:11].any() and z[11] == 1.0  # the second repeats
    assert not (np.abs(actions[:, list(LATERAL_AXES)]) > 0).all(axis=1).any()


def test_the_reading_noise_is_correlated_so_a_still_peg_looks_still():
    truths = np.tile([0.0, -0.0988, 0.0], (4000, 1))
    looks = {}
    for corr in (0.25, 0.0):
        traits = OperatorTraits.sample(OperatorParams(noise_corr_s=corr), np.random.default_rng(0))
        op = KeyboardOperator(traits, np.random.default_rng(1))
        moving = []
        for t in truths:
            op._truth.append(t)
            op._seen.append(op._look())
            moving.append(op._moving())
        noise = np.array(op._seen) - truths - traits.bias_m
        lag1 = np.corrcoef(noise[1:, 0], noise[:-1, 0])[0, 1]
        assert lag1 == pytest.approx(traits.noise_rho, abs=0.05)
        assert noise.std(0) == pytest.approx(traits.noise_m, rel=0.15)
        looks[corr] = np.mean(moving)
    assert traits.noise_rho == 0.0 and OperatorTraits.sample(OperatorParams(), np.random.default_rng(0)).noise_rho == (
        pytest.approx(np.exp(-1 / 5))
    )
    assert looks[0.25] < 0.1 < 0.25 < looks[0.0]  # white noise: a still peg "moves" on about a third of the steps


def test_traits_vary_per_demo_within_their_documented_ranges():
    p = OperatorParams()
    people = [OperatorTraits.sample(p, np.random.default_rng(k)) for k in range(200)]
    delays = {t.delay_steps for t in people}
    assert delays == {4, 5, 6}
    assert all(p.aligned_mm[0] <= t.aligned_mm <= p.aligned_mm[1] for t in people)
    assert all(t.delay_steps <= t.watch_steps <= t.delay_steps + p.watch_extra_steps[1] for t in people)
    assert 0.45 < np.mean([t.one_axis for t in people]) < 0.75
    assert {t.repeat_delay_steps for t in people} == {10}  # 0.5 s at the loop's 20 Hz
    assert {t.max_taps for t in people} == {1, 2, 3} and {t.tap_interval_steps for t in people} == {2, 3, 4}
    bias_px = np.array([t.bias_m for t in people]) / [const.view_pixel_m(v) for v in ("overhead",) * 2 + ("frontview",)]
    assert 0.8 < bias_px.std() < 1.2  # one pixel of the view that shows the axis
    assert OperatorTraits.sample(p, np.random.default_rng(3)) == OperatorTraits.sample(p, np.random.default_rng(3))


def test_a_pixel_of_the_authors_views():
    assert const.view_pixel_m("overhead") == pytest.approx(0.000906, abs=1e-6)  # 0.7 m away, fovy 45, 640 px
    assert const.view_pixel_m("frontview") == pytest.approx(0.001298, abs=1e-6)


@pytest.fixture(scope="module")
def keyboard_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("keyboard") / "demos.hdf5"
    demos.run(DemosConfig(source="keyboard", seed=5, n_train=2, n_valid=1), path)
    return path


def test_keyboard_source_writes_key_labels_and_the_person(keyboard_file):
    with h5py.File(keyboard_file, "r") as f:
        for key in ("demo_0", "demo_1", "demo_2"):
            g = f["data"][key]
            assert set(np.unique(g["actions"][()])) <= {-1.0, 0.0, 1.0} and "key_actions" not in g
            spec = io.read_attrs(g)["episode"]
            assert spec["source"] == "keyboard" and spec["success"]
            assert set(spec["operator"]) == {f.name for f in dataclasses.fields(OperatorTraits)}
            assert spec["operator_decisions"]["pushes"] >= 1
            person = OperatorTraits.sample(OperatorParams(), episode_rng(5, "operator", int(key[5:])))
            assert spec["operator"] == json.loads(json.dumps(dataclasses.asdict(person)))  # one per demo, any attempt


def test_a_keyboard_demo_ends_once_success_has_held_five_steps(keyboard_file):
    env = make_env(seed=0, use_images=False, step_after_done=True)
    with h5py.File(keyboard_file, "r") as f:
        for key in ("demo_0", "demo_1", "demo_2"):
            g = f["data"][key]
            spec = io.read_attrs(g)["episode"]
            env.clear_variations()
            env.reset(InitialCondition(**{k: tuple(v) for k, v in spec["initial"].items()}))
            success = [env.step(a)[3]["success"] for a in g["actions"][()]]
            assert success.index(True) + 1 == spec["success_step"]  # the replay is exact
            assert all(success[-(SUCCESS_HOLD_STEPS + 1) :]) and len(success) == spec["steps"]
            assert not success[-(SUCCESS_HOLD_STEPS + 2)]  # else it would have ended a step sooner
    env.close()


def test_keyboard_source_same_seed_byte_identical(keyboard_file, tmp_path):
    again = tmp_path / "again.hdf5"
    demos.run(DemosConfig(source="keyboard", seed=5, n_train=2, n_valid=1), again)
    assert hashlib.sha256(again.read_bytes()).digest() == hashlib.sha256(keyboard_file.read_bytes()).digest()


def test_measured_labels_keep_the_commands(keyboard_file, tmp_path):
    path = tmp_path / "measured.hdf5"
    demos.run(DemosConfig(source="keyboard", seed=5, n_train=2, n_valid=1, labels="eef_delta"), path)
    with h5py.File(path, "r") as f, h5py.File(keyboard_file, "r") as keys:
        g, k = f["data/demo_1"], keys["data/demo_1"]
        np.testing.assert_array_equal(g["actions"][()], k["eef_delta_actions"][()])
        np.testing.assert_array_equal(g["key_actions"][()], k["actions"][()])
    with pytest.raises(ValueError, match="demos.labels must be one of"):
        DemosConfig(source="keyboard", seed=0, n_train=1, n_valid=0, labels="keys")


def test_label_statistics():
    rng = np.random.default_rng(0)
    proprio = rng.normal(size=(2000, 14))
    ft = rng.normal(size=(2000, 32, 12))
    w = rng.normal(size=(14, 3))

    def split(sl, actions):
        return {"proprio": proprio[sl], "ft_history": ft[sl], "actions": actions[sl]}

    linear = proprio @ w
    fit = explained(split(slice(0, 1600), linear), split(slice(1600, None), linear))
    assert fit["proprio"] < 0.01 and fit["both"] < 0.05
    noise = rng.normal(size=(2000, 3))
    fit = explained(split(slice(0, 1600), noise), split(slice(1600, None), noise))
    assert fit["proprio"] > 0.9
    hist = label_histogram(np.array([[1.0, 0, 0], [0, 0, 0], [-1.0, 1.0, 0], [0.5, 0, 0]]))
    assert hist["x"] == [0.25, 0.0, 0.25, 0.25, 0.25] and (hist["no_key"], hist["one_axis"], hist["two_or_more"]) == (
        0.25,
        0.5,
        0.25,
    )

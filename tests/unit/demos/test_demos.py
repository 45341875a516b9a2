"""The demos stage: robomimic layout, determinism, import validation, keyboard teleoperation."""

import hashlib
import json

import h5py
import numpy as np
import pytest

from auginsert import dataset as io
from auginsert import demos
from auginsert.config import DemosConfig
from auginsert.demos.collect import SUCCESS_HOLD_STEPS
from auginsert.demos.teleop import TeleopSession
from auginsert.env import InitialCondition, make_env


@pytest.fixture(scope="module")
def demo_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("demos") / "demos.hdf5"
    demos.run(DemosConfig(source="scripted", seed=5, n_train=3, n_valid=1), path)
    return path


def test_robomimic_layout(demo_file):
    with h5py.File(demo_file, "r") as f:
        keys = list(f["data"])
        assert keys == [f"demo_{i}" for i in range(4)]
        assert f["data"].attrs["total"] == sum(f["data"][k]["actions"].shape[0] for k in keys)
        env_args = json.loads(f["data"].attrs["env_args"])
        assert env_args["env_name"] == "auginsert.env.InsertionEnv"
        masks = io.masks(f)
        assert len(masks["train"]) == 3 and len(masks["valid"]) == 1 and not set(masks["train"]) & set(masks["valid"])
        for key in keys:
            g = f["data"][key]
            n = g.attrs["num_samples"]
            assert g["actions"].shape == (n, 3) and g["states"].shape[0] == n and g["eef_delta_actions"].shape == (n, 3)
            assert g["dones"][-1] == 1 and g["dones"][:-1].sum() == 0
            spec = io.read_attrs(g)["episode"]
            assert spec["success"] and set(spec) >= {"initial", "structure", "grasps", "seed"}
            assert not spec["limit_crossed"] and spec["peak_force_n"] <= 100.0  # scripted demos are strict


def test_same_seed_gives_a_byte_identical_file(demo_file, tmp_path):
    again = tmp_path / "again.hdf5"
    demos.run(DemosConfig(source="scripted", seed=5, n_train=3, n_valid=1), again)
    assert hashlib.sha256(again.read_bytes()).digest() == hashlib.sha256(demo_file.read_bytes()).digest()


def test_commanded_actions_replay_the_demo_exactly(demo_file, env_noimg):
    with h5py.File(demo_file, "r") as f:
        g = f["data/demo_0"]
        actions, states = g["actions"][()], g["states"][()]
        spec = io.read_attrs(g)["episode"]
    env_noimg.clear_variations()
    env_noimg.reset(InitialCondition(**{k: tuple(v) for k, v in spec["initial"].items()}))
    for t, action in enumerate(actions):
        np.testing.assert_array_equal(np.concatenate([[env_noimg.mj_data.time], env_noimg.mj_data.qpos,
                                                      env_noimg.mj_data.qvel]), states[t])  # fmt: skip
        _, _, done, info = env_noimg.step(action)
    assert done and info["success"]


def test_import_validates_and_names_what_is_wrong(demo_file, tmp_path):
    ok = tmp_path / "imported.hdf5"
    demos.run(DemosConfig(source="import", import_path=str(demo_file), seed=5, n_train=3, n_valid=1), ok)
    with h5py.File(ok, "r") as f:
        assert io.read_attrs(f["data/demo_2"])["episode"]["source"] == "import"
    bad = tmp_path / "bad.hdf5"
    with h5py.File(demo_file, "r") as src, h5py.File(bad, "w") as dst:
        src.copy(src["data"], dst, name="data")
        del dst["data/demo_1/actions"]
        dst["data/demo_1/actions"] = np.zeros((5, 7))
    with pytest.raises(io.DemoFileError, match=r"data/demo_1/actions: shape \(5, 7\), expected \(T, 3\)"):
        demos.run(DemosConfig(source="import", import_path=str(bad), seed=5, n_train=3, n_valid=1), tmp_path / "x.h5")
    with pytest.raises(io.DemoFileError, match="no such file"):
        io.validate_demo_file(tmp_path / "missing.hdf5")
    with pytest.raises(ValueError, match="import_path is required"):
        DemosConfig(source="import", seed=0, n_train=1, n_valid=0)


def test_keyboard_session_saves_only_successes_once_held(tmp_path):
    env_noimg = make_env(seed=0, use_images=False, step_after_done=True)  # the success tail steps past done
    session = TeleopSession(env_noimg, seed=3)
    assert session.step(set()) is None and session.steps == 0 and session.state == "waiting"
    for _ in range(3):
        session.step({"w"})
    end = session.handle_key("q")
    assert end.reason == "discarded" and not end.saved and session.discarded == 1 and not session.episodes
    assert session.step({"w"}) is None and session.steps == 3  # ended: no step until the next reset
    session.next_episode()
    end = None
    for t in range(200):  # a scripted "human": back off, align key by key, then tap +y gently
        rel = env_noimg.peg_in_hole()
        world = env_noimg.object_rotation("hole") @ np.array([-rel[0], 0.0, -rel[2]])
        axis = int(np.argmax(np.abs(world)))
        if t < 2:
            key = "a"
        elif np.abs(world).max() > 0.002:
            key = {0: "ws", 1: "ad", 2: "fr"}[axis][int(world[axis] > 0)] if t % 2 else None
        else:
            key = "d" if t % 3 == 0 else None
        end = session.step({key} if key else set())
        if end:
            break
    assert end.reason == "success" and end.saved and len(session.episodes) == 1
    ep = session.episodes[0]
    assert set(np.abs(ep["actions"]).ravel()) <= {0.0, 1.0}  # a key is one full-speed 3 mm step
    spec = ep["attrs"]["episode"]
    assert spec["source"] == "teleop" and spec["steps"] == len(ep["actions"])
    assert spec["steps"] == spec["success_step"] + SUCCESS_HOLD_STEPS  # saved once success held 5 more steps
    session.handle_key("esc")
    assert not session.running
    path = tmp_path / "human.hdf5"
    session.save(path, n_valid=0)
    assert io.validate_demo_file(path) == ["demo_0"]
    env_noimg.close()


def test_a_success_hold_counts_again_after_a_lost_success():
    from auginsert.demos.collect import SuccessHold

    hold, successes = SuccessHold(hold_steps=2), [False, True, True, False, True, True, True]
    reached = [hold.update({"success": s, "step": i}, i + 1) for i, s in enumerate(successes)]
    assert reached == [False] * 6 + [True] and hold.first == {"success": True, "step": 1} and hold.first_step == 2
    first_only = SuccessHold(hold_steps=0)  # rollouts' and scripted demos' end: the first success
    assert [first_only.update({"success": s}, 1) for s in (False, True)] == [False, True]

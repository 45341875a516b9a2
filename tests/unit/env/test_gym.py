"""The gymnasium env: gymnasium's own checker, a vector env, the benchmark's episodes through it
step for step, and every bad argument named (the simulator runs for real)."""

import gymnasium
import numpy as np
import pytest
import yaml
from gymnasium.utils.env_checker import check_env

from auginsert.benchmark.examples import privileged_scripted
from auginsert.evaluate import plan_checked
from auginsert.gym import DEFAULT_CONFIG, ENV_ID, PegInHoleEnv
from auginsert.rollout import RolloutRunner, plan_episodes
from auginsert.variations.catalog import load_catalog

CONFIG = yaml.safe_load(DEFAULT_CONFIG.read_text())


def test_passes_gymnasium_env_checker():
    env = gymnasium.make(f"auginsert.gym:{ENV_ID}", condition="scene_appearance", render_mode="rgb_array")
    try:
        check_env(env.unwrapped)
        obs, _ = env.reset(seed=1)
        assert env.observation_space.contains(obs)
        frame = env.render()
        assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8 and frame.std() > 10
    finally:
        env.close()


def test_vector_env_of_four_runs_random_actions():
    envs = gymnasium.make_vec(ENV_ID, num_envs=4, vectorization_mode="sync", condition="all_variations",
                              modalities="no_vision")  # fmt: skip
    try:
        obs, infos = envs.reset(seed=0)
        assert obs["ft_history"].shape == (4, 32, 12) and obs["proprio"].shape == (4, 14)
        assert len({p.tobytes() for p in obs["proprio"]}) == 4  # each env its own start (seeds 0-3)
        assert set(infos["variations"]) >= {"grasp_pose/grasp_pose", "sensor_noise/sensor_noise"}
        envs.action_space.seed(0)
        for _ in range(10):
            obs, reward, terminated, truncated, infos = envs.step(envs.action_space.sample())
            assert envs.observation_space.contains(obs) and reward.shape == (4,)
        push = np.tile(np.array([0.0, 1.0, 0.0], np.float32), (4, 1))  # +y: into the hole, whatever the aim
        ended = np.zeros(4, bool)
        for _ in range(60):
            obs, reward, terminated, truncated, infos = envs.step(push)
            ended |= terminated | truncated
        assert ended.all()  # a blind push ends in the hole or at the force limit within 3 s
    finally:
        envs.close()


class _Recorder:
    """The scripted reference through the engine's ``act(batch, episodes, steps)``; keeps, per
    episode, every observation it was given and every action it returned."""

    def __init__(self) -> None:
        self.policy, self.seen = privileged_scripted(), {}

    def act(self, batch, episodes, steps):
        for e, s in zip(episodes, steps, strict=True):
            if s == 0:
                self.policy.reset(e)
                self.seen[e] = []
        actions = self.policy.act(batch, episodes)
        for b, e in enumerate(episodes):
            self.seen[e].append(({k: v[b].copy() for k, v in batch.items()}, actions[b].copy()))
        return actions


@pytest.mark.parametrize("condition", ["grasp_pose", "sensor_noise"])
def test_episode_i_is_the_benchmarks_episode_i(condition):
    """Episode i of a condition through the benchmark's engine and through the env under the same
    actions: the same variation values, the same observations at every step, the same ending."""
    catalog = load_catalog(CONFIG["variations"])
    held_out = catalog.condition(condition)
    plan = plan_checked(held_out, CONFIG["evaluate"]["seed"], 2)
    recorder = _Recorder()
    runner = RolloutRunner(list(held_out.entries), n_envs=2, workers=0, use_images=True, privileged=True)
    try:
        results = runner.run(recorder, plan)
    finally:
        runner.close()
    env = PegInHoleEnv(condition=condition, privileged=True)
    try:
        for i in (1, 0):  # out of order: an episode does not depend on the ones before it
            obs, info = env.reset(options={"episode": i})
            assert info["variations"] == plan[i][0] and info["episode"] == i
            steps = recorder.seen[i]
            for t, (seen, action) in enumerate(steps):
                assert obs.keys() == seen.keys()
                for key in seen:
                    np.testing.assert_array_equal(obs[key], seen[key], err_msg=f"episode {i} step {t} {key}")
                obs, reward, terminated, truncated, info = env.step(action)
                assert (terminated or truncated) == (t == len(steps) - 1)
            assert len(steps) == results[i]["steps"]
            assert info["success"] == results[i]["success"] and info["failure"] == results[i]["failure"]
            assert reward == float(results[i]["success"]) and truncated == (results[i]["failure"] == "horizon")
    finally:
        env.close()


def test_training_set_episodes_are_the_selection_rollouts():
    catalog = load_catalog(CONFIG["variations"])
    plan = plan_episodes(catalog.train_set("base"), CONFIG["train"]["rollout_seed"], "train", 3)
    env = PegInHoleEnv(train_set="base", modalities="no_vision")
    try:
        _, info = env.reset(options={"episode": 2})
        assert info["variations"] == plan[2][0] and info["condition"] == "base"
        _, a = env.reset(seed=7)
        _, b = env.reset(seed=7)
        assert a["variations"] == b["variations"] and a["episode"] is None
    finally:
        env.close()


def test_out_of_range_action_is_clipped_and_reported():
    env = PegInHoleEnv(modalities="no_vision")
    twin = PegInHoleEnv(modalities="no_vision")
    try:
        a, _ = env.reset(options={"episode": 0})
        twin.reset(options={"episode": 0})
        obs, _, _, _, info = env.step(np.array([0.0, 5.0, -3.0]))
        same, _, _, _, twin_info = twin.step(np.array([0.0, 1.0, -1.0]))
        assert info["action_clipped"] and not twin_info["action_clipped"]
        np.testing.assert_array_equal(obs["proprio"], same["proprio"])
        with pytest.raises(ValueError, match="finite"):
            env.step(np.array([np.nan, 0.0, 0.0]))
        with pytest.raises(ValueError, match=r"\(3,\)"):
            env.step(np.zeros(2))
    finally:
        env.close()
        twin.close()


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"condition": "moon_gravity"}, "unknown condition 'moon_gravity'"),
    ({"train_set": "everything"}, "unknown training set 'everything'"),
    ({"condition": "canonical", "train_set": "base"}, "not both"),
    ({"modalities": "smell"}, "modalities must be one of"),
    ({"render_mode": "human"}, "render_mode 'human'"),
    ({"config": "/nonexistent/config.yaml"}, "config /nonexistent/config.yaml not found"),
])  # fmt: skip
def test_bad_arguments_are_named(kwargs, match):
    with pytest.raises((ValueError, FileNotFoundError), match=match):
        PegInHoleEnv(**kwargs)


def test_bad_episode_option_is_named():
    env = PegInHoleEnv(modalities="no_vision")
    try:
        for bad in (-1, 1.5, "3", True):
            with pytest.raises(ValueError, match="options\\['episode'\\] must be an int >= 0"):
                env.reset(options={"episode": bad})
    finally:
        env.close()

"""The insertion env: observation contract, determinism, contact start, termination, grasp offsets."""

import numpy as np
import pytest

from auginsert.env import Grasp, InitialCondition, Structure, constants
from auginsert.env.insertion import CONTACT_DISTANCE_M
from auginsert.env.task import limit_crossed, outcome

ALIGNED = InitialCondition((0.0, 0.0, 0.0), (0.5, 0.5, 0.5))
OFFSET = InitialCondition((0.02, -0.002, -0.025), (0.3, 0.5, 0.7))


def test_observation_contract(env):
    obs = env.reset(OFFSET)
    assert set(obs) == {"left_wrist_rgb", "right_wrist_rgb", "ft_history", "proprio"}
    for key in ("left_wrist_rgb", "right_wrist_rgb"):
        assert obs[key].shape == (84, 84, 3) and obs[key].dtype == np.uint8
        assert obs[key].std() > 10  # a real picture, not a blank buffer
    assert obs["ft_history"].shape == (32, 12) and obs["ft_history"].dtype == np.float32
    assert obs["proprio"].shape == (14,) and obs["proprio"].dtype == np.float32
    quats = obs["proprio"].reshape(2, 7)[:, 3:]
    np.testing.assert_allclose(np.linalg.norm(quats, axis=1), 1.0, atol=1e-5)
    obs2, reward, done, info = env.step(np.zeros(3))
    assert reward == 0.0 and not done
    assert set(info) >= {"success", "failure", "ft", "peg_pose", "hole_pose", "peg_in_hole"}


def test_images_are_upright(env):
    obs = env.reset(OFFSET)
    for key in ("left_wrist_rgb", "right_wrist_rgb"):
        img = obs[key].astype(int)
        wood = (img[..., 0] - img[..., 2] > 30) & (img[..., 0] > 100)  # light-wood floor pixels
        top, bottom = wood[:42].mean(), wood[42:].mean()
        assert bottom > 0.2 and bottom > 3 * top, f"{key}: the floor should be in the lower half ({top=}, {bottom=})"


def test_ft_history_is_padded_with_the_first_reading_and_shifts(env):
    obs = env.reset(OFFSET)
    hist = obs["ft_history"]
    assert np.all(hist == hist[-1])  # edge padding, not the authors' scalar-broadcast bug
    assert hist[-1, 2] > 3.0  # compressive pre-load reads positive Fz on the peg arm
    first = hist[-1].copy()
    obs, *_ = env.step(np.array([0.2, 0.0, 0.0]))
    np.testing.assert_array_equal(obs["ft_history"][:-1], np.repeat(first[None], 31, axis=0))
    assert not np.array_equal(obs["ft_history"][-1], first)


def test_gravity_bias_is_removed(env):
    env.reset(OFFSET)
    env.shift_target("peg", [0.0, -0.03, 0.0])  # separate the objects: only gravity would remain
    for _ in range(20):
        _, _, _, info = env.step(np.zeros(3))
    assert np.abs(info["ft"]).max() < 0.5


def test_same_seed_same_physics(env_noimg):
    actions = np.random.default_rng(3).uniform(-1, 1, size=(25, 3))
    runs = []
    for _ in range(2):
        env_noimg.reset(InitialCondition.sample(np.random.default_rng(11)))
        fts = [env_noimg.step(a)[3]["ft"] for a in actions]
        runs.append((env_noimg.mj_data.qpos.copy(), env_noimg.mj_data.qvel.copy(), np.array(fts)))
    for a, b in zip(*runs, strict=True):
        np.testing.assert_array_equal(a, b)


def test_initial_conditions_follow_the_authors_distribution():
    rng = np.random.default_rng(0)
    offs = np.array([InitialCondition.sample(rng).offset_m for _ in range(400)])
    assert np.all((np.abs(offs[:, [0, 2]]) >= 0.015) & (np.abs(offs[:, [0, 2]]) <= 0.03))
    assert np.all(np.abs(offs[:, 1]) <= 0.005)
    assert (offs > 0).mean(0) == pytest.approx([0.5, 0.5, 0.5], abs=0.1)
    ic = InitialCondition.sample(np.random.default_rng(5))
    peg, hole = ic.targets()
    np.testing.assert_allclose(
        (peg - hole) - (constants.PEG_CENTRE - constants.HOLE_CENTRE), np.multiply(ic.offset_m, [1, -1, 1])
    )


def test_start_is_settled_in_contact_with_a_bounded_preload(env_noimg):
    forces = []
    for seed in range(8):
        env_noimg.reset(InitialCondition.sample(np.random.default_rng(seed)))
        rel = env_noimg.peg_in_hole()
        assert rel[1] == pytest.approx(CONTACT_DISTANCE_M, abs=5e-4)  # peg tip on the hole face
        before = env_noimg.wrench()[2]
        after = env_noimg.step(np.zeros(3))[3]["ft"][2]
        assert abs(after - before) < 0.5  # settled: no transient left
        forces.append(before)
    assert min(forces) > 3.0 and max(forces) < 45.0  # authors: 5-42 N


def test_preload_is_about_4n_per_mm_of_overlap(env_noimg):
    lo = InitialCondition((0.02, 0.004, 0.02), (0.5, 0.5, 0.5))
    hi = InitialCondition((0.02, -0.004, 0.02), (0.5, 0.5, 0.5))
    f_lo, f_hi = (env_noimg.reset(ic)["ft_history"][-1, 2] for ic in (lo, hi))
    assert (f_hi - f_lo) / 8.0 == pytest.approx(4.0, rel=0.1)


def test_aligned_peg_must_be_pushed_to_finish(env_noimg):
    env_noimg.reset(ALIGNED)
    for _ in range(40):
        _, _, done, info = env_noimg.step(np.zeros(3))
    assert not done and not info["success"]
    assert info["peg_in_hole"][1] < CONTACT_DISTANCE_M - 0.002  # the pre-load slid it partly in
    for _ in range(30):  # the arm lags its target by ~0.7 s (the authors' settling)
        _, _, done, info = env_noimg.step(np.array([0.0, 0.5, 0.0]))
        if done:
            break
    assert info["success"] and info["failure"] is None


def test_pushing_into_the_face_fails_on_force_from_step_10(env_noimg):
    env_noimg.reset(OFFSET)
    first, peaks = None, []
    for step in range(1, 31):
        _, _, done, info = env_noimg.step(np.array([0.0, 1.0, 0.0]))
        peaks.append(info["peak_force_n"])
        if info["limit"] is not None and first is None:
            first = step
        assert info["limit_crossed"] == (first is not None) and not info["strict_success"]
        if done:
            break
    assert first is not None and done and not info["success"] and info["failure"] == "force_limit"
    assert step == max(first, constants.FT_CHECK_FROM_STEP)  # an early crossing is seen at step 10
    assert peaks == sorted(peaks) and peaks[-1] == pytest.approx(np.abs(info["ft"][[0, 1, 2, 6, 7, 8]]).max())


@pytest.mark.parametrize(
    ("success", "first_limit", "step", "expected"),
    [
        (True, "force_limit", 30, None),  # the peg is in: success wins on the step the limit trips
        (False, "force_limit", 9, None),  # limits are checked from step 10 ...
        (False, "torque_limit", 10, "torque_limit"),  # ... where an earlier crossing fails the episode
        (False, None, 200, "horizon"),
        (False, "force_limit", 200, "force_limit"),
        (False, None, 50, None),
    ],
)
def test_outcome_follows_the_authors_evaluation(success, first_limit, step, expected):
    assert outcome(success, first_limit, step, horizon=200) == expected


def test_limit_crossed_tests_the_magnitude_of_each_component():
    ft = np.zeros(12)
    ft[7] = -101.0  # the hole arm's lateral force, negative: the authors' signed max would miss it
    assert limit_crossed(ft) == ("force_limit", (101.0, 0.0))
    ft[7], ft[3] = 0.0, -6.5
    assert limit_crossed(ft) == ("torque_limit", (0.0, 6.5))
    assert limit_crossed(np.full(12, 5.0))[0] is None


def test_horizon_ends_the_episode(env_noimg):
    env_noimg.reset(OFFSET)
    steps, done = 0, False
    while not done:
        _, _, done, info = env_noimg.step(np.zeros(3))
        steps += 1
    assert steps == constants.HORIZON and info["failure"] == "horizon"
    with pytest.raises(RuntimeError, match="after done: call reset"):  # done never flips back to False
        env_noimg.step(np.zeros(3))


def test_step_before_reset_is_refused():
    from auginsert.env import make_env

    env = make_env(seed=0, use_images=False)
    with pytest.raises(RuntimeError, match=r"before reset\(\)"):
        env.step(np.zeros(3))
    env.close()


def test_the_peg_target_stays_in_the_workspace(env_noimg):
    env_noimg.reset(ALIGNED)
    done = False
    while not done:  # slow enough to trip no limit: 200 steps carry the target 0.18 m per axis
        _, _, done, info = env_noimg.step(np.array([0.3, -0.3, 0.3]))
    assert info["failure"] == "horizon"
    offset = env_noimg.target("peg") - constants.PEG_CENTRE
    np.testing.assert_allclose(offset, [constants.WORKSPACE_HALF_M, -constants.WORKSPACE_HALF_M,
                                        constants.WORKSPACE_HALF_M])  # fmt: skip
    assert np.abs(env_noimg.object_pose("peg")[:3] - constants.PEG_CENTRE).max() < constants.WORKSPACE_HALF_M + 0.005


def test_bad_actions_are_rejected(env_noimg):
    env_noimg.reset(OFFSET)
    with pytest.raises(ValueError, match=r"\(3,\) array"):
        env_noimg.step(np.zeros(4))
    with pytest.raises(ValueError, match="finite"):
        env_noimg.step(np.array([np.nan, 0.0, 0.0]))


def test_grasp_offset_moves_the_gripper_not_the_object(env_noimg):
    env_noimg.reset(OFFSET)
    peg, hole = env_noimg.object_pose("peg"), env_noimg.object_pose("hole")
    eef = env_noimg._proprio().copy()
    env_noimg.set_grasp("peg", Grasp(x_m=0.017, z_m=0.014, y_rot_deg=10.0, z_rot_deg=90.0))
    env_noimg.set_grasp("hole", Grasp(x_m=-0.01, z_m=0.005, y_rot_deg=-8.0, z_rot_deg=-90.0))
    try:
        env_noimg.reset(OFFSET)
        np.testing.assert_allclose(env_noimg.object_pose("peg")[:3], peg[:3], atol=5e-4)
        np.testing.assert_allclose(env_noimg.object_pose("hole")[:3], hole[:3], atol=5e-4)
        assert abs(np.dot(env_noimg.object_pose("peg")[3:], peg[3:])) > np.cos(np.radians(0.5) / 2)
        moved = np.linalg.norm(env_noimg._proprio()[:3] - eef[:3])
        assert moved > 0.01  # the gripper sits elsewhere on the object
    finally:
        env_noimg.set_grasp("peg", Grasp())
        env_noimg.set_grasp("hole", Grasp())


def test_reset_reuses_the_compiled_model_and_structures_are_cached(env_noimg):
    model = env_noimg.mj_model
    env_noimg.reset(OFFSET)
    assert env_noimg.mj_model is model
    env_noimg.set_structure(Structure(shape="circle", peg_body="cylinder-thin", hole_body="octagonal"))
    env_noimg.reset(OFFSET)
    assert env_noimg.mj_model is not model and env_noimg.structure.shape == "circle"
    env_noimg.set_structure(Structure())
    env_noimg.reset(OFFSET)
    assert env_noimg.mj_model is model


def test_mujoco_outside_the_supported_range_is_refused(monkeypatch):
    import auginsert

    monkeypatch.setattr(auginsert._metadata, "version", lambda name: "3.10.1")
    with pytest.raises(ImportError, match=r"mujoco>=3.3,<3.10.*3\.10\.1 is installed"):
        auginsert._check_mujoco()


def test_a_shape_given_as_points_builds_and_mates(env_noimg):
    from auginsert.env.demonstrator import run_episode

    star = tuple(
        (r * np.cos(a), r * np.sin(a))
        for a, r in zip(np.linspace(0, 2 * np.pi, 10, endpoint=False), [16, 8] * 5, strict=True)
    )
    try:
        env_noimg.set_structure(Structure(shape="star", outline=star))
        result = run_episode(env_noimg, np.random.default_rng(0))
        assert env_noimg.structure.shape == "star" and result["success"], result["failure"]
    finally:
        env_noimg.set_structure(Structure())


def test_the_renderer_is_named_for_the_job_log(env, env_noimg):
    line = env.renderer_info()
    assert line.startswith("MUJOCO_GL=") and "GL_VENDOR '" in line and "GL_RENDERER '" in line
    assert "no cameras rendered" in env_noimg.renderer_info()


def test_building_an_env_puts_numpys_blas_at_one_thread():
    """The controller's numerics must not depend on the process's BLAS default (auginsert.utils.blas)."""
    import threadpoolctl

    from auginsert.env import make_env

    threadpoolctl.threadpool_limits(limits=2, user_api="blas")  # numpy's default on 2 cores
    e = make_env(seed=0, use_images=False)
    e.close()
    blas = [p for p in threadpoolctl.threadpool_info() if p["user_api"] == "blas"]
    assert blas and all(p["num_threads"] == 1 for p in blas), blas

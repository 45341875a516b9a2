"""Benchmark: our insertion env against robosuite's own TwoArmPegInHole, in one run, same machine.

Prints ms per full-observation step (physics + control + two 84x84 wrist RGB + F/T + proprio),
ms per step without images, ms per reset, and the ratios. Medians over repeated blocks, after a
warm-up. Targets (issue 2): <= 6 ms per full-observation step, >= 40x robosuite's default, reset
<= 0.1 s on a cached structure.

    .venv/bin/python benchmarks/env_speed.py            # ~2 minutes on 2 cores
    .venv/bin/python benchmarks/env_speed.py --quick    # fewer steps
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("LP_NUM_THREADS", "1")

import numpy as np  # noqa: E402


def _median_ms(fn, blocks: int, per_block: int) -> float:
    times = []
    for _ in range(blocks):
        t = time.perf_counter()
        for _ in range(per_block):
            fn()
        times.append((time.perf_counter() - t) / per_block * 1e3)
    return float(np.median(times))


def ours(steps: int, resets: int) -> dict[str, float]:
    """Time auginsert's env with and without images."""
    from auginsert.env import make_env

    out = {}
    rng = np.random.default_rng(0)
    for use_images, key in ((True, "step_full_ms"), (False, "step_noimg_ms")):
        env = make_env(seed=0, use_images=use_images)
        env.reset()
        state = {"n": 0}

        def step(env=env, state=state):
            # small random actions keep the peg in contact without finishing the episode
            done = env.step(rng.uniform(-0.3, 0.3, size=3) * [1.0, 0.0, 1.0])[2]
            state["n"] += 1
            if done or state["n"] % 150 == 0:
                env.reset()

        for _ in range(20):
            step()
        out[key] = _median_ms(step, blocks=5, per_block=max(1, steps // 5))
        if use_images:
            out["reset_ms"] = _median_ms(env.reset, blocks=resets, per_block=1)
        env.close()
    return out


def robosuite_default(steps: int, resets: int) -> dict[str, float]:
    """Time robosuite's TwoArmPegInHole (2 x UR5e, both eye-in-hand cameras at 84x84, defaults)."""
    import robosuite as suite

    out = {}
    for use_images, key in ((True, "step_full_ms"), (False, "step_noimg_ms")):
        env = suite.make(
            "TwoArmPegInHole", robots=["UR5e", "UR5e"], has_renderer=False, has_offscreen_renderer=use_images,
            use_camera_obs=use_images, camera_names=["robot0_eye_in_hand", "robot1_eye_in_hand"],
            camera_heights=84, camera_widths=84, control_freq=20, horizon=100000, ignore_done=True,
        )  # fmt: skip
        obs = env.reset()
        zero = np.zeros(env.action_dim)
        for _ in range(5):
            obs = env.step(zero)[0]
        if use_images and not obs["robot0_eye_in_hand_image"].std() > 0:
            raise RuntimeError("robosuite rendered blank images; the timing would be meaningless")
        out[key] = _median_ms(lambda env=env, zero=zero: env.step(zero), blocks=5, per_block=max(1, steps // 10))
        if use_images:
            out["reset_ms"] = _median_ms(env.reset, blocks=max(3, resets // 4), per_block=1)
        env.close()
    return out


def _isolated(fn, *args) -> dict[str, float]:
    """Run ``fn`` in a fresh process: each env gets its own GL state and a cold start."""
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(1) as pool:
        return pool.apply(fn, args)


def main() -> None:
    """Run both, print the table."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=500, help="steps timed per configuration (ours)")
    parser.add_argument("--resets", type=int, default=20)
    parser.add_argument("--quick", action="store_true", help="100 steps, 8 resets")
    args = parser.parse_args()
    steps, resets = (100, 8) if args.quick else (args.steps, args.resets)
    a, b = _isolated(ours, steps, resets), _isolated(robosuite_default, steps, resets)
    print(f"{'metric':<16}{'auginsert':>12}{'robosuite':>12}{'ratio':>9}")
    for key in ("step_full_ms", "step_noimg_ms", "reset_ms"):
        print(f"{key:<16}{a[key]:>12.2f}{b[key]:>12.2f}{b[key] / a[key]:>8.1f}x")
    print(f"\nfull-observation steps/s, one process: auginsert {1e3 / a['step_full_ms']:.0f}, "
          f"robosuite {1e3 / b['step_full_ms']:.1f}")  # fmt: skip


if __name__ == "__main__":
    main()

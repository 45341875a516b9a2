"""Check the configured variations: reset cost per factor, demonstrator success under each
factor's evaluation instances, and open-loop replay of canonical demos under each grasp z-rotation.

    .venv/bin/python benchmarks/variations_check.py [--episodes 50] [--config config/config.yaml]

Reset cost (apply the values + reset): median over episodes after a pass that compiles every
structure once (structural factors then reuse cached models), timed round-robin across
conditions; the ratio is against the canonical reset measured in the same run.
Replay: the demonstrator's canonical actions, replayed from the same initial condition with both
objects' grasp rolled by z degrees (no other offset); success under the evaluation rule.
"""

from __future__ import annotations

import argparse
import pathlib
import time

import numpy as np
import yaml

from auginsert.env import Grasp, InitialCondition, make_env
from auginsert.env.demonstrator import run_episode
from auginsert.utils.seeding import episode_rng
from auginsert.variations.catalog import load_catalog


def factor_table(env, catalog, episodes: int) -> list[tuple[str, float, float]]:
    """(condition, median reset ms, demonstrator success) per evaluation condition.

    Every condition's episodes are applied once untimed first (structures compile and are cached),
    then timed round-robin across conditions so machine noise hits them alike."""
    conditions = catalog.eval_conditions
    plans = {}
    for cond in conditions:
        varset, plan = catalog.eval_condition(cond), []
        for k in range(episodes):
            rng = episode_rng(0, "check", k, 0)
            plan.append((varset.sample(rng), InitialCondition.sample(rng), rng))
            varset.apply(env, plan[-1][0])
            env.reset(plan[-1][1])
        plans[cond] = (varset, plan)
    times = {cond: [] for cond in conditions}
    for k in range(episodes):
        for cond in conditions:
            varset, plan = plans[cond]
            t = time.perf_counter()
            varset.apply(env, plan[k][0])
            env.reset(plan[k][1])
            times[cond].append(time.perf_counter() - t)
    rows = []
    for cond in conditions:
        varset, plan = plans[cond]
        wins = []
        for values, initial, rng in plan:
            varset.apply(env, values)
            wins.append(run_episode(env, rng, initial=initial)["success"])
        rows.append((cond, 1e3 * float(np.median(times[cond])), float(np.mean(wins))))
    env.clear_variations()
    return rows


def replay_table(env, episodes: int, z_rots=(0.0, 90.0, 180.0, 270.0)) -> dict[float, float]:
    """Open-loop replay success of canonical demos per grasp z-rotation (both objects)."""
    demos = []
    for k in range(episodes):
        rng = episode_rng(0, "check", k, 1)
        initial = InitialCondition.sample(rng)
        env.clear_variations()
        result = run_episode(env, rng, initial=initial)
        if result["success"]:
            demos.append((initial, result["actions"]))
    out = {}
    for z in z_rots:
        wins = []
        for initial, actions in demos:
            env.clear_variations()
            for obj in ("peg", "hole"):
                env.set_grasp(obj, Grasp(z_rot_deg=z))
            env.reset(initial)
            info = {"success": False}
            for action in actions:
                _, _, done, info = env.step(action)
                if done:
                    break
            wins.append(info["success"])
        out[z] = float(np.mean(wins))
    env.clear_variations()
    return out


def main() -> None:
    """Print both tables."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--config", type=pathlib.Path, default=pathlib.Path("config/config.yaml"))
    args = parser.parse_args()
    catalog = load_catalog(yaml.safe_load(args.config.read_text())["variations"])
    env = make_env(seed=0)
    rows = factor_table(env, catalog, args.episodes)
    base = rows[0][1]
    print(f"{'eval condition':<18}{'reset ms':>10}{'vs canonical':>14}{'demo success':>14}")
    for cond, ms, win in rows:
        print(f"{cond:<18}{ms:>10.1f}{ms / base:>13.2f}x{win:>14.2f}")
    print("\nopen-loop replay of canonical demos under a grasp z-rotation (both objects):")
    for z, win in replay_table(env, args.episodes).items():
        print(f"  z = {z:5.0f} deg: success {win:.2f}")
    env.close()


if __name__ == "__main__":
    main()

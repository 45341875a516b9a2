"""Check the arms against the authors' measured contact mechanics.

Two physics-only probes of the canonical env (no rendering), printed next to the authors' numbers:

* **stiffness**: each held object out of contact (targets pulled 3 cm apart along insertion), a
  constant external force of +-5 and +-10 N on the object body along one world axis for 2 s
  (40 control steps); stiffness = force / final displacement, averaged over the four forces;
  settling = first control step at which the displacement reaches 90 % of its final value;
  overshoot = peak / final displacement - 1; cross = largest displacement off the pushed axis
  at 10 N.
* **full-speed oracle**: 20 seeded canonical episodes (``default_rng([seed, k])``); the oracle
  knows its target and steers it onto the hole's centre in x/z (at most 3 mm per step) with
  y = 0 until the peg is within 1 mm laterally (at most 40 steps), then commands y = +1 while
  still correcting x/z, until the success geometry holds (or 200 steps). Each episode is then
  scored under four rules on its per-step noise-free wrench: the success geometry alone; the
  authors' rule (signed max per component of the 32-row history above 100 N / 6 N m, checked
  from step 10, success winning on its step); ours (the same with |.|); strict (no |.|
  component over a limit on any step up to the success). Bottoming force = the sampled
  insertion-axis force (max of both arms' Fz) from the first success step until the peg has
  stopped (the push goes on until a step moves it less than 0.5 mm, at most 5 steps past the
  success; the force on the first success step, what the rules see, is printed too); impact
  speed = the peg's insertion travel on the step before the first success; contact = share of
  the aligning steps with |Fz| > 1 N on either arm.

    .venv/bin/python benchmarks/arm_check.py [--episodes 20] [--seed 0]   # ~10 s
"""

from __future__ import annotations

import argparse

import mujoco
import numpy as np

from auginsert.env import InitialCondition, make_env
from auginsert.env import constants as const

AUTHORS_STIFFNESS_KN_M = {"x": 4.2, "y": 18.5, "z": 0.81}  # per arm, both arms alike (the authors' code)
AUTHORS_SETTLE_STEPS = "14-15"
FORCES_N = (5.0, -5.0, 10.0, -10.0)
PROBE_STEPS = 40  # 2 s at 20 Hz
ALIGN_STEPS = 40
ALIGNED_M = 0.001
CONTACT_N = 1.0
FORCE_ROWS, TORQUE_ROWS = [0, 1, 2, 6, 7, 8], [3, 4, 5, 9, 10, 11]
CHECK_FROM_STEP = 10
STOPPED_M = 0.0005  # the peg has bottomed on the first step (from the success on) it moves less than this ...
AFTER_STEPS = 5  # ... or this many steps after the first success (the push goes on until then)


def _object_position(env, name: str) -> np.ndarray:
    return env.object_pose(name)[:3].copy()


def stiffness(env, name: str, axis: int) -> dict:
    """Stiffness (N/m), 90 % settling step, overshoot and cross-coupling of one object on one axis."""
    body = mujoco.mj_name2id(env.mj_model, mujoco.mjtObj.mjOBJ_BODY, name)
    ks, settle, overshoot, cross = [], [], [], 0.0
    for force in FORCES_N:
        env.reset(InitialCondition((0.0, 0.005, 0.0), (0.5, 0.5, 0.5)))
        env.shift_target("peg", [0.0, -0.03, 0.0])
        env.shift_target("hole", [0.0, 0.03, 0.0])
        for _ in range(PROBE_STEPS):
            env.step(np.zeros(3))
        start = _object_position(env, name)
        env.mj_data.xfrc_applied[body, axis] = force
        track = []
        for _ in range(PROBE_STEPS):
            env.step(np.zeros(3))
            track.append(_object_position(env, name) - start)
        env.mj_data.xfrc_applied[body] = 0.0
        track = np.array(track)
        along = track[:, axis]
        ks.append(force / along[-1])
        settle.append(int(np.argmax(along / along[-1] >= 0.9)) + 1)
        overshoot.append(float(np.max(along / along[-1]) - 1.0))
        if abs(force) == 10.0:
            cross = max(cross, float(np.abs(np.delete(track[-1], axis)).max()))
    return {"k_kn_m": float(np.mean(ks)) / 1e3, "settle_steps": settle, "overshoot": max(overshoot),
            "cross_mm": cross * 1e3}  # fmt: skip


def _trips(rows: np.ndarray, signed: bool) -> bool:
    values = rows if signed else np.abs(rows)
    return bool(values[:, FORCE_ROWS].max() > const.MAX_FORCE_N or values[:, TORQUE_ROWS].max() > const.MAX_TORQUE_NM)


def oracle_episode(env, initial: InitialCondition) -> dict:
    """One full-speed oracle episode, scored under every rule."""
    env.reset(initial)
    target = initial.targets()[0].copy()
    fts, depth, success_step, pushing, contact = [env.wrench().copy()], [], None, False, []
    for t in range(1, const.HORIZON + 1):
        peg, hole = _object_position(env, "peg"), _object_position(env, "hole")
        pushing = pushing or t > ALIGN_STEPS or np.abs((peg - hole)[[0, 2]]).max() < ALIGNED_M
        action = np.clip((hole - target) / const.ACTION_SCALE_M, -1.0, 1.0)
        action[1] = 1.0 if pushing else 0.0
        target += const.ACTION_SCALE_M * action
        if not pushing:
            contact.append(bool(np.abs(fts[-1][[2, 8]]).max() > CONTACT_N))
        _, _, _, info = env.step(action)
        fts.append(info["ft"].copy())
        depth.append(env.peg_in_hole()[1])
        if success_step is None and np.all(np.abs(env.peg_in_hole()) < const.SUCCESS_TOL_M):
            success_step = t
        stopped = len(depth) > 1 and depth[-2] - depth[-1] < STOPPED_M
        if success_step is not None and (stopped or t >= success_step + AFTER_STEPS):
            break
    bottom_step = len(fts) - 1
    fts = np.array(fts)

    def history(t: int) -> np.ndarray:
        return fts[[max(0, s) for s in range(t - const.FT_HISTORY + 1, t + 1)]]

    end = success_step if success_step is not None else bottom_step
    rule = {}
    for name, signed in (("authors", True), ("ours", False)):
        tripped = any(_trips(history(t), signed) for t in range(CHECK_FROM_STEP, end))
        rule[name] = success_step is not None and not tripped
    rule["strict"] = success_step is not None and not _trips(fts[1 : end + 1], signed=False)
    rule["geometry"] = success_step is not None
    nan = float("nan")
    # depth[i] is after step i + 1, so the step before the first success moved depth[s-3] -> depth[s-2]
    speed = (depth[success_step - 3] - depth[success_step - 2]) * 1e3 if success_step is not None else nan
    return {"rule": rule, "step": success_step, "speed_mm": speed,
            "success_n": float(fts[end][[2, 8]].max()) if success_step is not None else nan,
            "bottoming_n": float(fts[end : bottom_step + 1][:, [2, 8]].max()) if success_step is not None else nan,
            "contact": float(np.mean(contact)) if contact else nan}  # fmt: skip


def main() -> None:
    """Print both probes."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    env = make_env(seed=args.seed, use_images=False, step_after_done=True)  # the oracle pushes on past success
    print(f"stiffness per arm (out of contact, {FORCES_N} N for 2 s); authors: {AUTHORS_STIFFNESS_KN_M} kN/m,")
    print(f"overdamped, 90 % settled after {AUTHORS_SETTLE_STEPS} steps")
    header = f"{'object':<6}{'axis':>5}{'kN/m':>8}{'authors':>9}  {'90 % settle (steps)':<22}"
    print(f"{header}{'overshoot':>10}{'cross mm':>10}")
    for name in const.OBJECTS:
        for axis, label in enumerate("xyz"):
            s = stiffness(env, name, axis)
            print(f"{name:<6}{label:>5}{s['k_kn_m']:>8.2f}{AUTHORS_STIFFNESS_KN_M[label]:>9.2f}  "
                  f"{str(s['settle_steps']):<22}{s['overshoot']:>10.3f}{s['cross_mm']:>10.2f}")  # fmt: skip
    runs = [oracle_episode(env, InitialCondition.sample(np.random.default_rng([args.seed, k])))
            for k in range(args.episodes)]  # fmt: skip
    n = len(runs)
    print(f"\nfull-speed oracle, {n} canonical episodes (authors' env, 20 episodes: geometry 20/20, their rule 17/20,")
    print("first success at step 48-52, bottoming 75-108 N (mean 88), impact 2.0-2.5 mm/step, contact 25-83 % (44))")
    for name in ("geometry", "authors", "ours", "strict"):
        print(f"  success, {name + ' rule':<14}{sum(r['rule'][name] for r in runs):>3}/{n}")
    ok = [r for r in runs if r["step"] is not None]
    if ok:
        print(f"  first success step {min(r['step'] for r in ok)}-{max(r['step'] for r in ok)}")
        for key, label in (
            ("success_n", "on the first success step"),
            ("bottoming_n", "at bottoming (peak until stopped)"),
        ):
            f = np.array([r[key] for r in ok])
            print(f"  insertion force {label}: {f.min():.0f}-{f.max():.0f} N (mean {f.mean():.0f})")
        speed = np.array([r["speed_mm"] for r in ok])
        print(f"  impact speed {np.nanmin(speed):.1f}-{np.nanmax(speed):.1f} mm/step")
    contact = np.array([r["contact"] for r in runs])
    low, high, mean = np.nanmin(contact), np.nanmax(contact), np.nanmean(contact)
    print(f"  face contact while aligning {low:.0%}-{high:.0%} (mean {mean:.0%})")
    env.close()


if __name__ == "__main__":
    main()

"""A scripted stand-in for the paper's keyboard teleoperator (paper §IV-B, facts §4.1).

It reads the true peg pose in the hole's frame and behaves like a careful operator: it first slides
the peg across the hole's face until the two are aligned, then pushes along the insertion axis while
keeping the alignment. Commands are proportional to the error with a per-episode gain (a
higher gain overshoots, as the arm lags its target), saturated at a per-episode top speed and
perturbed by small Gaussian noise, all drawn from the generator it is given.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from auginsert.env import constants as const
from auginsert.env.insertion import InitialCondition, InsertionEnv
from auginsert.env.objects import BODY_LENGTH_M

SEATED_DISTANCE_M = BODY_LENGTH_M  # centre distance with the peg fully in (body faces touch)
CONTACT_FORCE_N = 1.0  # |insertion-axis force| above which the peg counts as touching the hole


@dataclasses.dataclass(frozen=True)
class DemonstratorParams:
    """Ranges the per-episode behaviour is drawn from.

    Attributes:
        gain: proportional gain range (action units per 3 mm of error).
        retract_speed: insertion-axis command range *away* from the hole while aligning: the
            operator eases the pre-load so the tip slides instead of catching (at the largest
            offsets the tip overhangs a cylinder's or octagon's edge and would hit its side).
        max_speed: saturation range of the lateral command (|action| <= 1).
        push_speed: insertion-axis command range once aligned.
        final_speed: insertion-axis command range over the last ``slow_zone_m`` before the peg
            bottoms out (a careful operator does not slam the peg into the hole's floor: the
            arm's ~200 kg effective inertia makes a full-speed impact exceed the 100 N limit).
        slow_zone_m: predicted remaining depth (now, minus ``lookahead_steps`` at the current
            speed, since the arm lags its target) at which the operator slows down.
        lookahead_steps: how far ahead the operator anticipates the peg's motion.
        align_tol_m: lateral error below which the operator starts to push.
        resist_force_n, resist_torque_nm: felt resistance (peg-arm lateral force or torque) at
            which the operator backs off at full speed and slows the lateral motion (the tip
            caught on an edge).
        noise_std: std of the Gaussian noise added to every action component.
    """

    gain: tuple[float, float] = (0.5, 0.9)
    retract_speed: tuple[float, float] = (0.25, 0.45)
    max_speed: tuple[float, float] = (0.6, 1.0)
    push_speed: tuple[float, float] = (0.6, 1.0)
    final_speed: tuple[float, float] = (0.2, 0.35)
    slow_zone_m: float = 0.006
    lookahead_steps: float = 4.0
    align_tol_m: float = 0.0015
    resist_force_n: float = 5.0
    resist_torque_nm: float = 2.0
    noise_std: float = 0.05


class ScriptedDemonstrator:
    """Aligns then pushes; one instance per episode.

    Args:
        rng: the episode's generator (gain, speeds and noise come from it).
        params: behaviour ranges.
    """

    def __init__(self, rng: np.random.Generator, params: DemonstratorParams = DemonstratorParams()) -> None:
        self.rng = rng
        self.params = params
        self.gain = rng.uniform(*params.gain)
        self.retract_speed = rng.uniform(*params.retract_speed)
        self.max_speed = rng.uniform(*params.max_speed)
        self.push_speed = rng.uniform(*params.push_speed)
        self.final_speed = rng.uniform(*params.final_speed)
        self.pushing = False
        self._last_depth: float | None = None

    def act(self, peg_in_hole: np.ndarray, hole_rot: np.ndarray, ft: np.ndarray) -> np.ndarray:
        """(3,) action in [-1, 1].

        Args:
            peg_in_hole: (3,) peg centre in the hole's frame, m.
            hole_rot: (3, 3) world rotation of the hole object.
            ft: (12,) noise-free wrench (the env's ``info["ft"]`` layout), N and N m.
        """
        lateral = np.array([peg_in_hole[0], 0.0, peg_in_hole[2]])
        err = np.linalg.norm(lateral)
        # Start pushing once aligned; fall back to aligning if the peg drifted off before entering.
        entered = peg_in_hole[1] < const.SUCCESS_TOL_M[1] + 0.02
        self.pushing = err < self.params.align_tol_m or (
            self.pushing and (entered or err < 2 * self.params.align_tol_m)
        )
        move_hole = -self.gain * lateral / const.ACTION_SCALE_M
        speed = np.linalg.norm(move_hole)
        if speed > self.max_speed:
            move_hole *= self.max_speed / speed
        if not self.pushing and err > 2 * self.params.align_tol_m:
            move_hole[1] = self.retract_speed  # ease off the hole's face (its +y)
            resisted = (
                np.linalg.norm(ft[:2]) > self.params.resist_force_n
                or np.abs(ft[3:6]).max() > self.params.resist_torque_nm
            )
            if resisted:
                move_hole *= [0.5, 0.0, 0.5]
                move_hole[1] = 1.0
        if self.pushing:
            closing = 0.0 if self._last_depth is None else max(0.0, self._last_depth - peg_in_hole[1])
            remaining = peg_in_hole[1] - SEATED_DISTANCE_M - self.params.lookahead_steps * closing
            speed = self.final_speed if remaining < self.params.slow_zone_m else self.push_speed
            move_hole[1] = -speed  # the peg enters along the hole's -y
        self._last_depth = float(peg_in_hole[1])
        action = hole_rot @ move_hole + self.rng.normal(0.0, self.params.noise_std, size=3)
        return np.clip(action, -1.0, 1.0)


def run_episode(
    env: InsertionEnv,
    rng: np.random.Generator,
    params: DemonstratorParams = DemonstratorParams(),
    initial: InitialCondition | None = None,
) -> dict:
    """Roll the demonstrator out in ``env`` (already configured) from ``initial``, by default an
    initial condition drawn from ``rng``.

    Returns:
        dict with ``success`` (bool, the env's verdict), ``strict_success`` (bool, success with no
        F/T limit crossed), ``failure`` (str or None), ``steps`` (int), ``actions`` ((T, 3)
        float64 commanded actions), ``contact`` (share of steps ending with |Fz| > 1 N on the
        peg arm), ``peak_force_n``.
    """
    env.reset(initial if initial is not None else InitialCondition.sample(rng))
    demo = ScriptedDemonstrator(rng, params)
    actions, contact, info = [], [], {}
    done, ft = False, env.wrench()
    while not done:
        action = demo.act(env.peg_in_hole(), env.object_rotation("hole"), ft)
        _, _, done, info = env.step(action)
        ft = info["ft"]
        actions.append(action)
        contact.append(abs(ft[2]) > CONTACT_FORCE_N)
    return {
        "success": info["success"], "strict_success": info["strict_success"], "failure": info["failure"],
        "steps": len(actions), "actions": np.array(actions), "contact": float(np.mean(contact)),
        "peak_force_n": info["peak_force_n"],
    }  # fmt: skip


def success_statistics(env: InsertionEnv, episodes: int, seed: int) -> dict:
    """Demonstrator success rate and episode lengths over ``episodes`` seeded episodes.

    Episode ``k`` uses ``np.random.default_rng([seed, k])`` (initial condition and behaviour).

    Returns:
        JSON-ready dict: ``episodes``, ``success_rate`` (the env's verdict), ``strict_success_rate``
        (no F/T limit crossed), ``contact_fraction`` (share of all demo steps with |Fz| > 1 N on
        the peg arm), ``peak_force_n_max``, ``steps_median``, ``steps_p5``, ``steps_p95``,
        ``steps_max``, ``failures`` (reason -> count), ``structure``.
    """
    results = [run_episode(env, np.random.default_rng([seed, k])) for k in range(episodes)]
    steps = np.array([r["steps"] for r in results])
    contact = float(np.sum([r["contact"] * r["steps"] for r in results]) / steps.sum())
    failures: dict[str, int] = {}
    for r in results:
        if not r["success"]:
            failures[r["failure"]] = failures.get(r["failure"], 0) + 1
    return {
        "episodes": episodes, "seed": seed, "success_rate": float(np.mean([r["success"] for r in results])),
        "strict_success_rate": float(np.mean([r["strict_success"] for r in results])),
        "contact_fraction": round(contact, 4),
        "peak_force_n_max": round(float(max(r["peak_force_n"] for r in results)), 2),
        "steps_median": float(np.median(steps)), "steps_p5": float(np.percentile(steps, 5)),
        "steps_p95": float(np.percentile(steps, 95)), "steps_max": int(steps.max()), "failures": failures,
        "structure": dataclasses.asdict(env.structure),
    }  # fmt: skip

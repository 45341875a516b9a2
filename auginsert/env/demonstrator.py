"""A scripted stand-in for the paper's keyboard teleoperator (paper §IV-B).

It reads the true peg pose in the hole's frame and the peg arm's wrench and behaves like a careful
operator who keeps the peg on the hole's face: it slides the peg across the face under the
pre-load the episode starts with (the paper's task "begins immediately in a contact state that is
maintained throughout a majority of the task's duration"), backs off along the insertion axis
only as far as it meets lateral resistance (the tip caught on an edge), and pushes in as the peg
comes over the hole, slowing down before the peg bottoms out.

Every command is a smooth, deterministic function of the state (no per-demo gains, no noise, no
switch between phases): the lateral command is a PD law on the lateral error, saturated
smoothly; the insertion command is the push speed weighted by how well the peg is aligned and how
far it still has to go, minus the back-off. Demos therefore differ only by their initial
condition, and the action labels are one function of what the policy observes.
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
    """The operator's behaviour (one value each: every demo is driven alike).

    Attributes:
        lateral_gain: lateral command per 3 mm of lateral error (action units).
        lateral_damping: lateral command per 3 mm of lateral error change per step (the arm lags
            its target by ~0.7 s; without it the peg overshoots the hole).
        max_lateral: largest lateral command (|action|, reached smoothly).
        push_speed: insertion command with the peg aligned and far from the bottom.
        align_full_m, align_none_m: lateral error at and below which the operator pushes at the
            full push speed, and at and above which it does not push (smoothstep between).
        final_speed: insertion command over the last ``slow_end_m`` of the insertion.
        slow_start_m, slow_end_m: remaining depth (centre distance minus seated, minus
            ``lookahead_steps`` at the current speed) over which the push slows from
            ``push_speed`` to ``final_speed`` (smoothstep).
        lookahead_steps: how far ahead the operator anticipates the peg's motion.
        resist_start, resist_full: felt resistance (the larger of lateral force /
            ``resist_force_n`` and torque / ``resist_torque_nm``) at which backing off starts and
            reaches ``back_off_speed`` (smoothstep); the lateral command is slowed alike.
        resist_force_n, resist_torque_nm: force and torque scales of the felt resistance.
        back_off_speed: insertion command away from the hole at full resistance.
    """

    lateral_gain: float = 0.25
    lateral_damping: float = 1.5
    max_lateral: float = 0.8
    push_speed: float = 1.0
    align_full_m: float = 0.002
    align_none_m: float = 0.006
    final_speed: float = 0.25
    slow_start_m: float = 0.010
    slow_end_m: float = 0.003
    lookahead_steps: float = 3.0
    resist_start: float = 0.5
    resist_full: float = 1.0
    resist_force_n: float = 10.0
    resist_torque_nm: float = 3.0
    back_off_speed: float = 0.6


def _smoothstep(x: float, start: float, end: float) -> float:
    """0 at ``x <= start``, 1 at ``x >= end``, C1-smooth between (``start > end`` reverses it)."""
    u = float(np.clip((x - start) / (end - start), 0.0, 1.0))
    return u * u * (3.0 - 2.0 * u)


class ScriptedDemonstrator:
    """Slides under the pre-load, backs off against resistance, pushes in; one instance per episode.

    Args:
        params: the behaviour.
    """

    def __init__(self, params: DemonstratorParams = DemonstratorParams()) -> None:
        self.params = params
        self._last: np.ndarray | None = None

    def act(self, peg_in_hole: np.ndarray, hole_rot: np.ndarray, ft: np.ndarray) -> np.ndarray:
        """(3,) action in [-1, 1].

        Args:
            peg_in_hole: (3,) peg centre in the hole's frame, m.
            hole_rot: (3, 3) world rotation of the hole object.
            ft: (12,) noise-free wrench (the env's ``info["ft"]`` layout), N and N m.
        """
        p = self.params
        lateral = np.array([peg_in_hole[0], 0.0, peg_in_hole[2]])
        delta = np.zeros(3) if self._last is None else peg_in_hole - self._last
        self._last = np.array(peg_in_hole, dtype=float)
        closing = max(0.0, -float(delta[1]))  # insertion-axis speed toward the bottom, m per step
        delta[1] = 0.0
        move = -(p.lateral_gain * lateral + p.lateral_damping * delta) / const.ACTION_SCALE_M
        speed = np.linalg.norm(move)
        if speed > 0.0:
            move *= p.max_lateral * np.tanh(speed / p.max_lateral) / speed  # smooth saturation
        resist = max(np.linalg.norm(ft[:2]) / p.resist_force_n, np.abs(ft[3:6]).max() / p.resist_torque_nm)
        held_back = _smoothstep(resist, p.resist_start, p.resist_full)
        move *= 1.0 - 0.5 * held_back
        err = float(np.linalg.norm(lateral))
        remaining = peg_in_hole[1] - SEATED_DISTANCE_M - p.lookahead_steps * closing
        depth_weight = _smoothstep(remaining, p.slow_end_m, p.slow_start_m)
        push = _smoothstep(err, p.align_none_m, p.align_full_m) * (
            p.final_speed + (p.push_speed - p.final_speed) * depth_weight
        )
        move[1] = -push + p.back_off_speed * held_back  # the peg enters along the hole's -y
        return np.clip(hole_rot @ move, -1.0, 1.0)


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
    demo = ScriptedDemonstrator(params)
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
    """Demonstrator success rate, contact and episode lengths over ``episodes`` seeded episodes.

    Episode ``k`` draws its initial condition from ``np.random.default_rng([seed, k])``.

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

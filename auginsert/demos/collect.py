"""Recording demonstrations in the canonical env: scripted or keyboard-operator (headless), or from
any action source."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from auginsert.dataset import mj_state
from auginsert.demos.operator import KeyboardOperator, OperatorParams, OperatorTraits
from auginsert.env import InitialCondition, InsertionEnv
from auginsert.env import constants as const
from auginsert.env.demonstrator import DemonstratorParams, ScriptedDemonstrator
from auginsert.utils.seeding import episode_rng

MAX_ATTEMPTS_PER_DEMO = 5  # the scripted demonstrator succeeds ~always; a bound keeps failures loud
# A person fails some attempts (force or torque limit, horizon); the paper keeps only successes.
# The bound only stops a broken operator model from looping: acceptance is reported, not forced.
MAX_KEYBOARD_ATTEMPTS_PER_DEMO = 20
# The authors' collection loop ended a demo once success had held for 5 consecutive steps (the
# first success and 5 more); rollouts and replays end at the first success.
SUCCESS_HOLD_STEPS = 5


@dataclasses.dataclass
class SuccessHold:
    """When a demo ends: once success has held ``hold_steps`` more steps in a row (a success lost,
    e.g. the peg seated just past the lateral tolerance, counts again from the next one).

    ``hold_steps = 0`` ends it at the first success, as rollouts end. ``first`` is the first
    success's step info and ``first_step`` its step count (None before it).
    """

    hold_steps: int = SUCCESS_HOLD_STEPS
    first: dict | None = None
    first_step: int | None = None
    held: int = 0

    def update(self, info: dict, step: int) -> bool:
        """Take one step's ``info`` (``step``: steps taken); True once the hold is reached."""
        if self.first is None and info["success"]:
            self.first, self.first_step = info, step
        self.held = self.held + 1 if info["success"] else 0
        return self.held > self.hold_steps


def episode_spec(env: InsertionEnv, seed: list, source: str) -> dict:
    """Everything needed to rebuild the start of the current episode (JSON-ready)."""
    return {
        "initial": dataclasses.asdict(env.initial),
        "structure": dataclasses.asdict(env.structure),
        "grasps": {name: dataclasses.asdict(g) for name, g in env.grasps.items()},
        "seed": seed,
        "source": source,
    }


class EpisodeRecorder:
    """Collects actions, states and the paper's measured eef-delta actions of one episode."""

    def __init__(self, env: InsertionEnv) -> None:
        self.env = env
        self.actions, self.states, self.deltas = [], [], []

    def step(self, action: np.ndarray) -> tuple[bool, dict]:
        """Record the state, step the env, record the action; returns (done, info)."""
        env = self.env
        before = env.object_pose("peg")[:3]  # rigid grasp: the peg moves as the eef does
        self.states.append(mj_state(env))
        self.last_obs, _, done, info = env.step(action)
        self.actions.append(np.asarray(action, dtype=np.float64))
        self.deltas.append((env.object_pose("peg")[:3] - before) / const.ACTION_SCALE_M)
        return done, info

    def episode(self, key: str, spec: dict) -> dict:
        """The recorded episode in the ``io.write_dataset`` form."""
        return {
            "key": key, "actions": np.array(self.actions), "states": np.array(self.states),
            "eef_delta_actions": np.array(self.deltas), "attrs": {"episode": spec},
        }  # fmt: skip


def scripted_demo(
    env: InsertionEnv, key: str, base_seed: int, index: int, params: DemonstratorParams | None = None
) -> tuple[dict, dict]:
    """One strictly successful scripted demo in the canonical env and a record of the attempts it took.

    A demo counts only if no F/T limit was crossed on any step (``info["strict_success"]``), so
    its replay in the canonical env passes augment's check (the evaluation rule) as well.
    Attempt ``a`` of demo ``index`` draws from ``episode_rng(base_seed, "demos", index, a)``.

    Raises:
        RuntimeError: no success in ``MAX_ATTEMPTS_PER_DEMO`` attempts.
    """

    def attempt(rng: np.random.Generator, spec: dict) -> tuple[dict, bool, str]:
        episode, info = run_policy(env, ScriptedDemonstrator(params or DemonstratorParams()).act, key, spec)
        return episode, info["strict_success"], info["failure"] or "limit_crossed"

    return _first_kept(env, base_seed, index, "scripted", MAX_ATTEMPTS_PER_DEMO, attempt)


def keyboard_demo(
    env: InsertionEnv, key: str, base_seed: int, index: int, params: OperatorParams | None = None
) -> tuple[dict, dict]:
    """One successful demo of the keyboard operator in the canonical env, and its attempts.

    The person (:class:`OperatorTraits`) is drawn once per demo, from
    ``episode_rng(base_seed, "operator", index)``: one who fails tries again, so the kept demos are
    not weighted toward the traits that succeed. Attempt ``a`` draws its start, then the person's
    reading noise from ``episode_rng(base_seed, "demos", index, a)``: the scripted source's starts,
    the same seed. An attempt is kept when the env scores it a success (the paper keeps every
    successful attempt; augment's canonical replay, which ends at the first success, then succeeds
    too); the others are discarded and counted by reason. A demo goes on until success has held
    ``SUCCESS_HOLD_STEPS`` more steps, as the authors' loop did (the episode records
    ``success_step``, the first success's step count); one whose success does not hold by the
    horizon is discarded (``success_not_held``: the authors' person would have pressed reset).

    Raises:
        RuntimeError: no success in ``MAX_KEYBOARD_ATTEMPTS_PER_DEMO`` attempts.
    """

    traits = OperatorTraits.sample(params or OperatorParams(), episode_rng(base_seed, "operator", index))

    def attempt(rng: np.random.Generator, spec: dict) -> tuple[dict, bool, str]:
        operator = KeyboardOperator(traits, rng)
        spec = {**spec, "operator": dataclasses.asdict(traits)}
        episode, info = run_policy(env, operator.act, key, spec, hold_steps=SUCCESS_HOLD_STEPS)
        episode["attrs"]["episode"]["operator_decisions"] = dict(sorted(operator.log.items()))
        failure = info["failure"] or ("success_not_held" if info["success"] and not info["held"] else None)
        return episode, info["success"] and info["held"], failure

    return _first_kept(env, base_seed, index, "keyboard", MAX_KEYBOARD_ATTEMPTS_PER_DEMO, attempt)


def _first_kept(env: InsertionEnv, base_seed: int, index: int, source: str, max_attempts: int,
                attempt: Callable) -> tuple[dict, dict]:  # fmt: skip
    """Attempts of demo ``index`` until ``attempt(rng, spec) -> (episode, kept, failure)`` keeps one."""
    failures = []
    for a in range(max_attempts):
        rng = episode_rng(base_seed, "demos", index, a)
        env.clear_variations()
        env.reset(InitialCondition.sample(rng))
        episode, kept, failure = attempt(rng, episode_spec(env, [base_seed, "demos", index, a], source))
        if kept:
            return episode, {"attempts": a + 1, "failures": failures}
        failures.append(failure)
    raise RuntimeError(f"{source} demo {index}: no success in {max_attempts} attempts ({failures})")


def run_policy(env: InsertionEnv, act: Callable, key: str, spec: dict, hold_steps: int = 0) -> tuple[dict, dict]:
    """Roll ``act(peg_in_hole, hole_rot, ft)`` from the current (reset) state until done.

    With ``hold_steps``, a success does not end the episode until it has held that many more
    steps in a row (a success lost, e.g. the peg seated just past the lateral tolerance, counts
    again from the next success), or the horizon comes (the env must step after done). The
    returned info is then the first success's step's, plus ``held`` (whether the hold was
    reached); the spec records ``success_step``, the first success's step count.
    """
    recorder, ft, hold = EpisodeRecorder(env), env.wrench(), SuccessHold(hold_steps)
    while True:
        done, info = recorder.step(act(env.peg_in_hole(), env.object_rotation("hole"), ft))
        ft = info["ft"]
        held = hold.update(info, len(recorder.actions))
        if held or (done if hold.first is None else env.timestep >= env.horizon):
            break
    if hold.first is not None:
        info = hold.first
    if hold_steps:
        info = {**info, "held": held}
        spec = {**spec, "success_step": hold.first_step}
    spec = {**spec, "success": bool(info["success"]), "failure": info["failure"], "steps": len(recorder.actions),
            "limit_crossed": bool(info["limit_crossed"]), "peak_force_n": float(info["peak_force_n"]),
            "peak_torque_nm": float(info["peak_torque_nm"])}  # fmt: skip
    return recorder.episode(key, spec), info


def split_train_valid(keys: list[str], n_valid: int, rng: np.random.Generator) -> dict[str, list[str]]:
    """Seeded train/valid masks (sorted, so file contents do not depend on draw order)."""
    if not 0 <= n_valid < len(keys):
        raise ValueError(f"n_valid must be in [0, {len(keys)}), got {n_valid}")
    valid = set(rng.choice(keys, size=n_valid, replace=False).tolist()) if n_valid else set()
    order = {k: i for i, k in enumerate(keys)}
    return {
        "train": sorted((k for k in keys if k not in valid), key=order.get),
        "valid": sorted(valid, key=order.get),
    }

"""The rollout engine: several envs stepped in lockstep, one batched policy forward per step.

Shared by train (checkpoint selection on the training variation set) and evaluate (held-out
conditions); neither stage imports the other. Episode ``i``
draws its variation values and initial condition from ``episode_rng(seed, stage, i)``, so every
policy sees the same episodes. Envs live in worker processes when ``workers > 0`` (one llvmpipe
renderer per process); a finished env takes the next pending episode so the batch stays full. The
envs always run on the CPU; the policy callable decides where its forward runs. The simulator is
imported only when envs are made, so training without rollouts never needs it.
"""

from __future__ import annotations

import contextlib
import logging
import secrets
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from multiprocessing.connection import Client, Listener
from typing import TYPE_CHECKING

import numpy as np

from auginsert.utils.seeding import episode_rng

if TYPE_CHECKING:
    from auginsert.env import InitialCondition
    from auginsert.variations.base import VariationSet

log = logging.getLogger(__name__)
WORKER_START_TIMEOUT_S = 300  # a worker that has not connected by then is an error (RolloutError)
WORKER_MODULE = "auginsert.rollout.worker"  # what each worker process runs (python -m)
PROGRESS_EVERY_S = 60.0  # a progress line in the job log at most this often (a long evaluation or round)
# batched obs -> (B, 3) actions; a policy with ``act(batch, episodes, steps)`` is called that way
# instead, told each row's episode index and step within it (a chunking head's action queues)
Policy = Callable[[dict[str, np.ndarray]], np.ndarray]
# The env's info at an episode's last step that a rollout result carries (auginsert.env.insertion):
# the verdict under the authors' rule and the strict reading (peaks, whether a limit was crossed).
EPISODE_INFO = ("success", "failure", "strict_success", "limit_crossed", "peak_force_n", "peak_torque_nm")
# A policy's action row that is not finite ends its episode, failed for this reason (the batch goes on).
INVALID_ACTION = "invalid_action"
# The simulator's truth, added to the observations only for a policy declared privileged (a
# reference that may see the state, e.g. auginsert.benchmark.examples.privileged_scripted): the peg
# centre in the hole's frame (3,) m, the hole's world rotation (3, 3) and the noise-free wrench (12,).
PRIVILEGED_KEYS = ("state_peg_in_hole", "state_hole_rot", "state_ft")


class RolloutError(RuntimeError):
    """A rollout worker process that died or stopped answering (its exit code in the message)."""


def privileged_state(env, info: Mapping | None) -> dict[str, np.ndarray]:
    """The :data:`PRIVILEGED_KEYS` of ``env`` now (``info``: the last step's, None right after reset)."""
    ft = env.wrench() if info is None else info["ft"]
    return {"state_peg_in_hole": np.asarray(env.peg_in_hole(), np.float64),
            "state_hole_rot": np.asarray(env.object_rotation("hole"), np.float64),
            "state_ft": np.asarray(ft, np.float64)}  # fmt: skip


def plan_episodes(varset: VariationSet, seed: int, stage: str, episodes: int) -> list[tuple[dict, InitialCondition]]:
    """(variation values, initial condition) of every episode, independent of scheduling."""
    from auginsert.env import InitialCondition

    plan = []
    for i in range(episodes):
        rng = episode_rng(seed, stage, i, 0)
        plan.append((varset.sample(rng), InitialCondition.sample(rng)))
    return plan


# what an episode ended before its first env step reports (an invalid first action)
_NO_INFO = {"success": False, "failure": None, "strict_success": False, "limit_crossed": False,
            "peak_force_n": 0.0, "peak_torque_nm": 0.0}  # fmt: skip


class _EnvGroup:
    """Envs of one process: start episodes and step them."""

    def __init__(self, n: int, entries: Sequence[Mapping], use_images: bool, seed: int,
                 privileged: bool = False) -> None:  # fmt: skip
        from auginsert.env import make_env

        self.envs = [make_env(seed=seed, use_images=use_images) for _ in range(n)]
        self.privileged = privileged
        self.use(entries)

    def use(self, entries: Sequence[Mapping]) -> None:
        """Draw the next episodes' variations from ``entries`` (each start re-applies the canonical
        env first, so nothing of an earlier variation set carries over)."""
        from auginsert.variations.base import VariationSet

        self.varset = VariationSet.from_entries("rollout", entries)

    def start(self, slot: int, values: dict, initial: InitialCondition) -> dict:
        self.varset.apply(self.envs[slot], values)
        obs = self.envs[slot].reset(initial)
        return self._with_state(slot, obs, None)

    def step(self, slot: int, action: np.ndarray) -> tuple[dict, bool, dict]:
        obs, _, done, info = self.envs[slot].step(action)
        return self._with_state(slot, obs, info), done, {key: info[key] for key in EPISODE_INFO}

    def _with_state(self, slot: int, obs: dict, info: dict | None) -> dict:
        return {**obs, **privileged_state(self.envs[slot], info)} if self.privileged else obs

    def renderer(self, slot: int) -> str:
        """Which OpenGL implementation renders this process's cameras (``MUJOCO_GL``, vendor, renderer)."""
        return self.envs[slot].renderer_info()

    def close(self) -> None:
        for env in self.envs:
            env.close()


def _serve(conn, n: int, entries: list, use_images: bool, seed: int, privileged: bool = False) -> None:
    group = _EnvGroup(n, entries, use_images, seed, privileged)
    while True:
        cmd, args = conn.recv()
        if cmd == "close":
            group.close()
            conn.close()
            return
        if cmd == "use":
            group.use(args)
            conn.send(None)
            continue
        conn.send([getattr(group, cmd)(*a) for a in args])


def _start_worker(n: int, entries: list, use_images: bool, seed: int, privileged: bool = False):
    """A worker as a fresh interpreter (``python -m auginsert.rollout.worker``) connected over a
    local socket: unlike multiprocessing's spawn it never re-runs the parent's main script (a
    Snakemake script), and unlike fork it does not inherit torch's thread pools."""
    authkey = secrets.token_bytes(16)
    with Listener(family="AF_UNIX", authkey=authkey) as listener:
        proc = subprocess.Popen([sys.executable, "-m", WORKER_MODULE, listener.address, authkey.hex()])
        conn = _accept(listener, proc)
    conn.send((n, entries, use_images, seed, privileged))
    return proc, conn


def _accept(listener: Listener, proc: subprocess.Popen):
    """The worker's connection, or a :class:`RolloutError` if it exits before connecting or does not
    connect within :data:`WORKER_START_TIMEOUT_S` (instead of waiting on the listener for ever)."""
    accepted: dict = {}

    def accept() -> None:
        try:
            accepted["conn"] = listener.accept()
        except Exception as err:  # the listener closed under it, or a failed handshake
            accepted["error"] = err

    waiter = threading.Thread(target=accept, daemon=True)
    waiter.start()
    deadline = time.monotonic() + WORKER_START_TIMEOUT_S
    while waiter.is_alive():
        waiter.join(0.2)
        if waiter.is_alive() and proc.poll() is not None:
            raise RolloutError(f"a rollout worker exited with code {proc.returncode} before it connected "
                               "(its error is above in the job log)")  # fmt: skip
        if waiter.is_alive() and time.monotonic() > deadline:
            proc.kill()
            proc.wait()
            raise RolloutError(f"a rollout worker did not connect within {WORKER_START_TIMEOUT_S} s")
    if "error" in accepted:
        proc.kill()
        proc.wait()
        raise RolloutError(f"a rollout worker's connection failed: {accepted['error']}")
    return accepted["conn"]


class RolloutRunner:
    """A pool of ``n_envs`` envs (split over ``workers`` processes, or in-process if 0).

    Args:
        entries: the variation set's config entries (re-built in each worker).
        n_envs: envs stepped in lockstep (the policy's batch size).
        workers: processes holding the envs; 0 keeps them in this process.
        use_images: render the wrist cameras (False when the policy uses no image).
        privileged: add the simulator's truth to every observation (:data:`PRIVILEGED_KEYS`), for a
            reference policy declared privileged; never for a policy that is being measured.
    """

    def __init__(self, entries: Sequence[Mapping], n_envs: int, workers: int, use_images: bool, seed: int = 0,
                 privileged: bool = False) -> None:  # fmt: skip
        self.n_envs, self.workers = n_envs, min(workers, n_envs)  # no idle worker processes
        workers = self.workers
        if workers == 0:
            self._local = _EnvGroup(n_envs, entries, use_images, seed, privileged)
            self._slots = [(None, i) for i in range(n_envs)]
            return
        sizes = [n_envs // workers + (w < n_envs % workers) for w in range(workers)]
        self._pipes, self._procs, self._slots = [], [], []
        for w, size in enumerate(sizes):
            try:
                proc, conn = _start_worker(size, list(entries), use_images, seed, privileged)
            except RolloutError:
                self.close()  # the workers started before this one
                raise
            self._pipes.append(conn)
            self._procs.append(proc)
            self._slots += [(w, i) for i in range(size)]

    def _call(self, cmd: str, calls: dict[int, list]) -> list:
        """calls: slot -> args; returns results per slot, running every worker's share concurrently."""
        if self.workers == 0:
            return {s: getattr(self._local, cmd)(self._slots[s][1], *a) for s, a in calls.items()}
        per_worker: dict[int, list] = {}
        for s, a in calls.items():
            per_worker.setdefault(self._slots[s][0], []).append((s, a))
        for w, items in per_worker.items():
            self._send(w, (cmd, [(self._slots[s][1], *a) for s, a in items]))
        out = {}
        for w, items in per_worker.items():
            for (s, _), result in zip(items, self._recv(w), strict=True):
                out[s] = result
        return out

    def _send(self, w: int, message: object) -> None:
        try:
            self._pipes[w].send(message)
        except OSError as err:
            raise self._died(w, err) from err

    def _recv(self, w: int) -> object:
        try:
            return self._pipes[w].recv()
        except (EOFError, OSError) as err:
            raise self._died(w, err) from err

    def _died(self, w: int, err: BaseException) -> RolloutError:
        proc = self._procs[w]
        try:
            code = proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            code = "none yet"
        return RolloutError(f"rollout worker {w} (pid {proc.pid}) died: exit code {code} ({type(err).__name__})")

    def use(self, entries: Sequence[Mapping]) -> None:
        """Switch every env to another variation set (an evaluation job's next condition): the envs,
        their renderers and compiled structures are kept, which saves a job's startup per condition."""
        if self.workers == 0:
            self._local.use(entries)
            return
        for w in range(len(self._pipes)):
            self._send(w, ("use", list(entries)))
        for w in range(len(self._pipes)):
            self._recv(w)

    def renderer(self) -> str:
        """The OpenGL renderer of the first env's process (for the job log: EGL may pick the NVIDIA
        driver or Mesa's llvmpipe)."""
        return self._call("renderer", {0: ()})[0]

    def run(self, policy: Policy, plan: Sequence[tuple[dict, InitialCondition]]) -> list[dict]:
        """Roll ``policy`` over every planned episode; one result dict per episode, in plan order."""
        pending = list(range(len(plan)))
        active: dict[int, dict] = {}  # slot -> {"episode", "obs", "steps"}
        results: dict[int, dict] = {}
        start = last_log = time.perf_counter()
        policy_steps = 0

        def refill(free: list[int]) -> None:
            starts = {}
            for s in free:
                if pending:
                    i = pending.pop(0)
                    active[s] = {"episode": i, "steps": 0}
                    starts[s] = plan[i]
            for s, obs in self._call("start", starts).items():
                active[s]["obs"] = obs

        refill(list(range(self.n_envs)))
        while active:
            slots = sorted(active)
            batch = {key: np.stack([active[s]["obs"][key] for s in slots]) for key in active[slots[0]]["obs"]}
            if (act := getattr(policy, "act", None)) is not None:  # a policy told each row's episode and step
                episodes = [active[s]["episode"] for s in slots]
                actions = act(batch, episodes, [active[s]["steps"] for s in slots])
            else:
                actions = policy(batch)
            actions = np.asarray(actions, dtype=np.float64)
            valid = np.isfinite(actions).reshape(len(slots), -1).all(axis=1)
            stepped = self._call("step", {s: (actions[n],) for n, s in enumerate(slots) if valid[n]})
            invalid = {slots[n] for n in np.flatnonzero(~valid)}  # a NaN / inf action ends its episode, failed
            for s in invalid:
                stepped[s] = (None, True, {**active[s].get("info", _NO_INFO), "success": False,
                                           "strict_success": False, "failure": INVALID_ACTION})  # fmt: skip
            policy_steps += len(slots)
            if (now := time.perf_counter()) - last_log >= PROGRESS_EVERY_S:
                last_log = now
                successes = sum(bool(r["success"]) for r in results.values())
                log.info("rollouts: %d / %d episodes done (%d successes), %.0f policy steps/s",
                         len(results), len(plan), successes, policy_steps / (now - start))  # fmt: skip
            free = []
            for s, (obs, done, info) in stepped.items():
                slot = active[s]
                slot["steps"] += s not in invalid  # an invalid action is not a step of the env
                slot["obs"], slot["info"] = obs, info
                if done:
                    del active[s]
                    i = slot["episode"]
                    results[i] = {"episode": i, "steps": slot["steps"], **info, "variations": plan[i][0]}
                    free.append(s)
            refill(free)
        return [results[i] for i in range(len(plan))]

    def close(self) -> None:
        """Stop the workers / free the renderers."""
        if self.workers == 0:
            self._local.close()
            return
        for pipe in self._pipes:
            with contextlib.suppress(OSError):  # already gone (the error that brought us here named it)
                pipe.send(("close", None))
        for proc in self._procs:
            try:
                proc.wait(timeout=60)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def worker_main(argv: list[str]) -> None:
    """Entry of a worker process: connect back to the runner and serve env commands."""
    conn = Client(argv[1], family="AF_UNIX", authkey=bytes.fromhex(argv[2]))
    _serve(conn, *conn.recv())

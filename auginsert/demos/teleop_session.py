"""The teleoperation session: keys, key state and the episode logic of keyboard demos.

Keys, world axes (the authors' map): ``w``/``s`` = -x/+x, ``a``/``d`` = -y/+y (the insertion
axis), ``f``/``r`` = -z/+z; ``p`` = pause, ``q`` = discard the episode, ``space`` = next episode
now, ``esc`` = save and stop. :class:`TeleopSession` holds all the logic and takes key sets, so it
runs headless in tests; the window (:mod:`auginsert.demos.teleop_window`) draws it and the command
line (:mod:`auginsert.demos.teleop`) runs both. Imports go one way: teleop -> teleop_window ->
teleop_session.
"""

from __future__ import annotations

import collections
import dataclasses
import pathlib

import numpy as np

from auginsert import dataset
from auginsert.demos import env_args
from auginsert.demos.collect import EpisodeRecorder, SuccessHold, episode_spec, split_train_valid
from auginsert.env import InitialCondition, InsertionEnv
from auginsert.utils.seeding import episode_rng

MOVES = {"w": (0, -1.0), "s": (0, 1.0), "a": (1, -1.0), "d": (1, 1.0), "f": (2, -1.0), "r": (2, 1.0)}
PAUSE, DISCARD, NEXT, QUIT = "p", "q", "space", "esc"


class KeyState:
    """Which move keys act on the next control step: those held, plus one queued tap.

    A press is queued once (key repeats are not presses), so a tap shorter than a control step
    still moves exactly one step, and a held key moves every step until released.
    """

    def __init__(self) -> None:
        self.held: set[str] = set()
        self._taps: collections.deque[str] = collections.deque()

    def press(self, key: str) -> None:
        """A move key went down."""
        if key not in self.held:
            self.held.add(key)
            self._taps.append(key)

    def release(self, key: str) -> None:
        """A move key went up."""
        self.held.discard(key)

    def take(self) -> set[str]:
        """The keys of the next control step (consumes one queued tap)."""
        return self.held | ({self._taps.popleft()} if self._taps else set())

    def pending(self) -> bool:
        """A key is held or a tap is waiting."""
        return bool(self.held or self._taps)

    def clear(self) -> None:
        """Forget queued taps (held keys stay held)."""
        self._taps.clear()


def action_of(keys: set[str]) -> np.ndarray:
    """(3,) action in {-1, 0, 1} per world axis; opposite keys cancel."""
    action = np.zeros(3)
    for key in keys & MOVES.keys():
        axis, sign = MOVES[key]
        action[axis] += sign
    return action


@dataclasses.dataclass(frozen=True)
class EpisodeEnd:
    """Why an episode ended (shown before the next reset).

    Attributes:
        reason: ``"success"``, ``"force_limit"``, ``"torque_limit"``, ``"horizon"`` or ``"discarded"``.
        saved: the episode was kept.
        steps: control steps taken.
        peak_force_n, peak_torque_nm: the episode's largest |force| and |torque| component.
    """

    reason: str
    saved: bool
    steps: int
    peak_force_n: float
    peak_torque_nm: float


class TeleopSession:
    """Turns key sets into env steps; keeps successful episodes.

    States: ``waiting`` (reset, no step until a move key), ``running``, ``paused`` and ``ended``
    (``end`` says why; :meth:`next_episode` resets). As in the authors' collection loop, an
    episode goes on after its first success until success has held ``SUCCESS_HOLD_STEPS`` more
    steps (:class:`~auginsert.demos.collect.SuccessHold`), and is saved then (``success_step``
    records the first success); one whose success does not hold by the horizon is discarded
    (``success_not_held``).

    Args:
        env: the canonical env, made with ``step_after_done=True`` (the success tail).
        seed: base seed of the initial conditions (episode ``k`` uses ``("demos", k)`` streams).
    """

    def __init__(self, env: InsertionEnv, seed: int) -> None:
        self.env, self.seed = env, seed
        self.episodes: list[dict] = []
        self.discarded = 0
        self.running = True
        self.end: EpisodeEnd | None = None
        self._attempt = 0
        self._start()

    @property
    def state(self) -> str:
        """``waiting``, ``running``, ``paused`` or ``ended``."""
        if self.end is not None:
            return "ended"
        return "paused" if self.paused else ("waiting" if self.steps == 0 else "running")

    @property
    def steps(self) -> int:
        """Control steps taken in this episode."""
        return len(self._recorder.actions)

    def _start(self) -> None:
        index = len(self.episodes)
        rng = episode_rng(self.seed, "demos", index, self._attempt)
        self.env.clear_variations()
        self.obs = self.env.reset(InitialCondition.sample(rng))
        self.ft = self.env.wrench()
        self.info: dict = {"peak_force_n": 0.0, "peak_torque_nm": 0.0, "limit_crossed": False}
        self.paused, self.end = False, None
        self._hold = SuccessHold()
        self._spec = episode_spec(self.env, [self.seed, "demos", index, self._attempt], "teleop")
        self._recorder = EpisodeRecorder(self.env)

    def step(self, keys: set[str]) -> EpisodeEnd | None:
        """One control step with the move keys ``keys`` (none: a zero action); the episode's end
        if it ended on this step. Waiting for the first move key, paused or ended: no step."""
        if self.end is not None or self.paused or (self.steps == 0 and not keys & MOVES.keys()):
            return None
        done, info = self._recorder.step(action_of(keys))
        self.obs, self.ft, self.info = self._recorder.last_obs, info["ft"], info
        hold = self._hold
        if hold.update(info, self.steps):
            first = hold.first
            spec = {**self._spec, "success": True, "failure": None, "steps": self.steps,
                    "success_step": hold.first_step,
                    "limit_crossed": bool(first["limit_crossed"]), "peak_force_n": float(first["peak_force_n"]),
                    "peak_torque_nm": float(first["peak_torque_nm"])}  # fmt: skip
            self.episodes.append(self._recorder.episode(dataset.demo_key(len(self.episodes)), spec))
            return self._finish("success", saved=True)
        if hold.first is None:
            return self._finish(info["failure"], saved=False) if done else None
        return self._finish("success_not_held", saved=False) if self.env.timestep >= self.env.horizon else None

    def handle_key(self, key: str) -> EpisodeEnd | None:
        """A non-move key: pause, discard, next episode or quit."""
        if key == QUIT:
            self.running = False
        elif key == PAUSE and self.end is None:
            self.paused = not self.paused
        elif key == DISCARD and self.end is None:
            return self._finish("discarded", saved=False)
        elif key == NEXT and self.end is not None:
            self.next_episode()
        return None

    def _finish(self, reason: str, saved: bool) -> EpisodeEnd:
        self.end = EpisodeEnd(reason, saved, self.steps, float(self.info["peak_force_n"]),
                              float(self.info["peak_torque_nm"]))  # fmt: skip
        if not saved:
            self.discarded += 1
        return self.end

    def next_episode(self) -> None:
        """Reset after an ended episode: a new start after a save, the next attempt otherwise."""
        self._attempt = 0 if self.end is not None and self.end.saved else self._attempt + 1
        self._start()

    def save(self, path: pathlib.Path, n_valid: int) -> None:
        """Write the kept episodes (robomimic layout, seeded train/valid split)."""
        masks = split_train_valid([ep["key"] for ep in self.episodes], n_valid, np.random.default_rng([self.seed, 7]))
        dataset.write_dataset(path, self.episodes, env_args(), masks)

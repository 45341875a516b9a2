"""The policy protocol as the rollout engine calls it: a factory's policy built, wrapped, timed and checked
(the protocol itself: :mod:`auginsert.benchmark`'s docstring)."""

from __future__ import annotations

import contextlib
import importlib
import logging
import signal
import threading
import traceback
import zlib
from collections.abc import Callable, Iterator, Mapping, Sequence

import numpy as np

from auginsert.benchmark.errors import PolicyError, PolicyTimeoutError
from auginsert.benchmark.policy_server import accepts

log = logging.getLogger("auginsert.benchmark")
ACTION_DIM = 3

RANGE_TOLERANCE = 1e-6  # |action| up to 1 + this is accepted (float round-off); the env clips to [-1, 1]

OUT_OF_RANGE = ("clip", "refuse")  # an action beyond [-1, 1]: clipped as the env clips and counted, or an error

COUNTS = ("invalid_action_rows", "clipped_action_rows")  # per condition: sidecar, gaps.csv, summary.md


def policy_seed(seed: int, condition: str, episode: int) -> int:
    """The seed a policy's ``reset(episode, seed=...)`` gets: from the evaluation seed, the condition
    and the episode only, so a stochastic policy is reproducible whatever the batch and the order."""
    sequence = np.random.SeedSequence([seed, zlib.crc32(condition.encode()), episode])
    return int(sequence.generate_state(1, np.uint32)[0])


@contextlib.contextmanager
def _deadline(seconds: float | None, what: str) -> Iterator[None]:
    """Raise :class:`PolicyTimeoutError` in this thread if the block runs past ``seconds`` (SIGALRM: the
    main thread only; elsewhere, or with None, no limit)."""
    if not seconds or threading.current_thread() is not threading.main_thread():
        yield
        return

    def expire(signum, frame):
        raise PolicyTimeoutError(f"{what} did not return within {seconds:g} s (--timeout-s)")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds, 1.0)  # again every second: a raise inside a __del__ is lost
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def load_factory(spec: str) -> Callable:
    """The callable ``package.module:factory`` names; errors say which part failed."""
    module_name, sep, attr = spec.partition(":")
    if not sep or not module_name or not attr:
        raise PolicyError(f"policy {spec!r}: expected 'package.module:factory'")
    try:
        module = importlib.import_module(module_name)
    except Exception as err:  # an import error, or whatever the module raises at import
        raise PolicyError(
            f"policy {spec!r}: module {module_name!r} does not import: {type(err).__name__}: {err}"
        ) from err
    target = module
    for part in attr.split("."):
        if not hasattr(target, part):
            raise PolicyError(f"policy {spec!r}: module {module_name!r} has no {attr!r}")
        target = getattr(target, part)
    if not callable(target):
        raise PolicyError(f"policy {spec!r}: {attr!r} is not callable")
    return target


def build(spec: str, kwargs: Mapping | None = None):
    """``factory(**kwargs)``; a factory that raises is named, its traceback logged."""
    factory = load_factory(spec)
    try:
        policy = factory(**dict(kwargs or {}))
    except Exception as err:
        log.error("policy %s: the factory raised\n%s", spec, traceback.format_exc())
        raise PolicyError(f"policy {spec!r}: the factory raised {type(err).__name__}: {err}") from err
    if not callable(getattr(policy, "act", None)):
        raise PolicyError(f"policy {spec!r}: the factory returned {type(policy).__name__}, which has no act()")
    return policy


class ProtocolPolicy:
    """A protocol policy as the rollout engine calls it (``act(batch, episodes, steps)``): only its
    keys, ``reset`` before each episode (with its :func:`policy_seed` where ``reset`` takes a
    ``seed``), every call under the timeout, every returned batch checked and counted.

    Args:
        policy: the object the factory built.
        name: its name in errors and tables.
        keys: the observation keys it is given.
        privileged: also give it :data:`auginsert.rollout.PRIVILEGED_KEYS`.
        out_of_range: ``clip`` (an action beyond [-1, 1] is clipped, as the env clips, and counted)
            or ``refuse`` (a :class:`PolicyError`).
        timeout_s: the longest a call may take (:class:`PolicyTimeoutError`); None: no limit.
        seed: the evaluation seed, of which each episode's policy seed is derived.
    """

    def __init__(self, policy, name: str, keys: Sequence[str], privileged: bool = False, out_of_range: str = "clip",
                 timeout_s: float | None = None, seed: int = 0) -> None:  # fmt: skip
        from auginsert.rollout import PRIVILEGED_KEYS

        if out_of_range not in OUT_OF_RANGE:
            raise ValueError(f"benchmark: out_of_range must be one of {OUT_OF_RANGE}, not {out_of_range!r}")
        self.policy, self.name = policy, name
        self.keys = tuple(keys) + (PRIVILEGED_KEYS if privileged else ())
        self.out_of_range, self.timeout_s, self.seed = out_of_range, timeout_s, seed
        self.condition = ""  # the condition being rolled (set by the caller): part of the policy seed
        self.counts = dict.fromkeys(COUNTS, 0)
        reset = getattr(policy, "reset", None)
        self._reset = reset
        self._reset_seeded = reset is not None and accepts(reset, "seed")

    def act(self, batch: Mapping[str, np.ndarray], episodes: Sequence[int], steps: Sequence[int]) -> np.ndarray:
        for episode, step in zip(episodes, steps, strict=True):
            if step == 0 and self._reset is not None:
                if self._reset_seeded:
                    self._call(self._reset, int(episode), seed=policy_seed(self.seed, self.condition, int(episode)))
                else:
                    self._call(self._reset, int(episode))
        obs = {k: batch[k] for k in self.keys}
        actions = self._call(self.policy.act, obs, [int(e) for e in episodes])
        return self.check(actions, len(episodes))

    def _call(self, fn: Callable, *args, **kwargs):
        what = f"policy {self.name!r}: {getattr(fn, '__name__', 'call')}()"
        try:
            with _deadline(self.timeout_s, what):
                return fn(*args, **kwargs)
        except PolicyError:
            raise
        except Exception as err:
            log.error("policy %s raised in %s\n%s", self.name, fn.__name__, traceback.format_exc())
            raise PolicyError(f"policy {self.name!r} raised in {fn.__name__}(): {type(err).__name__}: {err}") from err

    def check(self, actions, batch: int) -> np.ndarray:
        """``actions`` as a (batch, 3) float64 array, or a :class:`PolicyError` naming what is wrong;
        non-finite rows are kept (the engine ends their episodes as ``invalid_action``), rows beyond
        [-1, 1] clipped and counted (``out_of_range: clip``)."""
        try:
            array = np.asarray(actions)
        except Exception as err:  # e.g. a CUDA tensor: numpy cannot read it
            raise PolicyError(f"policy {self.name!r}: act() returned a {type(actions).__module__}."
                              f"{type(actions).__name__} that is not an array ({type(err).__name__}: {err}); "
                              "return a numpy array (a torch tensor: .cpu().numpy())") from err  # fmt: skip
        if array.dtype.kind not in "fiu":
            raise PolicyError(f"policy {self.name!r}: actions of dtype {array.dtype}, expected floats")
        if array.shape != (batch, ACTION_DIM):
            raise PolicyError(f"policy {self.name!r}: actions of shape {array.shape}, expected ({batch}, {ACTION_DIM})"
                              " (one row per env of the batch)")  # fmt: skip
        array = array.astype(np.float64)
        finite = np.isfinite(array).all(axis=1)
        if (~finite).any():
            self.counts["invalid_action_rows"] += int((~finite).sum())
            log.warning("policy %s: %d action row(s) not finite; their episodes end as invalid_action",
                        self.name, int((~finite).sum()))  # fmt: skip
        beyond = finite & (np.abs(np.where(np.isfinite(array), array, 0.0)) > 1.0 + RANGE_TOLERANCE).any(axis=1)
        if beyond.any():
            worst = float(np.abs(array[beyond]).max())
            if self.out_of_range == "refuse":
                raise PolicyError(f"policy {self.name!r}: an action of magnitude {worst:.4g}; actions are in [-1, 1] "
                                  "(3 mm per unit; out_of_range: refuse)")  # fmt: skip
            self.counts["clipped_action_rows"] += int(beyond.sum())
            array[finite] = np.clip(array[finite], -1.0, 1.0)
        return array

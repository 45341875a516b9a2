"""Policies for the benchmark that come with the package: worked examples of the protocol.

* :func:`privileged_scripted`: the scripted demonstrator as a policy, allowed the simulator's
  state (``privileged``): an upper reference, marked so in every table and figure.
* :func:`hold_still`: sends no motion; what the pre-load alone achieves (a lower reference).
* :func:`workflow_checkpoint`: a checkpoint this workflow trained, through the protocol (its
  benchmark tables are its evaluation tables: the same episodes, the same actions).

``python -m auginsert.benchmark --policy auginsert.benchmark.examples:privileged_scripted --privileged``
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np


class PrivilegedScripted:
    """:class:`auginsert.env.demonstrator.ScriptedDemonstrator` per episode, on the state keys."""

    modalities = "no_vision"  # renders no camera (it reads the state); its F/T and proprio go unused
    privileged = True

    def __init__(self, **params) -> None:
        from auginsert.env.demonstrator import DemonstratorParams

        self.params = DemonstratorParams(**params)
        self._demos: dict[int, object] = {}

    def reset(self, episode: int) -> None:
        from auginsert.env.demonstrator import ScriptedDemonstrator

        self._demos[episode] = ScriptedDemonstrator(self.params)

    def act(self, observations: Mapping[str, np.ndarray], episodes: Sequence[int]) -> np.ndarray:
        return np.stack([
            self._demos[e].act(observations["state_peg_in_hole"][b], observations["state_hole_rot"][b],
                               observations["state_ft"][b])
            for b, e in enumerate(episodes)
        ])  # fmt: skip


def privileged_scripted(**params) -> PrivilegedScripted:
    """The factory: ``params`` override fields of :class:`auginsert.env.demonstrator.DemonstratorParams`."""
    return PrivilegedScripted(**params)


class HoldStill:
    modalities = "no_vision"

    def act(self, observations: Mapping[str, np.ndarray], episodes: Sequence[int]) -> np.ndarray:
        return np.zeros((len(episodes), 3))


def hold_still() -> HoldStill:
    """The factory of the lower reference."""
    return HoldStill()


class WorkflowCheckpoint:
    """A ``results/train/.../checkpoint.pt`` as a protocol policy (its selected weights, on the CPU)."""

    def __init__(self, path: str, precision: str = "fp32") -> None:
        from auginsert.models import load_policy

        self.policy, state = load_policy(path, precision, "cpu")
        self.modalities = state["model_config"]["modalities"]
        self._steps: dict[int, int] = {}

    def reset(self, episode: int) -> None:
        self._steps[episode] = 0

    def act(self, observations: Mapping[str, np.ndarray], episodes: Sequence[int]) -> np.ndarray:
        steps = [self._steps[e] for e in episodes]  # a chunking head's queues need each row's step
        for e in episodes:
            self._steps[e] += 1
        return self.policy.act(observations, list(episodes), steps)


def workflow_checkpoint(path: str, precision: str = "fp32") -> WorkflowCheckpoint:
    """The factory: ``path`` to a checkpoint, ``precision`` its inference precision (fp32, bf16, auto)."""
    return WorkflowCheckpoint(path, precision)

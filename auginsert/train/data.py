"""Training data: an augmented dataset held in memory and the authors' copy sampling.

An index entry is a (demo, timestep) of a *canonical* replay; for every batch element the copy is
drawn uniformly from {canonical, the first k augmented copies} of that demo (so the canonical
trajectory has weight 1 / (k + 1)), and the timestep is clipped to that copy's length (a replay
may finish a few steps earlier or later than its demo).
"""

from __future__ import annotations

import dataclasses
import pathlib
from typing import NamedTuple

import h5py
import numpy as np

from auginsert import dataset

REBUILD = "rebuild it: rerun the augment_merge rule that wrote it, e.g. snakemake --forcerun augment_merge"


def _reason(err: Exception) -> str:
    text = str(err).strip("'\"")
    return f"unreadable or truncated HDF5 ({text})" if isinstance(err, OSError) else f"missing key ({text})"


@dataclasses.dataclass
class Trajectory:
    """One replay: observations (T, ...) per key and actions (T, 3)."""

    obs: dict[str, np.ndarray]
    actions: np.ndarray


class Batch(NamedTuple):
    """A sampled batch: observations (B, ...) per key ((B * n, ...) for an observation horizon
    n > 1, each row's n steps oldest first), actions (B, 3) or chunks (B, H, 3), and
    ``is_pad`` (B, H) bool, True where a chunk's step lies past its replay's end (a repeat of the
    last action; (B, 1) all False for single actions)."""

    obs: dict[str, np.ndarray]
    actions: np.ndarray
    is_pad: np.ndarray


class ReplayData:
    """Copies 0..k of every demo in ``split`` (``train`` or ``valid``), loaded into memory.

    Args:
        path: an augmented dataset (``results/augment/<set>/dataset.hdf5``).
        split: mask name.
        k: augmented copies per demo to use (0 = canonical only).
        keys: observation keys to load (a removed modality is never read).
        horizon: actions per target: 1 gives (B, 3) targets (BC), H > 1 gives (B, H, 3) chunks of
            the actions from the sampled step on, the steps past the copy's end repeating its last
            action and marked in ``is_pad`` (a chunking head's targets; the batches draw the same
            rows and copies).
        max_pad: at most this many padded steps per chunk: the index then leaves out the last
            ``horizon - obs_horizon - max_pad`` steps of each demo (Diffusion Policy's sampler pads
            at most ``n_action_steps - 1``); None: every step (ACT samples every step and masks the
            pad). A replayed copy shorter than its demo may still pad more at those rows.
        obs_horizon: observations per sample, as Diffusion Policy's ``n_obs_steps``: n > 1 gives
            the observations of steps t - n + 1 .. t (those before the episode's start repeat its
            first), flattened batch-major to (B * n, ...) per key, and chunks that start n - 1 steps
            before t (the reference's alignment: a chunk's first n - 1 actions are the past ones,
            those before the start repeat the first action and are not padding); 1: today's
            samples, byte for byte.

    Raises:
        ValueError: ``k`` exceeds the copies stored for some demo, naming it.
        dataset.DemoFileError: the file is unreadable or truncated, lacks a demo or key its masks name, or
            holds non-finite actions or observations; one line naming the file, what is wrong and
            the rule to rerun.
    """

    def __init__(
        self, path: pathlib.Path, split: str, k: int, keys: tuple[str, ...], horizon: int = 1,
        max_pad: int | None = None, obs_horizon: int = 1,
    ) -> None:  # fmt: skip
        if horizon < 1:
            raise ValueError(f"horizon must be >= 1, got {horizon}")
        if max_pad is not None and not 0 <= max_pad <= horizon - 1:
            raise ValueError(f"max_pad must be in [0, horizon - 1 = {horizon - 1}], got {max_pad}")
        if not 1 <= obs_horizon <= horizon:
            raise ValueError(f"obs_horizon must be in [1, horizon = {horizon}], got {obs_horizon}")
        self.keys, self.k, self.horizon, self.obs_horizon = keys, k, horizon, obs_horizon
        self.demos: list[list[Trajectory]] = []
        try:
            self._read(path, split)
        except (OSError, KeyError) as err:  # h5py: truncated file, missing group or dataset
            raise dataset.DemoFileError(f"{path}: {_reason(err)} ({REBUILD})") from err
        cut = 0 if max_pad is None else max(0, horizon - obs_horizon - max_pad)  # left out at each demo's end
        self.index = np.array([(d, t) for d, copies in enumerate(self.demos)
                               for t in range(max(1, len(copies[0].actions) - cut))]).reshape(-1, 2)  # fmt: skip

    def _read(self, path: pathlib.Path, split: str) -> None:
        k = self.k
        with h5py.File(path, "r") as f:
            masks = dataset.masks(f)
            if split not in masks:
                raise ValueError(f"{path}: no mask/{split}; masks: {sorted(masks)}")
            by_demo: dict[str, dict[int, str]] = {}
            for key in masks[split]:
                if key not in f["data"]:
                    raise dataset.DemoFileError(
                        f"{path}: mask/{split} names data/{key}, which the file lacks ({REBUILD})"
                    )
                spec = dataset.read_attrs(f["data"][key])["episode"]
                by_demo.setdefault(spec["source_demo"], {})[spec["copy"]] = key
            for source in sorted(by_demo, key=dataset.demo_index):
                copies = by_demo[source]
                if max(copies) < k:
                    raise ValueError(f"{path}: demo {source} has {max(copies)} augmented copies, k = {k} requested")
                self.demos.append([self._load(path, f["data"], copies[j]) for j in range(k + 1)])

    def _load(self, path: pathlib.Path, data: h5py.Group, name: str) -> Trajectory:
        group = data[name]
        for key in ("actions", *(f"obs/{k}" for k in self.keys)):
            if key not in group:
                raise dataset.DemoFileError(f"{path}: data/{name} lacks {key} ({REBUILD})")
        traj = Trajectory({key: group[f"obs/{key}"][()] for key in self.keys}, group["actions"][()])
        for key, value in (("actions", traj.actions), *((f"obs/{k}", v) for k, v in traj.obs.items())):
            if value.dtype.kind == "f" and not np.all(np.isfinite(value)):
                raise dataset.DemoFileError(f"{path}: data/{name}/{key} holds NaN or inf ({REBUILD})")
        return traj

    def samples(self, key: str) -> np.ndarray:
        """Every step of every loaded copy of ``key``, stacked (the normalisation statistics' input)."""
        return np.concatenate([tr.obs[key] for copies in self.demos for tr in copies])

    def __len__(self) -> int:
        return len(self.index)

    def batch(self, rng: np.random.Generator, size: int) -> Batch:
        """A random batch: observations (B, ...) per key, actions (B, 3) or (B, horizon, 3), the pad mask."""
        rows = self.index[rng.integers(len(self.index), size=size)]
        copies = rng.integers(self.k + 1, size=size)
        return self._gather(rows, copies)

    def ordered(self, size: int, copy: int = 0):
        """Deterministic batches over every (demo, t) of copy ``copy`` (0: canonical; the validation
        loss), t over the demo's steps (a shorter replayed copy repeats its last step).

        Raises:
            ValueError: ``copy`` is not one of the loaded copies 0..k.
        """
        if not 0 <= copy <= self.k:
            raise ValueError(f"copy {copy} not loaded: copies 0..{self.k} (k = {self.k})")
        for start in range(0, len(self.index), size):
            rows = self.index[start : start + size]
            yield self._gather(rows, np.full(len(rows), copy))

    def _gather(self, rows: np.ndarray, copies: np.ndarray) -> Batch:
        trajs = [self.demos[d][j] for (d, _), j in zip(rows, copies, strict=True)]
        steps = [min(t, len(tr.actions) - 1) for (_, t), tr in zip(rows, trajs, strict=True)]
        back = np.arange(1 - self.obs_horizon, 1)  # steps t - n + 1 .. t of each row, rows major: (B * n, ...)
        frames = [np.maximum(t + back, 0) for t in steps]
        obs = {key: np.concatenate([tr.obs[key][f] for tr, f in zip(trajs, frames, strict=True)]) for key in self.keys}
        if self.horizon == 1:
            actions = np.stack([tr.actions[t] for tr, t in zip(trajs, steps, strict=True)]).astype(np.float32)
            return Batch(obs, actions, np.zeros((len(rows), 1), dtype=bool))
        ahead = np.arange(self.horizon) - (self.obs_horizon - 1)
        is_pad = np.stack([t + ahead > len(tr.actions) - 1 for tr, t in zip(trajs, steps, strict=True)])
        chunks = [tr.actions[np.clip(t + ahead, 0, len(tr.actions) - 1)] for tr, t in zip(trajs, steps, strict=True)]
        return Batch(obs, np.stack(chunks).astype(np.float32), is_pad)

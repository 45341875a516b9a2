"""A trained policy as a batched callable, and loading it from a checkpoint with clear errors.

A checkpoint carries ``digest``, the SHA-256 of everything else in it
(:func:`auginsert.utils.digest.content_sha256`), checked on load: flipped bytes that torch still
reads as a checkpoint are refused instead of evaluated. Checkpoints written before digests existed
load unverified, with a warning in the log.
"""

from __future__ import annotations

import dataclasses
import logging
import pathlib
from collections.abc import Mapping

import numpy as np
import torch

from auginsert.modalities import input_keys
from auginsert.models.head import traits_of
from auginsert.models.registry import build_model
from auginsert.models.scaling import InputScaling
from auginsert.utils.device import autocast, use_bf16
from auginsert.utils.digest import content_sha256

log = logging.getLogger(__name__)
CHECKPOINT_KEYS = ("model", "config", "model_config", "scaling", "provenance")


class TorchPolicy:
    """Batched observations (the env's keys, batch first, NumPy on the CPU) -> (B, 3) float32 actions.

    The envs stay on the CPU; each batch goes to the model's device, one forward runs there and
    the actions come back as a NumPy array.

    Args:
        model: the policy network, on ``device``.
        scaling: the input scaling it was trained with.
        keys: observation keys it reads (``input_keys(modalities)``).
        bf16: run under bf16 autocast.
        device: where the model's weights are.
    """

    def __init__(
        self, model: torch.nn.Module, scaling: InputScaling, keys: tuple[str, ...], bf16: bool,
        device: torch.device | str = "cpu",
    ) -> None:  # fmt: skip
        self.model, self.scaling, self.keys, self.bf16 = model, scaling, keys, bf16
        self.device = torch.device(device)

    def act(self, batch: Mapping[str, np.ndarray], episodes: list[int], steps: list[int]) -> np.ndarray:
        """The rollout engine's call: rows' episodes and steps do not matter to a one-step policy."""
        return self(batch)

    @torch.no_grad()
    def __call__(self, batch: Mapping[str, np.ndarray]) -> np.ndarray:
        was_training = self.model.training
        self.model.eval()
        with autocast(self.device, self.bf16):
            out = self.model(self.scaling(batch, self.keys, self.device)).float().cpu().numpy()
        self.model.train(was_training)
        return out


class ChunkPolicy(TorchPolicy):
    """A chunking head's policy, called as :meth:`act` by the rollout engine with each row's
    episode index and step within its episode (step 0 forgets the episode's earlier chunks).

    * queue (``action_steps``): each env executes that many actions of a sampled chunk, then
      samples the next one;
    * temporal ensembling (a model with ``temporal_ensemble``, ACT's): every step samples a chunk
      and executes the average of all chunks' predictions for this step, weighted
      ``exp(-ensemble_m * i)``, ``i = 0`` the oldest chunk; with ``ensemble_window`` W only the W
      newest chunks covering the step (``i = 0`` the oldest of them).

    ``samples`` > 1 (a head that samples from noise): each chunk is the mean of that many chunks
    sampled from independent noise, the first from the noise a single sample uses (what tells
    the sampling's spread from the training as the cause of an ending).

    A head with ``obs_horizon`` n > 1 (Diffusion Policy's ``n_obs_steps``) samples from each
    episode's last n observations, oldest first (at an episode's start the first repeated, as the
    reference's observation queue), and its chunks start n - 1 steps in the past: execution reads
    them from index n - 1. The policy keeps the last n - 1 observations of each episode.

    A chunk's initial noise (for a head that samples from noise) is drawn from a generator seeded
    by (``seed``, episode, step), so the noise of an episode depends on the episode alone, not on
    which envs share its batch, the order of episodes or an earlier condition of the same job.
    """

    def __init__(self, model: torch.nn.Module, scaling: InputScaling, keys: tuple[str, ...], bf16: bool,
                 device: torch.device | str = "cpu", seed: int = 0, action_steps: int | None = None,
                 ensemble: bool | None = None, ensemble_window: int | None = None,
                 samples: int = 1) -> None:  # fmt: skip
        super().__init__(model, scaling, keys, bf16, device)
        if samples < 1 or (ensemble_window is not None and ensemble_window < 1):
            raise ValueError(f"samples ({samples}) and ensemble_window ({ensemble_window}) must be >= 1")
        self.seed, self.samples = seed, samples
        traits = traits_of(model)  # how chunks are executed: the head's settings unless given (with_execution)
        self.ensemble_window = traits.ensemble_window if ensemble_window is None else ensemble_window
        self.action_steps: int = traits.action_steps if action_steps is None else action_steps
        self.ensemble = bool(traits.temporal_ensemble if ensemble is None else ensemble)
        self.queues: dict[int, list[np.ndarray]] = {}  # episode -> its chunk's remaining actions
        self.chunks: dict[int, list[tuple[int, np.ndarray]]] = {}  # episode -> (step, chunk) still covering now
        self.offset = traits.obs_horizon - 1  # a chunk's steps before the current one
        self.history: dict[int, list[dict[str, np.ndarray]]] = {}  # episode -> its last `offset` observations

    def noise(self, episode: int, step: int, sample: int = 0) -> torch.Tensor:
        """(horizon, 3) initial noise of the chunk sampled at ``step`` of ``episode`` (``sample`` > 0:
        the further samples of a mean)."""
        entropy = [self.seed, episode, step] + ([sample] if sample else [])
        seed = int(np.random.SeedSequence(entropy).generate_state(1)[0])
        generator = torch.Generator().manual_seed(seed)
        return torch.randn(self.model.horizon, 3, generator=generator)

    def _sample(self, batch: Mapping[str, np.ndarray], rows: list[int], episodes: list[int],
                steps: list[int]) -> np.ndarray:  # fmt: skip
        """(len(rows), horizon, 3) chunks for the given rows of the batch."""
        was_training = self.model.training
        self.model.eval()
        obs = {k: v[rows] for k, v in batch.items()} if not self.offset else self._stacked(batch, rows, episodes)
        scaled = self.scaling(obs, self.keys, self.device)
        draws = []
        for j in range(self.samples):
            noise = torch.stack([self.noise(episodes[i], steps[i], j) for i in rows]).to(self.device)
            with torch.no_grad(), autocast(self.device, self.bf16):
                draws.append(self.model.sample(scaled, noise).float().cpu().numpy())
        self.model.train(was_training)
        return draws[0] if self.samples == 1 else np.mean(draws, axis=0)

    def _stacked(self, batch: Mapping[str, np.ndarray], rows: list[int], episodes: list[int]) -> dict:
        """(len(rows) * n, ...) per key: each row's episode's last n observations, oldest first."""
        n, out = self.offset + 1, {}
        for key, value in batch.items():
            frames = []
            for i in rows:
                past = [h[key] for h in self.history.get(episodes[i], [])]
                first = past[0] if past else value[i]
                frames += [first] * (n - 1 - len(past)) + past + [value[i]]
            out[key] = np.stack(frames)
        return out

    def _remember(self, batch: Mapping[str, np.ndarray], episodes: list[int]) -> None:
        """Keep each row's observation as its episode's newest past one (a head with obs_horizon > 1)."""
        for i, episode in enumerate(episodes):
            past = self.history.setdefault(episode, [])
            past.append({k: np.array(v[i]) for k, v in batch.items()})
            del past[: -self.offset]

    def act(self, batch: Mapping[str, np.ndarray], episodes: list[int], steps: list[int]) -> np.ndarray:
        """(B, 3) actions for rows of episodes ``episodes`` at ``steps`` (0: the episode's first step)."""
        for episode, step in zip(episodes, steps, strict=True):
            if step == 0:
                self.queues.pop(episode, None)
                self.chunks.pop(episode, None)
                self.history.pop(episode, None)
        actions = self._ensembled(batch, episodes, steps) if self.ensemble else self._queued(batch, episodes, steps)
        if self.offset:
            self._remember(batch, episodes)
        return actions

    def _ensembled(self, batch: Mapping[str, np.ndarray], episodes: list[int], steps: list[int]) -> np.ndarray:
        out, at = [], self.offset  # a chunk sampled at step s predicts step s + i - offset at index i
        chunks = self._sample(batch, list(range(len(episodes))), episodes, steps)
        for episode, step, chunk in zip(episodes, steps, chunks, strict=True):
            live = [(s, c) for s, c in self.chunks.get(episode, []) if step - s < len(c) - at] + [(step, chunk)]
            if self.ensemble_window is not None:
                live = live[-self.ensemble_window :]
            self.chunks[episode] = live  # oldest first
            weights = np.exp(-self.model.ensemble_m * np.arange(len(live)))
            predictions = np.stack([c[step - s + at] for s, c in live])
            out.append((weights[:, None] * predictions).sum(0) / weights.sum())
        return np.stack(out).astype(np.float32)

    def _queued(self, batch: Mapping[str, np.ndarray], episodes: list[int], steps: list[int]) -> np.ndarray:
        need = [i for i, e in enumerate(episodes) if not self.queues.get(e)]
        if need:
            for i, chunk in zip(need, self._sample(batch, need, episodes, steps), strict=True):
                self.queues[episodes[i]] = list(chunk[self.offset : self.offset + self.action_steps])
        return np.stack([self.queues[e].pop(0) for e in episodes])

    def __call__(self, batch: Mapping[str, np.ndarray]) -> np.ndarray:
        raise TypeError("a chunking policy needs each row's episode and step: call act(batch, episodes, steps)")


def make_policy(model: torch.nn.Module, scaling: InputScaling, keys: tuple[str, ...], bf16: bool,
                device: torch.device | str = "cpu") -> TorchPolicy:  # fmt: skip
    """The rollout policy of ``model``: :class:`ChunkPolicy` for a chunking head (its traits say
    ``chunked``: it has ``sample``), else :class:`TorchPolicy` (one action per forward)."""
    cls = ChunkPolicy if traits_of(model).chunked else TorchPolicy
    return cls(model, scaling, keys, bf16, device)


def with_execution(policy: ChunkPolicy, action_steps: int | None = None, temporal_ensemble: bool | None = None,
                   ensemble_window: int | None = None, samples: int | None = None,
                   timestep_spacing: str | None = None) -> ChunkPolicy:  # fmt: skip
    """A new :class:`ChunkPolicy` on ``policy``'s weights, scaling and noise seed that executes its
    chunks otherwise: ``action_steps`` actions of each chunk open loop, or temporal ensembling on
    or off (a head with that field, ACT's) over the newest ``ensemble_window`` chunks, or each
    chunk the mean of ``samples`` samples, or sampled with another DDIM ``timestep_spacing`` (a
    head with that field, Diffusion's). The settings are checked by the head's own config, as
    at training; the queues start empty and ``policy`` is unchanged. What
    ``benchmarks/execution_horizon.py`` separates a trained head's execution from its training with.
    """
    if not isinstance(policy, ChunkPolicy):
        raise TypeError(f"with_execution: {type(policy).__name__} executes no chunks")
    cfg = policy.model.cfg
    fields = {f.name for f in dataclasses.fields(cfg)}
    if temporal_ensemble and "temporal_ensemble" not in fields:
        raise ValueError(f"with_execution: {type(cfg).__name__} has no temporal ensembling")
    model = policy.model
    if timestep_spacing is not None:
        if "timestep_spacing" not in fields:
            raise ValueError(f"with_execution: {type(cfg).__name__} has no DDIM timestep spacing")
        try:
            model = model.with_spacing(timestep_spacing)
        except ValueError as err:
            raise ValueError(f"with_execution: {err}") from err
    given = {"action_steps": action_steps, "temporal_ensemble": temporal_ensemble}
    try:
        cfg = dataclasses.replace(cfg, **{k: v for k, v in given.items() if v is not None and k in fields})
    except ValueError as err:
        raise ValueError(f"with_execution: {err}") from err
    ensemble = policy.ensemble if temporal_ensemble is None else bool(temporal_ensemble)
    steps = policy.action_steps if action_steps is None else cfg.action_steps
    window = policy.ensemble_window if ensemble_window is None else ensemble_window
    return ChunkPolicy(model, policy.scaling, policy.keys, policy.bf16, policy.device, policy.seed,
                       action_steps=steps, ensemble=ensemble, ensemble_window=window,
                       samples=policy.samples if samples is None else samples)  # fmt: skip


def seal(state: dict) -> dict:
    """``state`` with its content digest under ``digest`` (what :func:`load_checkpoint` checks)."""
    body = {k: v for k, v in state.items() if k != "digest"}
    return {**body, "digest": content_sha256(body)}


def load_checkpoint(path: pathlib.Path) -> dict:
    """A training checkpoint (``checkpoint.pt``), checked for the keys a policy needs."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"checkpoint {path} does not exist (train it first: its train_policy rule)")
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as err:  # torch raises several types for a corrupt or foreign file
        raise ValueError(f"checkpoint {path} cannot be read by torch.load (rerun train_policy): {err}") from err
    if not isinstance(state, dict):
        raise ValueError(f"checkpoint {path} holds a {type(state).__name__}, not a checkpoint dict")
    missing = [k for k in CHECKPOINT_KEYS if k not in state]
    if missing:
        raise ValueError(f"checkpoint {path} lacks {missing} (not written by auginsert.train?)")
    body = {k: v for k, v in state.items() if k != "digest"}
    if "digest" not in state:  # the older format: loads, unverified
        log.warning("checkpoint %s carries no content digest (written before digests existed): not verified", path)
    elif content_sha256(body) != state["digest"]:
        raise ValueError(f"checkpoint {path} is corrupted: its content does not match its digest (rerun train_policy)")
    if state["model"] is None:
        raise ValueError(f"checkpoint {path} has no selected weights (no rollout round ran)")
    return state


def load_policy(
    path: pathlib.Path, precision: str = "auto", device: torch.device | str = "cpu"
) -> tuple[TorchPolicy, dict]:
    """(policy, checkpoint dict) from a training checkpoint; the weights are its selected ones.

    Args:
        path: ``checkpoint.pt`` (its tensors are read onto the CPU, wherever it was trained).
        precision: ``auto`` (bf16 where ``device`` runs it natively), ``bf16`` or ``fp32``.
        device: where the policy runs (a resolved device, :func:`auginsert.utils.device.resolve_device`).
    """
    device = torch.device(device)
    state = load_checkpoint(path)
    fields = {k: tuple(v) if isinstance(v, list) else v for k, v in state["model_config"].items()}
    model = build_model({"type": state["config"]["model"]["type"], **fields})
    try:
        model.load_state_dict(state["model"])
    except RuntimeError as err:
        raise ValueError(f"checkpoint {path}: weights do not fit its model_config: {err}") from err
    model.to(device).eval()
    bf16 = use_bf16(precision, device)
    keys = input_keys(fields["modalities"])
    try:
        scaling = InputScaling.from_dict(state["scaling"])
        scaling.require(keys)
    except (TypeError, ValueError) as err:
        raise ValueError(f"checkpoint {path}: input scaling is not usable: {err}") from err
    return make_policy(model, scaling, keys, bf16, device), state

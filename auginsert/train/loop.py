"""Behaviour cloning with rollout-based checkpoint selection (paper §V-A, facts §6.2).

L2 loss between the tanh output and the recorded action, AdamW (constant lr, fused), bf16
autocast on CPUs with AMX/AVX512-bf16. Every ``eval_every`` steps: validation loss on
``mask/valid`` and ``rollout_episodes`` rollouts on the *training* variation set with fixed seeds;
the best checkpoint by rollout success (earliest on ties) is kept. Each round's row of
``metrics.jsonl`` also holds its learning-curve points: every ``eval_every / 10`` steps the mean
training loss since the previous point and the validation loss. F/T and proprio inputs are
normalised by the training split's per-channel statistics (``normalize``), saved with the
checkpoint. A resume checkpoint (model, optimizer, RNG states, metrics so far, the run's
fingerprint) is written atomically at every round, so a killed run rerun with the same arguments
continues and ends with the same weights as an uninterrupted one; a rerun with another config,
dataset or training code discards it (:mod:`auginsert.train.resume`), and a finished run removes it.
"""

from __future__ import annotations

import collections
import copy
import dataclasses
import json
import logging
import pathlib
from collections.abc import Mapping, Sequence

import numpy as np
import torch
from tqdm import tqdm

from auginsert.models import InputScaling, build_model, input_keys, parameter_count
from auginsert.models.policy import TorchPolicy, bf16_supported, seal
from auginsert.models.scaling import NORMALIZED_KEYS
from auginsert.train import resume as resuming
from auginsert.train.data import ReplayData
from auginsert.train.rollout import RolloutRunner, plan_episodes
from auginsert.utils.atomic import atomic_path
from auginsert.utils.params import params_from_dict
from auginsert.utils.provenance import provenance
from auginsert.variations.base import VariationSet

log = logging.getLogger(__name__)
CURVE_POINTS_PER_ROUND = 10  # learning-curve points (training loss of the window, validation loss) per round


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    """One training run (the resolved slice of a train rule).

    Attributes:
        modalities: modality setting (``auginsert.models.MODALITIES``).
        k: augmented copies per demo sampled besides the canonical replay.
        seed: training seed (weights, batches).
        steps: gradient steps (paper: 25,000).
        batch_size: samples per step (paper: 128).
        lr: AdamW learning rate (paper: 1e-4, constant, no weight decay).
        eval_every: steps between rollout rounds (paper: 1,250).
        rollout_episodes: rollouts per round (paper: 50).
        rollout_seed: seed of the rollout episodes, the same every round (authors: 20252025).
        rollout_envs: envs stepped in lockstep; rollout_workers: processes holding them.
        model: model entry ``{type: ..., fields}`` (modalities is set from ``modalities``).
        precision: ``auto`` (bf16 where the CPU supports it), ``bf16`` or ``fp32``.
        threads: torch intra-op threads.
        normalize: normalise F/T and proprio by the training split's per-channel statistics
            (``auginsert.models.scaling``); False keeps the unit scaling only (an ablation).
        ft_std: ``channel`` (a std per F/T channel) or ``quantity`` (one std for all forces, one
            for all torques; ``InputScaling.fitted``).
    """

    modalities: str
    k: int
    seed: int
    steps: int
    batch_size: int
    lr: float
    eval_every: int
    rollout_episodes: int
    rollout_seed: int
    rollout_envs: int
    rollout_workers: int
    model: Mapping
    precision: str = "auto"
    threads: int = 2
    normalize: bool = True
    ft_std: str = "channel"

    def __post_init__(self) -> None:
        if self.ft_std not in ("channel", "quantity"):
            raise ValueError(f"train.ft_std must be channel or quantity, got {self.ft_std!r}")
        if self.precision not in ("auto", "bf16", "fp32"):
            raise ValueError(f"train.precision must be auto, bf16 or fp32, got {self.precision!r}")
        if min(self.steps, self.batch_size, self.eval_every, self.rollout_envs) < 1 or self.k < 0:
            raise ValueError("train: steps, batch_size, eval_every, rollout_envs must be >= 1 and k >= 0")

    @classmethod
    def from_dict(cls, values: Mapping) -> TrainConfig:
        """Strict construction (unknown keys raise)."""
        return params_from_dict(cls, values, where="train")


class Trainer:
    """State of one run: model, optimizer, sampler RNG, metrics, best checkpoint."""

    def __init__(self, cfg: TrainConfig, dataset: pathlib.Path, train_entries: Sequence[Mapping]) -> None:
        self.cfg = cfg
        torch.set_num_threads(cfg.threads)
        torch.manual_seed(cfg.seed)
        self.keys = input_keys(cfg.modalities)
        self.data = ReplayData(dataset, "train", cfg.k, self.keys)
        self.valid = ReplayData(dataset, "valid", 0, self.keys)
        self.model = build_model({**cfg.model, "modalities": cfg.modalities})
        self.opt = torch.optim.AdamW(self.model.parameters(), lr=cfg.lr, weight_decay=0.0, fused=True)
        self.rng = np.random.default_rng([cfg.seed, 3])
        self.scaling = InputScaling()
        if cfg.normalize:  # statistics of the data this run trains on (never of validation or evaluation)
            samples = {k: self.data.samples(k) for k in self.keys if k in NORMALIZED_KEYS}
            self.scaling = self.scaling.fitted(samples, cfg.ft_std)
        self.bf16 = cfg.precision == "bf16" or (cfg.precision == "auto" and bf16_supported())
        self.entries = list(train_entries)
        self.step, self.metrics, self.best = 0, [], {"success": -1.0, "step": 0, "model": None}
        self.policy = TorchPolicy(self.model, self.scaling, self.keys, self.bf16)  # batched actions for rollouts
        self._runner: RolloutRunner | None = None

    # ------------------------------------------------------------------ one step
    def _autocast(self):
        return torch.autocast("cpu", dtype=torch.bfloat16, enabled=self.bf16)

    def train_step(self) -> float:
        """One AdamW step on a fresh batch; returns the L2 loss."""
        obs, actions = self.data.batch(self.rng, self.cfg.batch_size)
        self.model.train()
        with self._autocast():
            pred = self.model(self.scaling(obs, self.keys))
        loss = torch.nn.functional.mse_loss(pred.float(), torch.from_numpy(actions))
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        self.opt.step()
        self.step += 1
        return float(loss.detach())

    @torch.no_grad()
    def validation_loss(self) -> float | None:
        """Mean L2 over every canonical step of the validation demos."""
        if len(self.valid) == 0:
            return None
        self.model.eval()
        total, n = 0.0, 0
        for obs, actions in self.valid.ordered(256):
            with self._autocast():
                pred = self.model(self.scaling(obs, self.keys)).float()
            total += float(torch.nn.functional.mse_loss(pred, torch.from_numpy(actions), reduction="sum")) / 3
            n += len(actions)
        return total / n

    def rollout_success(self) -> tuple[float, list[dict]]:
        """Success rate over the fixed rollout episodes of the training variation set."""
        if self._runner is None:
            envs = min(self.cfg.rollout_envs, self.cfg.rollout_episodes)
            use_images = "vision" in self.model.cfg.uses
            self._runner = RolloutRunner(self.entries, envs, self.cfg.rollout_workers, use_images=use_images)
        varset = VariationSet.from_entries("train", self.entries)
        plan = plan_episodes(varset, self.cfg.rollout_seed, "train", self.cfg.rollout_episodes)
        results = self._runner.run(self.policy, plan)
        return float(np.mean([r["success"] for r in results])), results

    # ------------------------------------------------------------------ checkpoints
    def state(self) -> dict:
        """The resume checkpoint (explicit dict, no pickled objects beyond tensors and plain data)."""
        return {
            "model": self.model.state_dict(), "optimizer": self.opt.state_dict(), "step": self.step,
            "rng": {"numpy": self.rng.bit_generator.state, "torch": torch.get_rng_state()},
            "metrics": self.metrics, "best": self.best, "config": _plain(dataclasses.asdict(self.cfg)),
            "scaling": self.scaling.as_dict(), "model_config": _plain(dataclasses.asdict(self.model.cfg)),
            "provenance": provenance(seed=self.cfg.seed, rollout_seed=self.cfg.rollout_seed),
        }  # fmt: skip

    def load(self, state: dict) -> None:
        """Continue from a resume checkpoint."""
        self.model.load_state_dict(state["model"])
        self.opt.load_state_dict(state["optimizer"])
        self.step, self.metrics, self.best = state["step"], state["metrics"], state["best"]
        self.rng.bit_generator.state = state["rng"]["numpy"]
        torch.set_rng_state(state["rng"]["torch"])

    def close(self) -> None:
        """Stop the rollout workers."""
        if self._runner is not None:
            self._runner.close()


def _plain(value):
    return json.loads(json.dumps(value, default=list))


def _save(obj: dict, path: pathlib.Path) -> None:
    with atomic_path(path) as tmp:  # a kill never leaves a half-written checkpoint
        torch.save(obj, tmp)


def run(cfg: TrainConfig, dataset: pathlib.Path, train_entries: Sequence[Mapping], out_dir: pathlib.Path) -> dict:
    """Train, select, and write ``checkpoint.pt`` (best by rollout success) and ``metrics.jsonl``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    resume = out_dir / "resume.pt"
    trainer = Trainer(cfg, dataset, train_entries)
    fingerprint = resuming.fingerprint(cfg, dataset, train_entries)
    if (state := resuming.load(resume, fingerprint)) is not None:
        trainer.load(state)
        log.info("resumed at step %d from %s", trainer.step, resume)
    log.info("model %s: %d parameters, bf16=%s", cfg.model.get("type"), parameter_count(trainer.model), trainer.bf16)
    bar = tqdm(total=cfg.steps, initial=trainer.step, desc="train", unit="step", mininterval=10, disable=None)
    every = max(1, cfg.eval_every // CURVE_POINTS_PER_ROUND)
    try:
        losses, window, curve = [], [], []
        while trainer.step < cfg.steps:
            losses.append(trainer.train_step())
            window.append(losses[-1])
            bar.update(1)
            at_round = trainer.step % cfg.eval_every == 0 or trainer.step == cfg.steps
            if trainer.step % every == 0 or at_round:
                curve.append(
                    {"step": trainer.step, "loss": float(np.mean(window)), "valid_loss": trainer.validation_loss()}
                )
                window = []
            if at_round:
                _round(trainer, losses, curve)
                losses, curve = [], []
                _save({**trainer.state(), "fingerprint": fingerprint}, resume)
    finally:
        bar.close()
        trainer.close()
    final = trainer.state()
    final["model"] = trainer.best["model"]
    final["selected"] = {"step": trainer.best["step"], "success": trainer.best["success"]}
    final.pop("optimizer")
    final["best"] = {k: v for k, v in trainer.best.items() if k != "model"}
    final["dataset_sha256"] = fingerprint["dataset_sha256"]
    _save(seal(final), out_dir / "checkpoint.pt")
    with atomic_path(out_dir / "metrics.jsonl") as tmp:
        tmp.write_text("".join(json.dumps(m) + "\n" for m in trainer.metrics))
    resume.unlink(missing_ok=True)  # finished: a later rerun trains afresh
    return final["selected"]


def _round(trainer: Trainer, losses: list[float], curve: list[dict]) -> None:
    """A selection round: rollouts, and the round's metrics row (with its learning-curve points)."""
    success, results = trainer.rollout_success()
    failures = collections.Counter(r["failure"] for r in results if not r["success"])
    row = {"step": trainer.step, "loss": float(np.mean(losses)), "valid_loss": curve[-1]["valid_loss"],
           "rollout_success": success, "rollout_episodes": len(results),
           "rollout_failures": dict(sorted(failures.items())),
           "curve": curve}  # fmt: skip
    trainer.metrics.append(row)
    if success > trainer.best["success"]:  # strictly better: the earliest best wins ties
        trainer.best = {"success": success, "step": trainer.step, "model": copy.deepcopy(trainer.model.state_dict())}
    log.info("round %s", json.dumps(row))

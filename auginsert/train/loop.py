"""Behaviour cloning with rollout-based checkpoint selection (paper §V-A).

L2 loss between the tanh output and the recorded action, AdamW (fused; constant lr unless the
run's ``optimizer`` sets a schedule: :class:`auginsert.config.OptimizerConfig`), bf16
autocast where the device runs it natively (CUDA GPUs from Ampere on, CPUs with AMX/AVX512-bf16).
The model, its optimizer state and every batch live on ``device`` (:mod:`auginsert.utils.device`;
images travel as uint8 and are scaled there); the envs of the rollouts stay on the CPU and every
checkpoint holds CPU tensors. Every ``eval_every`` steps: validation loss on ``mask/valid`` and
``rollout_episodes`` rollouts on the *training* variation set with fixed seeds; the best checkpoint
by rollout success (earliest on ties) is kept. Without rollouts (``rollout_episodes: 0``) the last
round's weights are kept and nothing imports the simulator (``benchmarks/gpu_check.py``). Each
round's row of ``metrics.jsonl`` also holds its learning-curve points: every ``eval_every / 10`` steps the mean
training loss since the previous point and the validation loss. F/T and proprio inputs are
normalised by the training split's per-channel statistics (``normalize``), saved with the
checkpoint. A resume checkpoint (model, optimizer, RNG states, metrics so far, the run's
fingerprint) is written atomically at every round, so a killed run rerun with the same arguments
continues and ends with the same weights as an uninterrupted one; a rerun with another config,
dataset or training code discards it (:mod:`auginsert.train.resume`), and a finished run removes it.
"""

from __future__ import annotations

import collections
import contextlib
import copy
import dataclasses
import json
import logging
import pathlib
import time
from collections.abc import Mapping, Sequence

import numpy as np
import torch

from auginsert.config import TrainConfig
from auginsert.modalities import input_keys
from auginsert.models import InputScaling, build_model, model_config, parameter_count
from auginsert.models.policy import make_policy, seal
from auginsert.models.scaling import AUTHORS, NORMALIZED_KEYS
from auginsert.train import resume as resuming
from auginsert.train.data import ReplayData
from auginsert.utils import device as devices
from auginsert.utils.atomic import atomic_path
from auginsert.utils.plain import plain
from auginsert.utils.provenance import provenance

log = logging.getLogger(__name__)
CURVE_POINTS_PER_ROUND = 10  # learning-curve points (training loss of the window, validation loss) per round


class Trainer:
    """State of one run: model, optimizer, sampler RNG, metrics, best checkpoint."""

    def __init__(self, cfg: TrainConfig, dataset: pathlib.Path, train_entries: Sequence[Mapping]) -> None:
        self.cfg = cfg
        self.device = devices.resolve_device(cfg.device, "train.device")
        devices.configure_determinism(self.device)  # before the first CUDA kernel
        torch.set_num_threads(cfg.threads)
        torch.manual_seed(cfg.seed)
        self.keys = input_keys(cfg.modalities)
        entry = {**cfg.model, "modalities": cfg.modalities}
        # a chunking head trains on (B, horizon, 3) targets padded at most max_pad, from obs_horizon
        # observations per sample ((B * n, ...) per key): auginsert.models.head
        self.traits = model_config(entry).traits()
        self.dataset = dataset
        self.data, self.valid = self.replays("train", cfg.k), self.replays("valid", 0)
        # built on the CPU from the seed and then moved: the initial weights do not depend on the device
        self.model = build_model(entry).to(self.device)
        self.opt, self.schedule = _optimizer(self.model, cfg)
        self.ema = None  # a head with an EMA of its weights (traits.ema): rounds use and save it
        if self.traits.ema is not None:
            from diffusers.training_utils import EMAModel

            power, max_decay = self.traits.ema
            self.ema = EMAModel(self.model.parameters(), decay=max_decay, use_ema_warmup=True, inv_gamma=1.0,
                                power=power)  # fmt: skip
        self.rng = np.random.default_rng([cfg.seed, 3])
        self.scaling = AUTHORS if cfg.input_scaling == "authors" else InputScaling()
        if cfg.normalize:  # statistics of the data this run trains on (never of validation or evaluation)
            samples = {k: self.data.samples(k) for k in self.keys if k in NORMALIZED_KEYS}
            self.scaling = self.scaling.fitted(samples, cfg.ft_std)
        self.bf16 = devices.use_bf16(cfg.precision, self.device)
        self.entries = list(train_entries)
        self.step, self.metrics, self.best = 0, [], {"success": -1.0, "step": 0, "model": None}
        # batched actions for rollouts: envs on the CPU, the forward on the device
        self.policy = make_policy(self.model, self.scaling, self.keys, self.bf16, self.device)
        self._runner = None  # a RolloutRunner, made at the first round (it imports the simulator)

    # ------------------------------------------------------------------ one step
    def _autocast(self):
        return devices.autocast(self.device, self.bf16)

    def inputs(
        self, obs: dict[str, np.ndarray], actions: np.ndarray, is_pad: np.ndarray
    ) -> tuple[dict[str, torch.Tensor], torch.Tensor, torch.Tensor | None]:
        """A sampled batch (:class:`~auginsert.train.data.Batch`) as scaled model inputs, (B, 3) or
        (B, H, 3) float32 targets and the (B, H) pad mask on the device (None for a head without
        ``training_loss``, which reads no mask: nothing more crosses to the device per step)."""
        pad = devices.to_device(is_pad, self.device) if self.traits.chunked else None
        return self.scaling(obs, self.keys, self.device), devices.to_device(actions, self.device), pad

    def train_step(self) -> torch.Tensor:
        """One AdamW step on a fresh batch; returns the L2 loss, a 0-d tensor on the device.

        Nothing here waits for the device: reading the loss does (``float``), so the loop reads it
        only at learning-curve points and on a GPU the next batch is sampled while this one runs.
        """
        loss = self.optimize(*self.inputs(*self.data.batch(self.rng, self.cfg.batch_size)))
        self.step += 1
        return loss

    def optimize(
        self, obs: dict[str, torch.Tensor], targets: torch.Tensor, is_pad: torch.Tensor | None = None
    ) -> torch.Tensor:
        """One AdamW step (and lr-schedule step) on scaled inputs, (B, 3) targets and the pad mask
        already on the device (the step counter is :meth:`train_step`'s); returns the detached L2
        loss (a head's own ``training_loss`` where it has one, on (B, horizon, 3) targets)."""
        self.model.train()
        if self.traits.chunked:
            with self._autocast():
                loss = self.model.training_loss(obs, targets, is_pad=is_pad).float()
        else:
            with self._autocast():
                pred = self.model(obs)
            loss = torch.nn.functional.mse_loss(pred.float(), targets)
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        self.opt.step()
        if self.schedule is not None:
            self.schedule.step()
        if self.ema is not None:
            self.ema.step(self.model.parameters())
        return loss.detach()

    @contextlib.contextmanager
    def averaged(self):
        """The EMA weights in the model while the block runs (validation, rollouts, the selected
        copy), the trained weights back after it; nothing for a head without an EMA."""
        if self.ema is None:
            yield
            return
        params = list(self.model.parameters())
        self.ema.store(params)
        self.ema.copy_to(params)
        try:
            yield
        finally:
            self.ema.restore(params)

    def replays(self, split: str, k: int) -> ReplayData:
        """Copies 0..k of ``split``'s demos, read as this run's model reads them (its keys, chunks)."""
        shape = (self.traits.horizon, self.traits.max_pad, self.traits.obs_horizon)
        return ReplayData(self.dataset, split, k, self.keys, *shape)

    @torch.no_grad()
    def validation_loss(self, data: ReplayData | None = None, copy: int = 0) -> float | None:
        """Mean L2 over every step of copy ``copy`` (0: canonical) of the validation demos (``data``:
        another split's or k's ``ReplayData`` of the same shape; default the validation split's
        canonical copies)."""
        data = self.valid if data is None else data
        if len(data) == 0:
            return None
        self.model.eval()
        total, n = 0.0, 0
        for i, (obs, actions, is_pad) in enumerate(data.ordered(256, copy)):
            inputs, targets, pad = self.inputs(obs, actions, is_pad)
            if self.traits.chunked:  # its loss under noise fixed per batch
                generator = torch.Generator(self.device).manual_seed(i)
                with self._autocast():
                    total += float(self.model.training_loss(inputs, targets, generator, is_pad=pad)) * len(actions)
            else:
                with self._autocast():
                    pred = self.model(inputs).float()
                total += float(torch.nn.functional.mse_loss(pred, targets, reduction="sum")) / 3
            n += len(actions)
        return total / n

    def rollout_success(self) -> tuple[float | None, list[dict]]:
        """Success rate over the fixed rollout episodes of the training variation set (None without
        rollouts)."""
        if self.cfg.rollout_episodes == 0:
            return None, []
        from auginsert.rollout import RolloutRunner, plan_episodes  # the simulator, only for rollouts
        from auginsert.variations.base import VariationSet

        if self._runner is None:
            envs = min(self.cfg.rollout_envs, self.cfg.rollout_episodes)
            use_images = "vision" in self.model.cfg.uses
            self._runner = RolloutRunner(self.entries, envs, self.cfg.rollout_workers, use_images=use_images)
            log.info("rollouts: %s", self._runner.renderer())
        varset = VariationSet.from_entries("train", self.entries)
        plan = plan_episodes(varset, self.cfg.rollout_seed, "train", self.cfg.rollout_episodes)
        results = self._runner.run(self.policy, plan)
        return float(np.mean([r["success"] for r in results])), results

    # ------------------------------------------------------------------ checkpoints
    def state(self) -> dict:
        """The resume checkpoint (explicit dict, no pickled objects beyond tensors and plain data)."""
        cpu = devices.to_cpu  # a checkpoint written on a GPU loads on a CPU-only machine
        return {
            "model": cpu(self.model.state_dict()), "optimizer": cpu(self.opt.state_dict()), "step": self.step,
            "rng": {"numpy": self.rng.bit_generator.state, "torch": torch.get_rng_state()},
            "metrics": self.metrics, "best": cpu(self.best), "config": plain(dataclasses.asdict(self.cfg)),
            **({"ema": cpu(self.ema.state_dict())} if self.ema is not None else {}),
            **({"schedule": self.schedule.state_dict()} if self.schedule is not None else {}),
            "scaling": self.scaling.as_dict(), "model_config": plain(dataclasses.asdict(self.model.cfg)),
            "provenance": {**provenance(seed=self.cfg.seed, rollout_seed=self.cfg.rollout_seed),
                           **devices.record(self.device)},
        }  # fmt: skip

    def load(self, state: dict) -> None:
        """Continue from a resume checkpoint."""
        self.model.load_state_dict(state["model"])
        self.opt.load_state_dict(state["optimizer"])
        if self.ema is not None:
            self.ema.load_state_dict(state["ema"])
        if self.schedule is not None:
            self.schedule.load_state_dict(state["schedule"])
        self.step, self.metrics, self.best = state["step"], state["metrics"], state["best"]
        self.rng.bit_generator.state = state["rng"]["numpy"]
        torch.set_rng_state(state["rng"]["torch"])

    def close(self) -> None:
        """Stop the rollout workers."""
        if self._runner is not None:
            self._runner.close()


def _save(obj: dict, path: pathlib.Path) -> None:
    with atomic_path(path) as tmp:  # a kill never leaves a half-written checkpoint
        torch.save(obj, tmp)


def run(cfg: TrainConfig, dataset: pathlib.Path, train_entries: Sequence[Mapping], out_dir: pathlib.Path) -> dict:
    """Train, select, and write ``checkpoint.pt`` (best by rollout success) and ``metrics.jsonl``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    resume = out_dir / "resume.pt"
    trainer = Trainer(cfg, dataset, train_entries)
    fingerprint = resuming.fingerprint(cfg, dataset, train_entries, trainer.device)
    if (state := resuming.load(resume, fingerprint)) is not None:
        trainer.load(state)
        log.info("resumed at step %d from %s", trainer.step, resume)
    log.info("device %s (train.device: %s)", devices.describe(trainer.device), cfg.device)
    log.info("model %s: %d parameters, bf16=%s", cfg.model.get("type"), parameter_count(trainer.model), trainer.bf16)
    bar = _progress(cfg.steps, trainer.step)
    every = max(1, cfg.eval_every // CURVE_POINTS_PER_ROUND)
    clock = _Clock(cfg, trainer.step)
    try:
        losses, window, curve = [], [], []
        while trainer.step < cfg.steps and not _stopped(trainer):
            losses.append(trainer.train_step())
            window.append(losses[-1])
            bar.update(1)
            clock.tick(trainer.step, losses[-1])
            at_round = trainer.step % cfg.eval_every == 0 or trainer.step == cfg.steps
            if trainer.step % every == 0 or at_round:
                with clock.timed("validation"), trainer.averaged():
                    valid = trainer.validation_loss()
                curve.append({"step": trainer.step, "loss": _mean(window), "valid_loss": valid})
                window = []
            if at_round:
                with clock.timed("rollouts"), trainer.averaged():
                    _round(trainer, losses, curve)
                losses, curve = [], []
                _save({**trainer.state(), "fingerprint": fingerprint}, resume)
                clock.round_done(trainer.step)
        if _stopped(trainer) and trainer.step < cfg.steps:
            log.info("stopped at step %d of %d: the round of step %d succeeded in every rollout, and only a "
                     "strictly better round replaces the selected checkpoint (train.stop_when_perfect)",
                     trainer.step, cfg.steps, trainer.best["step"])  # fmt: skip
    finally:
        bar.close()
        trainer.close()
    final = trainer.state()
    final["model"] = devices.to_cpu(trainer.best["model"])
    final["selected"] = {"step": trainer.best["step"], "success": trainer.best["success"]}
    final.pop("optimizer")
    final.pop("schedule", None)
    final.pop("ema", None)  # the selected weights are already the EMA's
    final["best"] = {k: v for k, v in trainer.best.items() if k != "model"}
    final["dataset_sha256"] = fingerprint["dataset_sha256"]
    _save(seal(final), out_dir / "checkpoint.pt")
    with atomic_path(out_dir / "metrics.jsonl") as tmp:
        tmp.write_text("".join(json.dumps(m) + "\n" for m in trainer.metrics))
    resume.unlink(missing_ok=True)  # finished: a later rerun trains afresh
    return final["selected"]


def _optimizer(model: torch.nn.Module, cfg: TrainConfig) -> tuple[torch.optim.AdamW, object | None]:
    """AdamW (fused) of ``cfg.optimizer`` and its lr schedule: None for a constant lr without
    warm-up (the authors'), else diffusers' ``get_scheduler`` (the one Diffusion Policy's
    training uses) stepped once per gradient step over ``cfg.steps``."""
    o = cfg.optimizer
    opt = torch.optim.AdamW(model.parameters(), lr=o.lr if o.lr is not None else cfg.lr, betas=o.betas, eps=o.eps,
                            weight_decay=o.weight_decay, fused=True)  # fmt: skip
    if o.schedule == "constant" and o.warmup_steps == 0:
        return opt, None
    from diffusers.optimization import get_scheduler

    name = "cosine" if o.schedule == "cosine" else "constant_with_warmup"
    return opt, get_scheduler(name, opt, num_warmup_steps=o.warmup_steps, num_training_steps=cfg.steps)


def _stopped(trainer: Trainer) -> bool:
    """Whether ``stop_when_perfect`` ends the run: a selection round so far had every rollout succeed."""
    return trainer.cfg.stop_when_perfect and trainer.best["success"] == 1.0


class _Clock:
    """Wall time of the run's phases, logged: a progress line every ``PROGRESS_EVERY_S`` seconds
    (step, loss, samples/s, the job's ETA) and each round's split between gradient steps,
    validation and rollouts. Only the log reads it: nothing it measures reaches an output file."""

    PROGRESS_EVERY_S = 60.0

    def __init__(self, cfg: TrainConfig, step: int) -> None:
        self.cfg, self.start_step = cfg, step
        self.start = self.last_log = self.round_start = time.perf_counter()
        self.spent = collections.Counter()  # seconds of this round outside the gradient steps

    @contextlib.contextmanager
    def timed(self, phase: str):
        begin = time.perf_counter()
        try:
            yield
        finally:
            self.spent[phase] += time.perf_counter() - begin

    def tick(self, step: int, loss: torch.Tensor) -> None:
        now = time.perf_counter()
        if now - self.last_log < self.PROGRESS_EVERY_S:
            return
        self.last_log = now
        done = step - self.start_step
        rate = done / (now - self.start)  # steps per second so far, validation and rollouts included
        eta = _duration((self.cfg.steps - step) / rate)
        if self.cfg.stop_when_perfect:
            eta += " at most (a perfect selection round ends the run)"
        log.info("step %d / %d: loss %.5f, %.1f samples/s, ETA %s",
                 step, self.cfg.steps, float(loss), rate * self.cfg.batch_size, eta)  # fmt: skip

    def round_done(self, step: int) -> None:
        now = time.perf_counter()
        total = now - self.round_start
        other = sum(self.spent.values())
        log.info("round at step %d took %s: gradient steps %.0f s, validation %.0f s, rollouts %.0f s",
                 step, _duration(total), total - other, self.spent["validation"], self.spent["rollouts"])  # fmt: skip
        self.round_start, self.spent = now, collections.Counter()


def _duration(seconds: float) -> str:
    minutes, secs = divmod(int(round(seconds)), 60)
    return f"{minutes // 60}h{minutes % 60:02d}m" if minutes >= 60 else f"{minutes}m{secs:02d}s"


def _mean(losses: Sequence[torch.Tensor]) -> float:
    """Mean of per-step losses (each read as a Python float first, as the loop always has)."""
    return float(np.mean([float(loss) for loss in losses]))


class _NoBar:
    def update(self, n: int) -> None:
        pass

    def close(self) -> None:
        pass


def _progress(total: int, initial: int):
    """tqdm's progress bar (on a terminal), or none where tqdm is not installed (a bare GPU node)."""
    try:
        from tqdm import tqdm
    except ImportError:
        return _NoBar()
    return tqdm(total=total, initial=initial, desc="train", unit="step", mininterval=10, disable=None)


def _round(trainer: Trainer, losses: list[torch.Tensor], curve: list[dict]) -> None:
    """A selection round: rollouts, and the round's metrics row (with its learning-curve points)."""
    success, results = trainer.rollout_success()
    failures = collections.Counter(r["failure"] for r in results if not r["success"])
    row = {"step": trainer.step, "loss": _mean(losses), "valid_loss": curve[-1]["valid_loss"],
           "rollout_success": success, "rollout_episodes": len(results),
           "rollout_failures": dict(sorted(failures.items())),
           "curve": curve}  # fmt: skip
    trainer.metrics.append(row)
    # strictly better: the earliest best wins ties; without rollouts every round replaces the last
    if success is None or success > trainer.best["success"]:
        trainer.best = {"success": success, "step": trainer.step, "model": copy.deepcopy(trainer.model.state_dict())}
    log.info("round %s", json.dumps(row))

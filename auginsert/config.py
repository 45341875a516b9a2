"""Every stage's config: frozen dataclasses filled strictly from the resolved config slice of each rule.

The workflow resolves the ``scale`` preset before a rule sees its params (:mod:`auginsert.plan.params`),
so these hold plain values. ``from_dict`` rejects unknown keys and names the allowed ones;
``__post_init__`` checks ranges and says what is allowed, naming the config key. The closed choices
shared by stages (precision, device, F/T std mode) are defined once here; this module imports
neither torch nor MuJoCo.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any

from auginsert import modalities as modality_table
from auginsert.params import params_from_dict

PRECISIONS = ("auto", "bf16", "fp32")  # auto: bf16 autocast where the device runs it natively
DEVICES = ("auto", "cpu", "cuda")  # auto: CUDA when torch sees a GPU, else the CPU
FT_STD_MODES = ("channel", "quantity")  # how ``InputScaling.fitted`` gives F/T channels their stds
INPUT_SCALINGS = ("ours", "authors")  # the unit scaling before any statistics (auginsert.models.scaling)


def check_choice(value: str, choices: Sequence[str], key: str) -> None:
    """Raise ValueError unless ``value`` is one of ``choices`` (``key`` names the config field)."""
    if value not in choices:
        raise ValueError(f"{key} must be one of {', '.join(choices)}, got {value!r}")


def check_precision(precision: str, key: str) -> None:
    """Raise ValueError unless ``precision`` is one of :data:`PRECISIONS` (the bf16 choice itself is
    :func:`auginsert.utils.device.use_bf16`, on the resolved device)."""
    check_choice(precision, PRECISIONS, key)


SOURCES = ("keyboard", "scripted", "import")
LABELS = ("key", "eef_delta")


@dataclasses.dataclass(frozen=True)
class DemosConfig:
    """The demos stage.

    Attributes:
        source: ``keyboard`` (a person at the authors' keyboard, headless:
            ``auginsert.demos.operator``), ``scripted`` (the demonstrator acting on the simulator's
            truth) or ``import`` (an external file).
        seed: base seed of the demonstrations (authors: 20242025).
        n_train: training demonstrations (paper: 50).
        n_valid: validation demonstrations (paper: 7), split off with a seeded draw.
        import_path: robomimic-format HDF5 file when ``source`` is ``import``.
        labels: the action label written as ``actions`` (what training clones and augment
            replays): ``key``, the command sent (replays reproduce the demo exactly), or
            ``eef_delta``, the authors' measured peg motion / 3 mm (the command is kept as
            ``key_actions``). An imported file keeps its own ``actions``.
    """

    source: str
    seed: int
    n_train: int
    n_valid: int
    import_path: str | None = None
    labels: str = "key"

    def __post_init__(self) -> None:
        if self.source not in SOURCES:
            raise ValueError(f"demos.source must be one of {SOURCES}, got {self.source!r}")
        if self.labels not in LABELS:
            raise ValueError(f"demos.labels must be one of {LABELS}, got {self.labels!r}")
        if self.source == "import" and not self.import_path:
            raise ValueError("demos.import_path is required when demos.source is 'import'")
        if self.n_train < 1 or self.n_valid < 0:
            raise ValueError(f"demos.n_train must be >= 1 and n_valid >= 0, got {self.n_train}, {self.n_valid}")

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> DemosConfig:
        """Strict construction (unknown keys raise)."""
        return params_from_dict(cls, values, where="demos")


@dataclasses.dataclass(frozen=True)
class AugmentConfig:
    """The augment stage for one training set.

    Attributes:
        train_set: name of the training variation set (``variations.train_sets``).
        entries: its variation entries (resolved from the catalog, so a rule reruns when they change).
        copies: augmented replays stored per demo (T; paper: 12).
        seed: base seed of the replays (authors: 12345678).
        max_attempts: replay attempts allowed per demo for its T copies, canonical excluded.
        shards: number of parallel jobs the demos are split over.
    """

    train_set: str
    entries: tuple[Mapping, ...]
    copies: int
    seed: int
    max_attempts: int
    shards: int

    def __post_init__(self) -> None:
        if self.copies < 0:
            raise ValueError(f"augment.copies must be >= 0, got {self.copies}")
        if self.max_attempts < self.copies:
            raise ValueError(f"augment.max_attempts ({self.max_attempts}) must be >= copies ({self.copies})")
        if self.shards < 1:
            raise ValueError(f"augment.shards must be >= 1, got {self.shards}")

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> AugmentConfig:
        """Strict construction (unknown keys raise)."""
        return params_from_dict(cls, values, where="augment")


SCHEDULES = ("constant", "cosine")  # the learning rate after warm-up: held, or cosine decay to zero


@dataclasses.dataclass(frozen=True)
class OptimizerConfig:
    """AdamW and its learning-rate schedule for one training run (a head's ``optimizer`` entry).

    The defaults are the authors' BC-MLP setting (constant lr, betas (0.9, 0.999), no weight
    decay). Diffusion Policy's reference: betas (0.95, 0.999), weight_decay 1e-6, ``cosine`` after
    500 warm-up steps; ACT's: lr 1e-5 at batch 8, weight_decay 1e-4, constant.

    Attributes:
        lr: the peak learning rate; None: the run's ``lr`` (the scale's).
        betas: AdamW's (beta1, beta2).
        eps: AdamW's epsilon.
        weight_decay: AdamW's decoupled weight decay.
        schedule: ``constant`` or ``cosine`` (decay to zero at the run's last step, as
            ``diffusers.optimization.get_cosine_schedule_with_warmup``).
        warmup_steps: linear warm-up from zero over these first steps.
    """

    lr: float | None = None
    betas: tuple[float, float] = (0.9, 0.999)
    eps: float = 1e-8
    weight_decay: float = 0.0
    schedule: str = "constant"
    warmup_steps: int = 0

    def __post_init__(self) -> None:
        check_choice(self.schedule, SCHEDULES, "optimizer.schedule")
        if len(self.betas) != 2 or not all(0 <= b < 1 for b in self.betas):
            raise ValueError(f"optimizer.betas must be two numbers in [0, 1), got {list(self.betas)}")
        if (self.lr is not None and self.lr <= 0) or self.eps <= 0 or self.weight_decay < 0 or self.warmup_steps < 0:
            raise ValueError("optimizer: lr and eps must be > 0, weight_decay and warmup_steps >= 0")


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    """One training run (the resolved slice of a train rule).

    Attributes:
        modalities: modality setting (``auginsert.modalities.MODALITIES``).
        k: augmented copies per demo sampled besides the canonical replay.
        seed: training seed (weights, batches).
        steps: gradient steps (paper: 25,000).
        batch_size: samples per step (paper: 128).
        lr: AdamW learning rate (paper: 1e-4, constant, no weight decay).
        eval_every: steps between rollout rounds (paper: 1,250).
        rollout_episodes: rollouts per round (paper: 50); 0: none, the last round's weights are kept
            (a training without the simulator, e.g. ``benchmarks/gpu_check.py``).
        rollout_seed: seed of the rollout episodes, the same every round (authors: 20252025).
        rollout_envs: envs stepped in lockstep; rollout_workers: processes holding them.
        model: model entry ``{type: ..., fields}`` (modalities is set from ``modalities``).
        precision: ``auto`` (bf16 where the device runs it natively), ``bf16`` or ``fp32``.
        threads: torch intra-op threads.
        device: ``auto`` (CUDA when torch sees a GPU, else the CPU), ``cpu`` or ``cuda``
            (:func:`auginsert.utils.device.resolve_device`).
        normalize: normalise F/T and proprio by the training split's per-channel statistics
            (``auginsert.models.scaling``); False keeps the unit scaling only (an ablation).
        ft_std: ``channel`` (a std per F/T channel) or ``quantity`` (one std for all forces, one
            for all torques; ``InputScaling.fitted``).
        input_scaling: ``ours`` (F/T / failure limits clipped at +-2, eef positions from the
            insertion point, then ``normalize``) or ``authors`` (their robomimic scaling: forces /
            100 and torques / 2 clipped to +-1, raw world-frame proprio, no statistics; needs
            ``normalize: false``): :data:`auginsert.models.scaling.AUTHORS`.
        stop_when_perfect: end the run after the first selection round in which every rollout
            succeeds. Only a strictly better round replaces the selected checkpoint, so no later
            round could change it: the selected weights are those of the full-length run.
        optimizer: AdamW's settings and the lr schedule (:class:`OptimizerConfig`; default the
            authors': constant ``lr``, no weight decay).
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
    input_scaling: str = "ours"
    device: str = "auto"
    stop_when_perfect: bool = False
    optimizer: OptimizerConfig = OptimizerConfig()

    def __post_init__(self) -> None:
        modality_table.check(self.modalities, "train.modalities")
        check_choice(self.ft_std, FT_STD_MODES, "train.ft_std")
        check_choice(self.input_scaling, INPUT_SCALINGS, "train.input_scaling")
        if self.input_scaling == "authors" and self.normalize:
            raise ValueError("train.input_scaling: authors is the authors' whole input scaling (no dataset "
                             "statistics): set train.normalize: false with it")  # fmt: skip
        check_precision(self.precision, "train.precision")
        check_choice(self.device, DEVICES, "train.device")
        if min(self.steps, self.batch_size, self.eval_every, self.rollout_envs) < 1 or self.k < 0:
            raise ValueError("train: steps, batch_size, eval_every, rollout_envs must be >= 1 and k >= 0")
        if self.rollout_episodes < 0:
            raise ValueError(f"train.rollout_episodes must be >= 0, got {self.rollout_episodes}")

    @classmethod
    def from_dict(cls, values: Mapping) -> TrainConfig:
        """Strict construction (unknown keys raise)."""
        return params_from_dict(cls, values, where="train")


@dataclasses.dataclass(frozen=True)
class EvaluateConfig:
    """One evaluation job (the resolved slice of an evaluate rule).

    Attributes:
        condition: ``canonical``, a factor name or ``all_variations``.
        episodes: rollouts (paper: 50).
        seed: evaluation seed shared by every model (authors: 20262027).
        envs: envs stepped in lockstep (the policy's batch).
        workers: processes holding them (0: in this process).
        threads: torch intra-op threads.
        precision: ``auto`` (bf16 where the device runs it natively), ``bf16`` or ``fp32`` inference.
        device: ``auto`` (CUDA when torch sees a GPU, else the CPU), ``cpu`` or ``cuda``: where the
            policy's forward runs (the envs stay on the CPU).
        videos: episodes recorded as GIFs (0: none).
        video_every: keep every n-th step in a video.
    """

    condition: str
    episodes: int
    seed: int
    envs: int = 10
    workers: int = 0
    threads: int = 1
    precision: str = "auto"
    videos: int = 0
    video_every: int = 2
    device: str = "auto"

    def __post_init__(self) -> None:
        if min(self.episodes, self.envs, self.threads, self.video_every) < 1 or min(self.workers, self.videos) < 0:
            raise ValueError("evaluate: episodes, envs, threads, video_every must be >= 1; workers, videos >= 0")
        check_precision(self.precision, "evaluate.precision")
        check_choice(self.device, DEVICES, "evaluate.device")

    @classmethod
    def from_dict(cls, values: Mapping) -> EvaluateConfig:
        """Strict construction (unknown keys raise)."""
        return params_from_dict(cls, values, where="evaluate")

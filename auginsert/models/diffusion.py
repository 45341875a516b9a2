"""Diffusion Policy head (Chi et al., RSS 2023) on the visuotactile Perceiver-IO encoder.

The encoder (:class:`~auginsert.models.perceiver.PerceiverEncoder`, the BC policy's, same inputs,
normalisation and modality ablations) turns one observation into a feature vector; a conditional
1-D temporal U-Net, FiLM-conditioned on that feature and the diffusion step, predicts the noise
added to a chunk of ``horizon`` actions (B, H, 3) in [-1, 1]. The noise schedule and the sampler
are ``diffusers``' (``DDPMScheduler`` to train: ``train_timesteps`` steps, squared-cosine betas,
epsilon prediction, samples clipped to [-1, 1]; ``DDIMScheduler`` to act, ``inference_steps``
steps, eta 0). A rollout executes the first ``action_steps`` actions of each sampled chunk, then
samples the next one (:class:`auginsert.models.policy.ChunkPolicy`). GroupNorm throughout, no
BatchNorm; the trainer keeps an EMA of the weights (``ema_power``, capped at ``ema_max_decay``)
and selects, evaluates and saves the EMA weights.

Interface of a chunking head (what the trainer and the rollout policy call):

* ``horizon``: actions per training target (the trainer samples (B, horizon, 3) chunks, the
  steps past an episode's end repeating its last action);
* ``training_loss(obs, actions, generator=None, *, is_pad=None)``: a 0-d loss (noise and steps
  drawn from the global torch RNG, or from ``generator`` for a reproducible validation loss;
  ``is_pad`` (B, horizon) marks the chunk's steps past the replay's end);
* ``max_pad`` (optional): the trainer's sampler pads a chunk at most this many steps;
* ``sample(obs, noise)``: (B, horizon, 3) action chunks from initial noise (B, horizon, 3);
* ``action_steps``: how many of a chunk's actions a rollout executes before sampling again;
* ``obs_horizon`` (optional, default 1): observations per sample, n. With n > 1 the inputs hold
  each row's steps t - n + 1 .. t, batch-major ((B * n, ...) per key, oldest first), the encoder's
  features of the n steps are concatenated into the U-Net's condition, and a chunk starts at step
  t - n + 1: a rollout executes its actions from index n - 1 (Diffusion Policy's alignment).

Departures from the reference settings, for a 2-core CPU: U-Net widths ``down_dims`` (64, 128,
256) instead of (256, 512, 1024), step embedding 64 instead of 256. The field's default
observation horizon is 1; the workflow's config sets the reference's 2 (``train.heads``), which
raised selection success on three seeds although the F/T history already holds the last 32 steps
(docs/measurements/heads_keyboard/README.md).
"""

from __future__ import annotations

import copy
import dataclasses
import math

import torch
import torch.nn.functional as F  # noqa: N812
from torch import nn

from auginsert.models.head import HeadTraits
from auginsert.models.perceiver import EncoderConfig, PerceiverEncoder
from auginsert.models.registry import register_model


@dataclasses.dataclass(frozen=True)
class PerceiverDiffusionConfig(EncoderConfig):
    """The encoder's fields (as :class:`~auginsert.models.perceiver.PerceiverBCConfig`) and the head's.

    Attributes:
        horizon: actions per predicted chunk (reference: 16).
        action_steps: actions of a chunk executed before the next is sampled (reference: 8).
        down_dims: U-Net channel widths per level (the chunk is halved between levels).
        kernel_size: temporal convolution kernel.
        groups: GroupNorm groups.
        step_embed: diffusion-step embedding width.
        train_timesteps: DDPM noise steps in training (reference: 100).
        inference_steps: DDIM steps per sampled chunk (reference: 8 at 100 training steps).
        ema_power: EMA warm-up exponent, decay = 1 - (1 + step) ** -power (reference: 0.75).
        ema_max_decay: the EMA decay's cap (reference: 0.9999).
        max_pad: at most this many steps of a training chunk past its replay's end (the trainer's
            sampler leaves out the last ``horizon - 1 - max_pad`` steps of each demo); the reference
            pads at most ``n_action_steps - 1`` (here ``action_steps - 1``); None: every step is
            sampled, a chunk from the last step is all padding.
        timestep_spacing: the DDIM steps among the training steps, diffusers' ``leading`` (0, 12,
            ..., 84 for 8 of 100: the reference's diffusers 0.11 had only this) or ``trailing`` (99, 87,
            ..., 11: the first step is the pure-noise one, Lin et al. 2024) or ``linspace``.
        obs_horizon: observations per sample (reference ``n_obs_steps``: 2); a chunk then starts
            ``obs_horizon - 1`` steps in the past and ``action_steps + obs_horizon - 1 <= horizon``.
    """

    horizon: int = 16
    action_steps: int = 8
    down_dims: tuple[int, ...] = (64, 128, 256)
    kernel_size: int = 5
    groups: int = 8
    step_embed: int = 64
    train_timesteps: int = 100
    inference_steps: int = 8
    ema_power: float = 0.75
    ema_max_decay: float = 0.9999
    max_pad: int | None = None
    timestep_spacing: str = "leading"
    obs_horizon: int = 1

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 1 <= self.action_steps <= self.horizon:
            raise ValueError(f"action_steps ({self.action_steps}) must be in [1, horizon = {self.horizon}]")
        if self.obs_horizon < 1 or self.action_steps + self.obs_horizon - 1 > self.horizon:
            raise ValueError(
                f"obs_horizon ({self.obs_horizon}) must be >= 1 with action_steps + obs_horizon - 1 "
                f"<= horizon ({self.action_steps} + {self.obs_horizon} - 1 > {self.horizon})"
            )
        if self.horizon % 2 ** (len(self.down_dims) - 1):
            raise ValueError(f"horizon ({self.horizon}) must be divisible by 2 ** (levels - 1) of down_dims")
        if any(d % self.groups for d in self.down_dims):
            raise ValueError(f"down_dims {self.down_dims} must be divisible by groups ({self.groups})")
        if not 1 <= self.inference_steps <= self.train_timesteps:
            raise ValueError(f"inference_steps must be in [1, train_timesteps = {self.train_timesteps}]")
        if self.timestep_spacing not in ("leading", "trailing", "linspace"):
            raise ValueError(f"timestep_spacing must be leading, trailing or linspace, got {self.timestep_spacing!r}")
        if self.max_pad is not None and not 0 <= self.max_pad <= self.horizon - 1:
            raise ValueError(f"max_pad ({self.max_pad}) must be in [0, horizon - 1 = {self.horizon - 1}] or null")

    def traits(self) -> HeadTraits:
        """A chunking head with an observation horizon, padded chunks and an EMA of its weights."""
        return HeadTraits(chunked=True, horizon=self.horizon, max_pad=self.max_pad, obs_horizon=self.obs_horizon,
                          action_steps=self.action_steps, ema=(self.ema_power, self.ema_max_decay))  # fmt: skip


def step_embedding(steps: torch.Tensor, dim: int) -> torch.Tensor:
    """Sinusoidal embedding (B,) diffusion steps -> (B, dim)."""
    half = dim // 2
    freqs = torch.exp(-math.log(10000.0) * torch.arange(half, device=steps.device) / (half - 1))
    angles = steps.float()[:, None] * freqs[None]
    return torch.cat([angles.sin(), angles.cos()], dim=-1)


class ConvBlock(nn.Sequential):
    """Conv1d -> GroupNorm -> Mish, length-preserving."""

    def __init__(self, c_in: int, c_out: int, kernel: int, groups: int) -> None:
        super().__init__(nn.Conv1d(c_in, c_out, kernel, padding=kernel // 2), nn.GroupNorm(groups, c_out), nn.Mish())


class FiLMBlock(nn.Module):
    """Two conv blocks; between them the condition scales and shifts every channel (FiLM); residual."""

    def __init__(self, c_in: int, c_out: int, cond: int, kernel: int, groups: int) -> None:
        super().__init__()
        self.first, self.second = ConvBlock(c_in, c_out, kernel, groups), ConvBlock(c_out, c_out, kernel, groups)
        self.film = nn.Sequential(nn.Mish(), nn.Linear(cond, 2 * c_out))
        self.skip = nn.Conv1d(c_in, c_out, 1) if c_in != c_out else nn.Identity()

    def forward(self, x: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        """x (B, C_in, H), cond (B, cond) -> (B, C_out, H)."""
        scale, shift = self.film(cond).unsqueeze(-1).chunk(2, dim=1)
        return self.second(scale * self.first(x) + shift) + self.skip(x)


class TemporalUNet(nn.Module):
    """Noise prediction (B, H, 3) from a noisy chunk, its diffusion step and the observation feature."""

    def __init__(self, cond_dim: int, cfg: PerceiverDiffusionConfig) -> None:
        super().__init__()
        k, g, dims = cfg.kernel_size, cfg.groups, cfg.down_dims
        self.step_dim = cfg.step_embed
        self.step_mlp = nn.Sequential(
            nn.Linear(cfg.step_embed, 4 * cfg.step_embed), nn.Mish(), nn.Linear(4 * cfg.step_embed, cfg.step_embed)
        )
        cond = cfg.step_embed + cond_dim
        widths = [3, *dims]
        self.down = nn.ModuleList()
        for i, (c_in, c_out) in enumerate(zip(widths[:-1], widths[1:], strict=True)):
            last = i == len(dims) - 1
            self.down.append(nn.ModuleList([
                FiLMBlock(c_in, c_out, cond, k, g), FiLMBlock(c_out, c_out, cond, k, g),
                nn.Conv1d(c_out, c_out, 3, stride=2, padding=1) if not last else nn.Identity(),
            ]))  # fmt: skip
        self.mid = nn.ModuleList([FiLMBlock(dims[-1], dims[-1], cond, k, g) for _ in range(2)])
        self.up = nn.ModuleList()  # each joins the skip of its level and doubles the length back
        for c_out, c_in in zip(reversed(dims[:-1]), reversed(dims[1:]), strict=True):
            self.up.append(nn.ModuleList([
                FiLMBlock(2 * c_in, c_out, cond, k, g), FiLMBlock(c_out, c_out, cond, k, g),
                nn.ConvTranspose1d(c_out, c_out, 4, stride=2, padding=1),
            ]))  # fmt: skip
        self.final = nn.Sequential(ConvBlock(dims[0], dims[0], k, g), nn.Conv1d(dims[0], 3, 1))

    def forward(self, chunk: torch.Tensor, steps: torch.Tensor, feature: torch.Tensor) -> torch.Tensor:
        """chunk (B, H, 3), steps (B,), feature (B, F) -> (B, H, 3). The up path joins the skips of
        the deepest levels first; the top level's skip is not joined (as the reference U-Net)."""
        cond = torch.cat([self.step_mlp(step_embedding(steps, self.step_dim)), feature], dim=-1)
        x, skips = chunk.transpose(1, 2), []
        for first, second, down in self.down:
            x = second(first(x, cond), cond)
            skips.append(x)
            x = down(x)
        for block in self.mid:
            x = block(x, cond)
        for first, second, up in self.up:
            x = second(first(torch.cat([x, skips.pop()], dim=1), cond), cond)
            x = up(x)
        return self.final(x).transpose(1, 2)


class PerceiverDiffusion(nn.Module):
    """The encoder + the temporal U-Net, with diffusers' DDPM (training) and DDIM (sampling) schedulers."""

    def __init__(self, cfg: PerceiverDiffusionConfig) -> None:
        from diffusers import DDPMScheduler

        super().__init__()
        self.cfg = cfg
        self.horizon, self.action_steps, self.obs_horizon = cfg.horizon, cfg.action_steps, cfg.obs_horizon
        self.encoder = PerceiverEncoder(cfg)
        self.unet = TemporalUNet(self.encoder.feature_dim * cfg.obs_horizon, cfg)
        self.noise_scheduler = DDPMScheduler(**_schedule(cfg))
        self.sampler = _sampler(cfg)

    def with_spacing(self, timestep_spacing: str) -> PerceiverDiffusion:
        """This model (its weights shared) sampling with another DDIM ``timestep_spacing``: a
        sampling setting only, the training (DDPM over every step) knows no spacing."""
        other = copy.copy(self)  # a new module dict on the same submodules and parameters
        other.cfg = dataclasses.replace(self.cfg, timestep_spacing=timestep_spacing)
        other.sampler = _sampler(other.cfg)
        return other

    def training_loss(
        self, obs: dict[str, torch.Tensor], actions: torch.Tensor, generator: torch.Generator | None = None,
        *, is_pad: torch.Tensor | None = None,
    ) -> torch.Tensor:  # fmt: skip
        """Epsilon-prediction MSE of (B, horizon, 3) chunks noised at random steps (every step,
        padding too, as the reference: ``is_pad`` is not used; ``max_pad`` bounds it instead)."""
        b = actions.shape[0]
        noise = torch.randn(actions.shape, generator=generator, device=actions.device)
        steps = torch.randint(0, self.cfg.train_timesteps, (b,), generator=generator, device=actions.device)
        noisy = self.noise_scheduler.add_noise(actions, noise, steps)
        pred = self.unet(noisy, steps, self.condition(obs))
        return F.mse_loss(pred.float(), noise)

    def condition(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        """(B, obs_horizon * feature_dim): the encoder's features of each row's observation steps,
        oldest first (inputs (B * obs_horizon, ...) per key)."""
        feature = self.encoder.features(obs)
        return feature.reshape(-1, self.obs_horizon * feature.shape[-1])

    def sample(self, obs: dict[str, torch.Tensor], noise: torch.Tensor) -> torch.Tensor:
        """(B, horizon, 3) action chunks in [-1, 1], denoised from ``noise`` by DDIM (eta 0: no further noise)."""
        feature = self.condition(obs)
        x = noise
        for t in self.sampler.timesteps:
            steps = torch.full((x.shape[0],), int(t), device=x.device, dtype=torch.long)
            eps = self.unet(x, steps, feature).float()
            x = self.sampler.step(eps, t, x).prev_sample
        return x.clamp(-1.0, 1.0)

    def forward(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        """The current step's action of a chunk sampled from zero noise (the mode-seeking shortcut;
        rollouts use :class:`~auginsert.models.policy.ChunkPolicy` with seeded noise instead)."""
        b = next(iter(obs.values())).shape[0] // self.obs_horizon
        device = next(self.parameters()).device
        return self.sample(obs, torch.zeros(b, self.horizon, 3, device=device))[:, self.obs_horizon - 1]


def _schedule(cfg: PerceiverDiffusionConfig) -> dict:
    """The noise schedule both schedulers share (the reference's)."""
    return {"num_train_timesteps": cfg.train_timesteps, "beta_schedule": "squaredcos_cap_v2",
            "clip_sample": True, "clip_sample_range": 1.0, "prediction_type": "epsilon"}  # fmt: skip


def _sampler(cfg: PerceiverDiffusionConfig):
    """The DDIM sampler of ``cfg``, its ``inference_steps`` set."""
    from diffusers import DDIMScheduler

    sampler = DDIMScheduler(**_schedule(cfg), set_alpha_to_one=True, steps_offset=0,
                            timestep_spacing=cfg.timestep_spacing)  # fmt: skip
    sampler.set_timesteps(cfg.inference_steps)
    return sampler


@register_model("perceiver_diffusion", config=PerceiverDiffusionConfig)
def build_perceiver_diffusion(cfg: PerceiverDiffusionConfig) -> PerceiverDiffusion:
    """The registered builder."""
    return PerceiverDiffusion(cfg)

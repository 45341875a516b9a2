"""What the trainer and the rollout policy read of a policy head: its :class:`HeadTraits`, and for a
head that predicts action chunks the :class:`ChunkHead` methods.

Every head's config (a subclass of :class:`auginsert.models.perceiver.EncoderConfig`) answers
``traits()``; the encoder's default is a one-step head (BC-MLP: one (B, 3) action per forward, an
L2 loss on it, no EMA). A chunking head's config returns ``chunked=True`` with its chunk sizes, and
its module then has ``training_loss`` and ``sample``.
"""

from __future__ import annotations

import dataclasses
from typing import Protocol, runtime_checkable

import torch


@dataclasses.dataclass(frozen=True)
class HeadTraits:
    """A head's shape of training and execution.

    Attributes:
        chunked: it predicts (B, horizon, 3) chunks (:class:`ChunkHead`); else one (B, 3) action
            per forward, trained by L2.
        horizon: actions per training target.
        max_pad: at most this many steps of a training chunk past its replay's end (None: any).
        obs_horizon: observations per sample (the last n, oldest first).
        action_steps: actions of a chunk executed before the next is predicted.
        temporal_ensemble: predict at every step and average the chunks covering it (ACT).
        ensemble_window: average only the newest this many chunks (None: all).
        ema: (power, max_decay) of an EMA of the weights the trainer keeps and rounds use; None: none.
    """

    chunked: bool = False
    horizon: int = 1
    max_pad: int | None = None
    obs_horizon: int = 1
    action_steps: int = 1
    temporal_ensemble: bool = False
    ensemble_window: int | None = None
    ema: tuple[float, float] | None = None


@runtime_checkable
class ChunkHead(Protocol):
    """The methods of a chunking head's module, beside ``forward(obs) -> (B, 3)``."""

    def training_loss(self, obs: dict[str, torch.Tensor], chunks: torch.Tensor,
                      generator: torch.Generator | None = None, *,
                      is_pad: torch.Tensor | None = None) -> torch.Tensor:  # fmt: skip
        """The loss on (B, horizon, 3) target chunks (``is_pad`` marks steps past a replay's end)."""

    def sample(self, obs: dict[str, torch.Tensor], noise: torch.Tensor | None) -> torch.Tensor:
        """(B, horizon, 3) actions in [-1, 1]; ``noise`` (B, horizon, 3), where a head samples from noise,
        is where it starts (the rollout policy draws it per episode and step)."""


def traits_of(model: torch.nn.Module) -> HeadTraits:
    """A built model's traits: its config's (``model.cfg.traits()``); a module without one (any module
    mapping observations to (B, 3) actions) is a one-step head."""
    cfg = getattr(model, "cfg", None)
    return cfg.traits() if cfg is not None else HeadTraits()

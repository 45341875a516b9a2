"""Action-chunking head (ACT, Zhao et al., RSS 2023) on the visuotactile Perceiver-IO encoder.

A transformer decoder's ``horizon`` learned action queries cross-attend to a memory of the
encoder's latents (:meth:`~auginsert.models.perceiver.PerceiverEncoder.latent_tokens`, the BC
policy's encoder: same inputs, normalisation and modality ablations), a proprio token (when the
setting uses proprio) and, with ``cvae``, a style token; a linear layer reads each query out as
an action, so one forward gives a chunk (B, horizon, 3). Loss: L1 to the recorded chunk (the steps
past a replay's end repeat its last action; with ``mask_pad`` they are left out, as ACT's
``is_pad``), plus ``kl_weight`` x the KL of the CVAE. L1 fits each step's conditional median,
which ACT's targets (joint positions) make harmless; keyboard commands are per axis 0 on ~85 %
of the steps, so their median is 0 and an L1 head stops (docs/measurements/heads_keyboard/README.md):
``loss: l2`` fits the conditional mean instead, as BC-MLP's MSE. The CVAE's
encoder (training only) is a transformer encoder over [CLS, proprio, the chunk's actions] whose CLS
output gives the mean and log-variance of a ``latent``-d style variable; at inference the style is
its prior mean, zero, so sampling is deterministic.

Rollouts: with ``temporal_ensemble`` the policy queries a chunk at every step and executes the
average of every chunk's prediction for the current step, weighted ``exp(-ensemble_m * i)`` with
``i = 0`` the oldest (ACT's temporal ensembling); without it, ``action_steps`` actions of each
chunk, then the next (:class:`auginsert.models.policy.ChunkPolicy`).

Departures from the reference settings, for a 2-core CPU and this task: ``horizon`` 40 (ACT's
100 steps are 2 s at 50 Hz; 40 steps are 2 s at our 20 Hz), CVAE encoder layers 2 (ACT: 4), the
memory is the encoder's latents (ACT: ResNet feature maps), width the encoder's ``dim``.
Decoder layers 1 is the reference's in effect: its config declares 7 but its code returns only
the first decoder layer's output (tonyzhaozh/act issue 25; LeRobot's ACT sets
``n_decoder_layers: 1`` to match).
"""

from __future__ import annotations

import dataclasses

import torch
import torch.nn.functional as F  # noqa: N812
from torch import nn

from auginsert.models.head import HeadTraits
from auginsert.models.perceiver import EncoderConfig, PerceiverEncoder
from auginsert.models.registry import register_model

LOSSES = {"l1": F.l1_loss, "l2": F.mse_loss}  # ACT's reconstruction loss, and the conditional mean's


@dataclasses.dataclass(frozen=True)
class PerceiverACTConfig(EncoderConfig):
    """The encoder's fields (as :class:`~auginsert.models.perceiver.PerceiverBCConfig`) and the head's.

    Attributes:
        horizon: actions per chunk (ACT: 100 at 50 Hz; here 40 at 20 Hz, the same 2 s).
        action_steps: actions executed per chunk without ``temporal_ensemble``.
        decoder_layers: transformer decoder layers over the action queries.
        dropout: the decoder's (and CVAE encoder's) dropout (ACT: 0.1).
        cvae: train with the CVAE style variable (ACT: yes).
        latent: the style variable's width (ACT: 32).
        kl_weight: the KL term's weight (ACT: 10).
        cvae_layers: the CVAE encoder's transformer layers.
        temporal_ensemble: query every step and average the overlapping chunks (ACT: yes).
        ensemble_m: the ensembling weights' decay, ``exp(-m * i)``, ``i = 0`` the oldest (ACT: 0.01).
        ensemble_window: average only the newest this many chunks covering a step (None: every
            one, as ACT).
        mask_pad: leave a chunk's steps past its replay's end (``is_pad``) out of the L1 and out of
            the CVAE encoder's attention (its key-padding mask), as ACT does; False trains them as
            repeats of the last action.
        loss: the chunk's reconstruction loss, ``l1`` (ACT's: each step's conditional median) or
            ``l2`` (mean squared error: the conditional mean, as BC-MLP).
    """

    horizon: int = 40
    action_steps: int = 40
    decoder_layers: int = 1
    dropout: float = 0.1
    cvae: bool = True
    latent: int = 32
    kl_weight: float = 10.0
    cvae_layers: int = 2
    temporal_ensemble: bool = True
    ensemble_m: float = 0.01
    ensemble_window: int | None = None
    mask_pad: bool = False
    loss: str = "l1"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.loss not in LOSSES:
            raise ValueError(f"loss must be one of {sorted(LOSSES)}, got {self.loss!r}")
        if not 1 <= self.action_steps <= self.horizon:
            raise ValueError(f"action_steps ({self.action_steps}) must be in [1, horizon = {self.horizon}]")
        if self.ensemble_window is not None and self.ensemble_window < 1:
            raise ValueError(f"ensemble_window must be >= 1 or null, got {self.ensemble_window}")
        if min(self.decoder_layers, self.cvae_layers, self.latent) < 1 or not 0 <= self.dropout < 1:
            raise ValueError("decoder_layers, cvae_layers, latent must be >= 1 and dropout in [0, 1)")

    def traits(self) -> HeadTraits:
        """A chunking head, executed with temporal ensembling (or ``action_steps`` per chunk)."""
        return HeadTraits(chunked=True, horizon=self.horizon, action_steps=self.action_steps,
                          temporal_ensemble=self.temporal_ensemble, ensemble_window=self.ensemble_window)  # fmt: skip


def _layers(cfg: PerceiverACTConfig, decoder: bool, n: int) -> nn.Module:
    """torch's pre-LN transformer decoder (queries over a memory) or encoder, ``n`` layers."""
    args = (cfg.dim, cfg.heads, cfg.ff_mult * cfg.dim, cfg.dropout)
    if decoder:
        return nn.TransformerDecoder(nn.TransformerDecoderLayer(*args, batch_first=True, norm_first=True), n)
    layer = nn.TransformerEncoderLayer(*args, batch_first=True, norm_first=True)
    return nn.TransformerEncoder(layer, n, enable_nested_tensor=False)


class PerceiverACT(nn.Module):
    """The encoder + ACT's action-query decoder (and its CVAE encoder in training)."""

    def __init__(self, cfg: PerceiverACTConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.horizon, self.action_steps = cfg.horizon, cfg.action_steps
        self.temporal_ensemble, self.ensemble_m = cfg.temporal_ensemble, cfg.ensemble_m
        self.ensemble_window = cfg.ensemble_window
        d = cfg.dim
        self.encoder = PerceiverEncoder(cfg)
        if not self.encoder.tokens:
            raise ValueError(f"perceiver_act needs image or F/T tokens; modalities {cfg.modalities!r} has none")
        self.prop = nn.Linear(14, d) if "prop" in cfg.uses else None
        self.queries = nn.Parameter(nn.init.trunc_normal_(torch.empty(cfg.horizon, d), std=0.02))
        self.decoder = _layers(cfg, decoder=True, n=cfg.decoder_layers)
        self.readout = nn.Linear(d, 3)
        if cfg.cvae:
            self.cls = nn.Parameter(torch.zeros(1, 1, d))
            self.action_embed = nn.Linear(3, d)
            self.cvae_prop = nn.Linear(14, d) if "prop" in cfg.uses else None
            self.cvae_pos = nn.Parameter(nn.init.trunc_normal_(torch.empty(cfg.horizon + 2, d), std=0.02))
            self.cvae_encoder = _layers(cfg, decoder=False, n=cfg.cvae_layers)
            self.to_style = nn.Linear(d, 2 * cfg.latent)
            self.style_token = nn.Linear(cfg.latent, d)

    def memory(self, obs: dict[str, torch.Tensor], style: torch.Tensor | None) -> torch.Tensor:
        """(B, M, D): the encoder's latents, the proprio token, the style token."""
        parts = [self.encoder.latent_tokens(obs)]
        if self.prop is not None:
            parts.append(self.prop(obs["proprio"])[:, None])
        if style is not None:
            parts.append(self.style_token(style)[:, None])
        return torch.cat(parts, dim=1)

    def decode(self, memory: torch.Tensor) -> torch.Tensor:
        """(B, horizon, 3) actions from the memory."""
        queries = self.queries.expand(memory.shape[0], -1, -1)
        return self.readout(self.decoder(queries, memory))

    def style_posterior(
        self, obs: dict[str, torch.Tensor], actions: torch.Tensor, is_pad: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """(mean, log-variance) of the style variable given the recorded chunk (training only);
        ``is_pad`` (B, horizon): action tokens the encoder does not attend to."""
        b = actions.shape[0]
        tokens = [self.cls.expand(b, -1, -1)]
        if self.cvae_prop is not None:
            tokens.append(self.cvae_prop(obs["proprio"])[:, None])
        tokens.append(self.action_embed(actions))
        x = torch.cat(tokens, dim=1)
        mask = None
        if is_pad is not None:  # CLS and proprio are never padding
            mask = torch.cat([is_pad.new_zeros(b, x.shape[1] - is_pad.shape[1]), is_pad], dim=1)
        x = self.cvae_encoder(x + self.cvae_pos[: x.shape[1]], src_key_padding_mask=mask)
        return self.to_style(x[:, 0]).chunk(2, dim=-1)

    def training_loss(
        self, obs: dict[str, torch.Tensor], actions: torch.Tensor, generator: torch.Generator | None = None,
        *, is_pad: torch.Tensor | None = None,
    ) -> torch.Tensor:  # fmt: skip
        """L1 (``loss: l2``: squared error) of the predicted chunk (B, horizon, 3), plus
        ``kl_weight`` x KL(style posterior || N(0, I)).

        With ``mask_pad`` and ``is_pad`` (B, horizon), the padded steps' terms are zero (the mean
        still over every element, as ACT's ``(all_l1 * ~is_pad).mean()``) and the CVAE encoder
        does not attend to them."""
        mask = is_pad.bool() if self.cfg.mask_pad and is_pad is not None else None
        style, kl = None, actions.new_zeros(())
        if self.cfg.cvae:
            mean, log_var = self.style_posterior(obs, actions, mask)
            eps = torch.randn(mean.shape, generator=generator, device=mean.device)
            style = mean + (0.5 * log_var).exp() * eps
            kl = (-0.5 * (1 + log_var - mean.pow(2) - log_var.exp()).sum(-1)).mean()
        pred = self.decode(self.memory(obs, style))
        error = LOSSES[self.cfg.loss]
        if mask is None:
            recon = error(pred.float(), actions)
        else:
            recon = (error(pred.float(), actions, reduction="none") * ~mask[..., None]).mean()
        return recon + self.cfg.kl_weight * kl.float()

    def sample(self, obs: dict[str, torch.Tensor], noise: torch.Tensor | None = None) -> torch.Tensor:
        """(B, horizon, 3) chunks in [-1, 1]; the style at its prior mean (``noise`` is not used)."""
        b = next(iter(obs.values())).shape[0]
        style = None
        if self.cfg.cvae:
            style = torch.zeros(b, self.cfg.latent, device=self.queries.device, dtype=self.queries.dtype)
        return self.decode(self.memory(obs, style)).clamp(-1.0, 1.0)

    def forward(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        """The first action of the chunk (rollouts use :class:`~auginsert.models.policy.ChunkPolicy`)."""
        return self.sample(obs)[:, 0]


@register_model("perceiver_act", config=PerceiverACTConfig)
def build_perceiver_act(cfg: PerceiverACTConfig) -> PerceiverACT:
    """The registered builder."""
    return PerceiverACT(cfg)

"""The authors' visuotactile Perceiver-IO encoder + BC-MLP policy (paper §IV-A).

Image tokens: each 84x84 RGB wrist image is patched 14x14 by a conv into 36 tokens of 384-d
(left camera, then right), with one learned position table shared by both cameras (the authors
have no camera embedding; ``camera_embedding`` adds one). F/T tokens: each of the 32 history rows
through Linear(12 -> 384), plus a learned position table. 8 learned latents cross-attend to the
tokens (8 heads, pre-LN, GEGLU feed-forward), then 6 latent self-attention blocks (weight-tied:
one block applied 6 times, as the authors' code; ``tie_latent_blocks=False`` unties them). A
per-latent head gives a 288-d feature; proprioception goes through a 14 -> 32 -> 64 -> 128 -> 32 MLP;
the actor MLP [1024, 1024] maps their concatenation to 3 actions through tanh.

A removed modality is not computed at all: its tokens or features are never built.
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Mapping

import torch
import torch.nn.functional as F  # noqa: N812
from torch import nn
from torch.nn.attention import SDPBackend, sdpa_kernel

from auginsert.modalities import MODALITIES
from auginsert.models.head import HeadTraits
from auginsert.models.registry import register_model


def check_encoder(cfg) -> None:
    """The encoder fields' checks, shared by every head's config."""
    if cfg.modalities not in MODALITIES:
        raise ValueError(f"modalities must be one of {sorted(MODALITIES)}, got {cfg.modalities!r}")
    if cfg.dim % cfg.heads:
        raise ValueError(f"dim ({cfg.dim}) must be divisible by heads ({cfg.heads})")
    if cfg.image_size % cfg.patch:
        raise ValueError(f"image_size ({cfg.image_size}) must be a multiple of patch ({cfg.patch})")


@dataclasses.dataclass(frozen=True)
class EncoderConfig:
    """The encoder's fields (defaults: the authors'), shared by every head's config: a head's config
    subclasses it and adds its own fields after them.

    Attributes:
        modalities: a setting of :data:`auginsert.modalities.MODALITIES`.
        dim: token and latent width.
        latents: number of learned latents.
        heads: attention heads (dim / heads per head).
        latent_depth: latent self-attention blocks.
        tie_latent_blocks: apply one block ``latent_depth`` times (authors) instead of separate ones.
        patch: image patch size in pixels.
        image_size: square image side.
        ft_history: F/T rows per observation.
        ff_mult: GEGLU hidden width / dim (the first linear has 2 x this for value and gate).
        head_hidden: per-latent head widths (authors 96 -> 32) and then the feature MLP (640 -> 288).
        camera_embedding: add a learned per-camera embedding to image tokens (departs from the authors).
    """

    modalities: str = "full"
    dim: int = 384
    latents: int = 8
    heads: int = 8
    latent_depth: int = 6
    tie_latent_blocks: bool = True
    patch: int = 14
    image_size: int = 84
    ft_history: int = 32
    ff_mult: int = 4
    head_hidden: tuple[int, int, int, int] = (96, 32, 640, 288)
    camera_embedding: bool = False

    def __post_init__(self) -> None:
        check_encoder(self)

    @property
    def uses(self) -> tuple[str, ...]:
        """The modalities this configuration computes."""
        return MODALITIES[self.modalities]

    def traits(self) -> HeadTraits:
        """What the trainer and the rollout policy read of the head (:mod:`auginsert.models.head`):
        a one-step head here; a chunking head's config returns its chunk sizes."""
        return HeadTraits()


def encoder_fields(entry: Mapping) -> dict:
    """The encoder fields of a model entry (those of :class:`EncoderConfig`; ``type`` and a head's
    own fields left out): what every head shares with ``train.model``."""
    names = {f.name for f in dataclasses.fields(EncoderConfig)}
    return {k: v for k, v in entry.items() if k in names}


@dataclasses.dataclass(frozen=True)
class PerceiverBCConfig(EncoderConfig):
    """The authors' BC-MLP head: :class:`EncoderConfig`'s fields, then

    Attributes:
        actor_hidden: actor MLP widths.
    """

    actor_hidden: tuple[int, ...] = (1024, 1024)


class Attention(nn.Module):
    """Multi-head attention with torch's kernel; no q/k/v bias, output projection with bias.

    On CPU the kernel's math backend runs: with 8 queries over <= 104 keys it trains 1.2x faster
    than the flash backend torch picks by default (``benchmarks/train_speed.py``); on
    other devices torch chooses.
    """

    def __init__(self, dim: int, heads: int) -> None:
        super().__init__()
        self.heads = heads
        self.q = nn.Linear(dim, dim, bias=False)
        self.kv = nn.Linear(dim, 2 * dim, bias=False)
        self.out = nn.Linear(dim, dim)

    def forward(self, x: torch.Tensor, context: torch.Tensor) -> torch.Tensor:
        """x (B, Nq, D) attends to context (B, Nk, D)."""
        b, n, d = x.shape
        q = self.q(x).view(b, n, self.heads, -1).transpose(1, 2)
        k, v = self.kv(context).view(b, context.shape[1], 2, self.heads, -1).permute(2, 0, 3, 1, 4)
        with sdpa_kernel(SDPBackend.MATH) if x.device.type == "cpu" else contextlib.nullcontext():
            y = F.scaled_dot_product_attention(q, k, v)  # scale 1/sqrt(head dim), as the authors
        return self.out(y.transpose(1, 2).reshape(b, n, d))


class GEGLU(nn.Module):
    """Pre-LN feed-forward: Linear(d -> 2h), value * GELU(gate), Linear(h -> d)."""

    def __init__(self, dim: int, mult: int) -> None:
        super().__init__()
        self.norm = nn.LayerNorm(dim)
        self.up = nn.Linear(dim, 2 * mult * dim)
        self.down = nn.Linear(mult * dim, dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(B, N, D) -> (B, N, D), without the residual."""
        value, gate = self.up(self.norm(x)).chunk(2, dim=-1)
        return self.down(value * F.gelu(gate))


class Block(nn.Module):
    """Pre-LN attention + GEGLU with residuals; cross-attention when ``cross`` (own LN on context)."""

    def __init__(self, dim: int, heads: int, mult: int, cross: bool) -> None:
        super().__init__()
        self.norm = nn.LayerNorm(dim)
        self.context_norm = nn.LayerNorm(dim) if cross else None
        self.attn = Attention(dim, heads)
        self.ff = GEGLU(dim, mult)

    def forward(self, x: torch.Tensor, context: torch.Tensor | None = None) -> torch.Tensor:
        """(B, N, D) -> (B, N, D)."""
        h = self.norm(x)
        ctx = self.context_norm(context) if self.context_norm is not None else h
        x = x + self.attn(h, ctx)
        return x + self.ff(x)


class PerceiverEncoder(nn.Module):
    """The visuotactile encoder: observations -> (B, ``feature_dim``) features (proprio MLP output,
    then the latents' feature), shared by every policy head.

    ``cfg`` is any config with the encoder's fields (those of :class:`PerceiverBCConfig` but
    ``actor_hidden``). Its modules are built in the order the BC policy always built them, so a
    seed gives :class:`PerceiverBC` the same initial weights it had before heads shared this class.
    """

    def __init__(self, cfg) -> None:
        super().__init__()
        self.cfg = cfg
        d, uses = cfg.dim, cfg.uses
        n_patch = (cfg.image_size // cfg.patch) ** 2
        self.tokens = "vision" in uses or "touch" in uses
        if "vision" in uses:
            self.patch_embed = nn.Conv2d(3, d, kernel_size=cfg.patch, stride=cfg.patch)
            self.image_pos = nn.Parameter(nn.init.trunc_normal_(torch.empty(n_patch, d), std=1.0, a=-2.0, b=2.0))
            self.camera_emb = nn.Parameter(torch.zeros(2, 1, d)) if cfg.camera_embedding else None
        if "touch" in uses:
            self.ft_embed = nn.Linear(12, d)
            self.ft_pos = nn.Parameter(nn.init.trunc_normal_(torch.empty(cfg.ft_history, d), std=1.0, a=-2.0, b=2.0))
        feat = 0
        if self.tokens:
            self.latents = nn.Parameter(torch.randn(cfg.latents, d))
            self.cross = Block(d, cfg.heads, cfg.ff_mult, cross=True)
            n_blocks = 1 if cfg.tie_latent_blocks else cfg.latent_depth
            self.latent_blocks = nn.ModuleList(Block(d, cfg.heads, cfg.ff_mult, cross=False) for _ in range(n_blocks))
            h1, h2, h3, feat = cfg.head_hidden
            self.head_norm = nn.LayerNorm(d)
            self.per_latent = nn.Sequential(nn.Linear(d, h1), nn.LeakyReLU(0.2), nn.Linear(h1, h2))
            self.feature = nn.Sequential(
                nn.Linear(cfg.latents * h2, h3), nn.LeakyReLU(0.2), nn.Linear(h3, feat), nn.ReLU()
            )
        if "prop" in uses:
            self.prop = nn.Sequential(
                nn.Linear(14, 32), nn.ReLU(), nn.Linear(32, 64), nn.ReLU(), nn.Linear(64, 128), nn.ReLU(),
                nn.Linear(128, 32), nn.ReLU(),
            )  # fmt: skip
            feat += 32
        self.feature_dim = feat

    def embed_patches(self, image: torch.Tensor) -> torch.Tensor:
        """(B, 3, H, W) -> (B, (H/p)(W/p), D) patch tokens, row-major over patches.

        The ``patch_embed`` conv (kernel = stride = p) as one matrix product over the image cut into
        its non-overlapping patches: the same weights and result, 1.04x faster to train on CPU
        than the conv (``benchmarks/train_speed.py``).
        """
        b, c, h, w = image.shape
        p = self.cfg.patch
        patches = image.view(b, c, h // p, p, w // p, p).permute(0, 2, 4, 1, 3, 5).reshape(b, -1, c * p * p)
        return F.linear(patches, self.patch_embed.weight.flatten(1), self.patch_embed.bias)

    def encode_tokens(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        """(B, N, D) image and/or F/T tokens (inputs already scaled, see ``InputScaling``)."""
        parts = []
        if "vision" in self.cfg.uses:
            for i, key in enumerate(("left_wrist_rgb", "right_wrist_rgb")):
                tokens = self.embed_patches(obs[key]) + self.image_pos
                parts.append(tokens + self.camera_emb[i] if self.camera_emb is not None else tokens)
        if "touch" in self.cfg.uses:
            parts.append(self.ft_embed(obs["ft_history"]) + self.ft_pos)
        return torch.cat(parts, dim=1)

    def latent_tokens(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        """(B, latents, dim): the latents after cross-attending to the tokens and the latent blocks."""
        tokens = self.encode_tokens(obs)
        x = self.cross(self.latents.expand(tokens.shape[0], -1, -1), tokens)
        for i in range(self.cfg.latent_depth):
            x = self.latent_blocks[0 if self.cfg.tie_latent_blocks else i](x)
        return x

    def features(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        """obs: scaled tensors (images (B, 3, 84, 84) float, ft_history (B, 32, 12), proprio (B, 14))
        -> (B, feature_dim): [proprio features, latent features] of the modalities in use."""
        feats = []
        if self.tokens:
            x = self.per_latent(self.head_norm(self.latent_tokens(obs))).flatten(1)
            feats.append(self.feature(x))
        if "prop" in self.cfg.uses:
            feats.insert(0, self.prop(obs["proprio"]))
        return torch.cat(feats, dim=-1)


class PerceiverBC(PerceiverEncoder):
    """Policy: observations (see ``auginsert.models``) -> (B, 3) actions in [-1, 1]: the encoder's
    features through the actor MLP and tanh (paper §IV-A)."""

    def __init__(self, cfg: PerceiverBCConfig) -> None:
        super().__init__(cfg)
        layers, width = [], self.feature_dim
        for hidden in cfg.actor_hidden:
            layers += [nn.Linear(width, hidden), nn.ReLU()]
            width = hidden
        self.actor = nn.Sequential(*layers, nn.Linear(width, 3), nn.Tanh())

    def forward(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        """obs: scaled tensors (images (B, 3, 84, 84) float, ft_history (B, 32, 12), proprio (B, 14))."""
        return self.actor(self.features(obs))


def parameter_count(model: nn.Module) -> int:
    """Trainable parameters (a tied block counts once)."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad)


@register_model("perceiver_bc", config=PerceiverBCConfig)
def build_perceiver_bc(cfg: PerceiverBCConfig) -> PerceiverBC:
    """The registered builder."""
    return PerceiverBC(cfg)

"""A trained policy as a batched callable, and loading it from a checkpoint with clear errors.

A checkpoint carries ``digest``, the SHA-256 of everything else in it
(:func:`auginsert.utils.digest.content_sha256`), checked on load: flipped bytes that torch still
reads as a checkpoint are refused instead of evaluated. Checkpoints written before digests existed
load unverified, with a warning in the log.
"""

from __future__ import annotations

import logging
import pathlib
from collections.abc import Mapping

import numpy as np
import torch

from auginsert.models.registry import build_model
from auginsert.models.scaling import InputScaling
from auginsert.utils.digest import content_sha256

log = logging.getLogger(__name__)
CHECKPOINT_KEYS = ("model", "config", "model_config", "scaling", "provenance")


def bf16_supported() -> bool:
    """AMX or AVX512-bf16 on this CPU (bf16 autocast then runs ~1.7x faster, performance facts)."""
    try:
        flags = pathlib.Path("/proc/cpuinfo").read_text()
    except OSError:
        return False
    return "amx_bf16" in flags or "avx512_bf16" in flags


class TorchPolicy:
    """Batched observations (the env's keys, batch first) -> (B, 3) float32 actions.

    Args:
        model: the policy network.
        scaling: the input scaling it was trained with.
        keys: observation keys it reads (``input_keys(modalities)``).
        bf16: run under bf16 autocast.
    """

    def __init__(self, model: torch.nn.Module, scaling: InputScaling, keys: tuple[str, ...], bf16: bool) -> None:
        self.model, self.scaling, self.keys, self.bf16 = model, scaling, keys, bf16

    @torch.no_grad()
    def __call__(self, batch: Mapping[str, np.ndarray]) -> np.ndarray:
        was_training = self.model.training
        self.model.eval()
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=self.bf16):
            out = self.model(self.scaling(batch, self.keys)).float().numpy()
        self.model.train(was_training)
        return out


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


def load_policy(path: pathlib.Path, precision: str = "auto") -> tuple[TorchPolicy, dict]:
    """(policy, checkpoint dict) from a training checkpoint; the weights are its selected ones."""
    from auginsert.models import input_keys  # the package imports this module

    state = load_checkpoint(path)
    fields = {k: tuple(v) if isinstance(v, list) else v for k, v in state["model_config"].items()}
    model = build_model({"type": state["config"]["model"]["type"], **fields})
    try:
        model.load_state_dict(state["model"])
    except RuntimeError as err:
        raise ValueError(f"checkpoint {path}: weights do not fit its model_config: {err}") from err
    model.eval()
    bf16 = precision == "bf16" or (precision == "auto" and bf16_supported())
    keys = input_keys(fields["modalities"])
    try:
        scaling = InputScaling.from_dict(state["scaling"])
        scaling.require(keys)
    except (TypeError, ValueError) as err:
        raise ValueError(f"checkpoint {path}: input scaling is not usable: {err}") from err
    return TorchPolicy(model, scaling, keys, bf16), state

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

from auginsert.modalities import input_keys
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

    @torch.no_grad()
    def __call__(self, batch: Mapping[str, np.ndarray]) -> np.ndarray:
        was_training = self.model.training
        self.model.eval()
        with autocast(self.device, self.bf16):
            out = self.model(self.scaling(batch, self.keys, self.device)).float().cpu().numpy()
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
    return TorchPolicy(model, scaling, keys, bf16, device), state

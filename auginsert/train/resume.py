"""Resume checkpoints of a training run: used only by the run that wrote them, removed when it ends.

A resume checkpoint carries the run's fingerprint: its resolved config slice, training variation
entries, the device type it trains on (``auto`` resolves per machine; the same weights are promised
only on the same device type), the SHA-256 of the dataset file and of the code training depends on. A rerun whose
fingerprint differs (a new demos seed regenerated the dataset, an ``lr`` or ``steps`` edit, a code
change) discards it with a log line saying what differs and trains from step 0; so does a rerun
that finds it truncated or unreadable.
"""

from __future__ import annotations

import dataclasses
import logging
import pathlib
from collections.abc import Mapping, Sequence

import torch

from auginsert.utils.digest import code_sha256, file_sha256
from auginsert.utils.plain import plain

log = logging.getLogger(__name__)
# the code a training result depends on (aggregate and figures read results only)
TRAINING_CODE = ("demos", "augment", "env", "models", "rollout", "train", "utils", "variations")


def fingerprint(cfg: object, dataset: pathlib.Path, entries: Sequence[Mapping], device: torch.device) -> dict:
    """What makes two training runs the same run (``cfg`` is a ``TrainConfig``, ``device`` the one
    its ``device`` setting resolved to)."""
    return {
        "config": plain(dataclasses.asdict(cfg)),
        "entries": plain(list(entries)),
        "device": torch.device(device).type,
        "dataset_sha256": file_sha256(dataset),
        "code_sha256": code_sha256(TRAINING_CODE),
    }


def differences(stored: Mapping, expected: Mapping) -> list[str]:
    """Human-readable differences between two fingerprints (empty: the same run)."""
    out = []
    old_cfg, new_cfg = stored.get("config", {}), expected["config"]
    for key in sorted(set(old_cfg) | set(new_cfg)):
        if old_cfg.get(key) != new_cfg.get(key):
            out.append(f"train.{key} {old_cfg.get(key)!r} -> {new_cfg.get(key)!r}")
    if stored.get("entries") != expected["entries"]:
        out.append("training variation entries differ")
    if stored.get("device") != expected["device"]:
        out.append(f"device {stored.get('device')} -> {expected['device']}")
    for key, what in (("dataset_sha256", "dataset content"), ("code_sha256", "training code")):
        if stored.get(key) != expected[key]:
            out.append(f"{what} differs (sha256 {str(stored.get(key))[:12]} -> {expected[key][:12]})")
    return out


def load(path: pathlib.Path, expected: Mapping) -> dict | None:
    """The resume state at ``path`` if this run wrote it; otherwise None (the file is removed and
    the reason logged)."""
    if not path.exists():
        return None
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as err:  # truncated or foreign: torch raises several types
        return _discard(path, f"it cannot be read ({type(err).__name__}: {err})")
    if not isinstance(state, dict) or "fingerprint" not in state:
        return _discard(path, "it carries no run fingerprint (written by an older version)")
    changed = differences(state["fingerprint"], expected)
    if changed:
        return _discard(path, "it was written by another run: " + "; ".join(changed))
    return state


def _discard(path: pathlib.Path, reason: str) -> None:
    log.warning("resume checkpoint %s discarded, training starts at step 0: %s", path, reason)
    path.unlink(missing_ok=True)
    return None

"""Content digests: of a file, of the package code a result depends on, of a checkpoint's contents."""

from __future__ import annotations

import hashlib
import json
import pathlib
from collections.abc import Iterable

import numpy as np

PACKAGE = pathlib.Path(__file__).resolve().parents[1]
_CHUNK_BYTES = 1 << 22


def file_sha256(path: str | pathlib.Path) -> str:
    """Hex SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while chunk := f.read(_CHUNK_BYTES):
            h.update(chunk)
    return h.hexdigest()


def code_sha256(subpackages: Iterable[str]) -> str:
    """Hex SHA-256 over the sources of ``auginsert/<subpackage>/`` (and the top-level modules), path
    and bytes: the code version a result depends on (Snakemake cannot see package code change)."""
    h = hashlib.sha256()
    files = sorted(PACKAGE.glob("*.py"))
    for name in sorted(subpackages):
        files += sorted((PACKAGE / name).rglob("*.py"))
    for path in files:
        h.update(str(path.relative_to(PACKAGE)).encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def content_sha256(value: object) -> str:
    """Hex SHA-256 of nested dicts / lists / tensors / arrays / plain values, independent of how they
    were serialised (dict keys sorted; a tensor or array by dtype, shape and bytes)."""
    h = hashlib.sha256()
    _feed(h, value)
    return h.hexdigest()


def _feed(h, value: object) -> None:
    if isinstance(value, dict):
        h.update(b"{")
        for key in sorted(value, key=str):
            h.update(json.dumps(str(key)).encode() + b":")
            _feed(h, value[key])
        h.update(b"}")
    elif isinstance(value, list | tuple):
        h.update(b"[")
        for item in value:
            _feed(h, item)
            h.update(b",")
        h.update(b"]")
    elif hasattr(value, "detach") and hasattr(value, "cpu"):  # a torch tensor (torch is not imported here)
        import torch  # loaded already: the value is one of its tensors

        raw = value.detach().cpu().contiguous().reshape(-1).view(torch.uint8).numpy()
        h.update(f"{value.dtype}{tuple(value.shape)}".encode() + raw.tobytes())
    elif isinstance(value, np.ndarray):
        h.update(f"{value.dtype.str}{value.shape}".encode() + np.ascontiguousarray(value).tobytes())
    else:
        h.update(json.dumps(value, sort_keys=True, default=repr).encode())

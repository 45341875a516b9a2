"""Model registry: ``train.model.type`` selects a builder; its config dataclass lives beside it."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from torch import nn

from auginsert.params import params_from_dict

_MODELS: dict[str, tuple[type, Callable[[Any], nn.Module]]] = {}


def register_model(name: str, *, config: type) -> Callable:
    """Function decorator registering a builder ``cfg -> nn.Module`` under ``name``."""

    def decorate(builder: Callable) -> Callable:
        if name in _MODELS:
            raise ValueError(f"model type {name!r} is already registered")
        _MODELS[name] = (config, builder)
        return builder

    return decorate


def model_names() -> list[str]:
    """Registered model types."""
    return sorted(_MODELS)


def model_config(entry: Mapping) -> Any:
    """The config dataclass of ``{type: ..., **fields}`` (strict: unknown keys raise)."""
    if entry.get("type") not in _MODELS:
        raise KeyError(f"unknown model type {entry.get('type')!r}; known: {model_names()}")
    cls, _ = _MODELS[entry["type"]]
    return params_from_dict(cls, {k: v for k, v in entry.items() if k != "type"}, where=f"model {entry['type']!r}")


def build_model(entry: Mapping) -> nn.Module:
    """A model from its config entry."""
    cfg = model_config(entry)  # raises for an unknown type, naming the known ones
    return _MODELS[entry["type"]][1](cfg)

"""Strict filling of frozen config dataclasses from plain dicts (errors name the field)."""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping, Sequence
from typing import Any


def params_from_dict(cls: type, values: Mapping, where: str) -> Any:
    """Strictly fill dataclass ``cls`` from ``values``: unknown or missing keys raise, naming them.

    Lists become tuples (frozen params stay hashable); nested dataclass fields are filled too.
    """
    allowed = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - set(allowed))
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {unknown}; allowed: {sorted(allowed)}")
    hints = typing.get_type_hints(cls)
    kwargs = {key: _coerce(hints[key], value, f"{where}.{key}") for key, value in values.items()}
    try:
        return cls(**kwargs)
    except TypeError as err:
        required = [
            f
            for f, d in allowed.items()
            if d.default is dataclasses.MISSING and d.default_factory is dataclasses.MISSING
        ]
        missing = sorted(set(required) - set(values))
        raise ValueError(f"{where}: missing key(s) {missing}; required: {required}") from err


def _coerce(hint: Any, value: Any, where: str) -> Any:
    if dataclasses.is_dataclass(hint) and isinstance(value, Mapping):
        return params_from_dict(hint, value, where)
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in typing.get_args(hint) if a is not type(None)]
        return value if value is None else _coerce(options[0], value, where)
    if origin in (tuple, Sequence) and isinstance(value, list | tuple):
        return tuple(_coerce(typing.get_args(hint)[0], v, where) if typing.get_args(hint) else v for v in value)
    if origin is dict and isinstance(value, Mapping):
        return {k: _coerce(typing.get_args(hint)[1], v, where) for k, v in value.items()}
    if hint is float and isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    return value

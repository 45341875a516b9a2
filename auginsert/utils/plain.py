"""Plain JSON data from rules' params, dataclasses and recorded values: the one JSON normaliser."""

from __future__ import annotations

import json

import numpy as np


def json_default(value):
    """``json.dumps``'s ``default=``: NumPy arrays and scalars, tuples and (sorted) sets as JSON values.

    Raises:
        TypeError: anything else (a value that cannot be stored as JSON without losing it).
    """
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, tuple):
        return list(value)
    if isinstance(value, (set, frozenset)):  # sorted: a set's iteration order is not the same run to run
        return sorted(value)
    raise TypeError(f"cannot store {type(value).__name__} as JSON")


def plain(value, sort_keys: bool = False):
    """``value`` as plain JSON data (dicts, lists, str, numbers, bool, None).

    ``sort_keys=True`` gives the canonical form of a rule's params: they then do not change (and
    trigger reruns) when only the key order of the config file does.
    """
    return json.loads(json.dumps(value, sort_keys=sort_keys, default=json_default))

"""Task variations: the registry, the base class, strict params parsing and variation sets.

A **variation kind** is a class registered under a name with a frozen params dataclass (filled from
a config entry, no range in code), a pure ``sample(rng) -> values`` (JSON-ready dict) and an
``apply(env, values)`` that is the only place touching the simulator. ``kind`` says whether it
needs a model rebuild (``structural``: shape, body) or edits the compiled model / observations
(``runtime``). A config entry is ``{type: <kind name>, [name: <key>], <params>...}``.

A :class:`VariationSet` composes entries; ``apply`` first returns the env to the canonical task
(``env.clear_variations()``), then applies structural kinds, then runtime ones; the caller resets.
"""

from __future__ import annotations

import abc
import dataclasses
import zlib
from collections.abc import Callable, Mapping, Sequence
from typing import Any, ClassVar

import numpy as np

from auginsert.params import params_from_dict  # noqa: F401  (re-exported)

STRUCTURAL, RUNTIME = "structural", "runtime"
_REGISTRY: dict[str, type[Variation]] = {}


class Variation(abc.ABC):
    """Base of every variation kind (see module docstring)."""

    name: ClassVar[str]
    kind: ClassVar[str]
    tags: ClassVar[tuple[str, ...]]
    Params: ClassVar[type]

    def __init__(self, params: Any) -> None:
        self.params = params

    @abc.abstractmethod
    def sample(self, rng: np.random.Generator) -> dict:
        """Draw one instance; pure (no simulator), JSON-ready values."""

    @abc.abstractmethod
    def apply(self, env: Any, values: Mapping) -> None:
        """Impose ``values`` on ``env`` before its next reset."""

    @abc.abstractmethod
    def contains(self, values: Mapping) -> bool:
        """Whether ``values`` could have been drawn from this entry's params (bounds check)."""

    def disjoint_from(self, other: Variation) -> bool:
        """True when an instance of ``other`` is (almost surely) never an instance of ``self``; the
        catalog asks ``train.disjoint_from(eval)``, the per-episode check of evaluation. False
        when unknown (the safe answer: a factor declared disjoint then fails to load)."""
        return False

    def same_target(self, other: Variation) -> bool:
        """Whether ``other`` sets what ``self`` sets (the same kind; a generic setter narrows it)."""
        return type(self) is type(other)


def register(name: str, *, kind: str, tags: Sequence[str], params: type) -> Callable[[type], type]:
    """Class decorator: register a variation kind under ``name`` (duplicates are rejected)."""
    if kind not in (STRUCTURAL, RUNTIME):
        raise ValueError(f"kind must be {STRUCTURAL!r} or {RUNTIME!r}, got {kind!r}")

    def decorate(cls: type) -> type:
        if name in _REGISTRY:
            raise ValueError(f"variation kind {name!r} is already registered ({_REGISTRY[name].__qualname__})")
        cls.name, cls.kind, cls.tags, cls.Params = name, kind, tuple(tags), params
        _REGISTRY[name] = cls
        return cls

    return decorate


def get(name: str) -> type[Variation]:
    """The class registered as ``name``."""
    if name not in _REGISTRY:
        raise KeyError(f"unknown variation kind {name!r}; known kinds: {sorted(_REGISTRY)}")
    return _REGISTRY[name]


def names(tag: str | None = None) -> list[str]:
    """Registered kind names, optionally only those carrying ``tag``."""
    return sorted(n for n, cls in _REGISTRY.items() if tag is None or tag in cls.tags)


def build(entry: Mapping) -> Variation:
    """A ready variation from a config entry ``{type: ..., [name: ...], **params}``."""
    if "type" not in entry:
        raise ValueError(f"variation entry {dict(entry)} has no 'type'; known kinds: {sorted(_REGISTRY)}")
    fields = {k: v for k, v in entry.items() if k not in ("type", "name")}
    cls = get(entry["type"])
    return cls(params_from_dict(cls.Params, fields, where=f"variation {entry['type']!r}"))


def entry_key(entry: Mapping) -> str:
    """The key an entry's values are recorded under: its ``name`` or, by default, its ``type``."""
    return str(entry.get("name", entry.get("type")))


@dataclasses.dataclass(frozen=True)
class VariationSet:
    """Several variations applied together (a training set or an evaluation condition).

    Attributes:
        name: set name (e.g. ``base`` or ``grasp_pose``).
        members: (key, variation) pairs; keys are unique within the set.
    """

    name: str
    members: tuple[tuple[str, Variation], ...]

    @classmethod
    def from_entries(cls, name: str, entries: Sequence[Mapping]) -> VariationSet:
        """Build from config entries, rejecting duplicate keys."""
        members = [(entry_key(e), build(e)) for e in entries]
        keys = [k for k, _ in members]
        dupes = sorted({k for k in keys if keys.count(k) > 1})
        if dupes:
            raise ValueError(f"variation set {name!r}: duplicate entries {dupes}; give each a distinct 'name'")
        return cls(name, tuple(members))

    def sample(self, rng: np.random.Generator) -> dict[str, dict]:
        """Values for every member. One draw from ``rng`` seeds independent per-member streams, so
        adding a member to a set does not change what the others draw."""
        root = int(rng.integers(2**63))
        return {key: var.sample(np.random.default_rng([root, zlib.crc32(key.encode())])) for key, var in self.members}

    def apply(self, env: Any, values: Mapping[str, Mapping]) -> None:
        """Canonical env, then structural members, then runtime members (call ``env.reset`` next)."""
        missing = sorted({k for k, _ in self.members} - set(values))
        if missing:
            raise KeyError(f"variation set {self.name!r}: no values for {missing}")
        env.clear_variations()
        for stage in (STRUCTURAL, RUNTIME):
            for key, var in self.members:
                if var.kind == stage:
                    var.apply(env, values[key])

    def contains(self, values: Mapping[str, Mapping]) -> bool:
        """Whether every member's values lie within that member's params."""
        return all(key in values and var.contains(values[key]) for key, var in self.members)

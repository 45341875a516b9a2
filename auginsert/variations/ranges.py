"""Small checked value ranges and choice lists shared by the variation kinds."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def check_range(where: str, lo_hi: Sequence[float]) -> None:
    """Raise unless ``lo_hi`` is a (lo, hi) pair with lo <= hi."""
    if len(lo_hi) != 2 or not lo_hi[0] <= lo_hi[1]:
        raise ValueError(f"{where} must be [low, high] with low <= high, got {list(lo_hi)}")


def check_choices(where: str, choices: Sequence, known: Sequence | None = None) -> None:
    """Raise unless ``choices`` is non-empty and (if given) drawn from ``known``."""
    if not choices:
        raise ValueError(f"{where} must list at least one choice")
    if known is not None:
        bad = [c for c in choices if c not in known]
        if bad:
            raise ValueError(f"{where}: unknown choice(s) {bad}; known: {list(known)}")


def uniform(rng: np.random.Generator, lo_hi: Sequence[float], size: int | None = None) -> float | list[float]:
    """U[lo, hi] as JSON-ready float(s)."""
    value = rng.uniform(lo_hi[0], lo_hi[1], size=size)
    return value.tolist() if size is not None else float(value)


def within(value: float | Sequence[float], lo_hi: Sequence[float], tol: float = 1e-12) -> bool:
    """All of ``value`` inside [lo, hi]."""
    arr = np.asarray(value, dtype=float)
    return bool(np.all(arr >= lo_hi[0] - tol) and np.all(arr <= lo_hi[1] + tol))


def degenerate(lo_hi: Sequence[float]) -> bool:
    """A range of zero width (the factor is effectively off)."""
    return lo_hi[0] == lo_hi[1]


def misses(support: Sequence[float], draws: Sequence[float]) -> bool:
    """Whether a value drawn from U[``draws``] almost surely lies outside [``support``]: a point
    draw outside it, or a continuous draw overlapping it over zero width (a point or a touching
    end). Not symmetric: a point support misses a continuous draw, a point draw inside a
    continuous support does not."""
    if degenerate(draws):
        return not within(draws[0], support)
    return min(support[1], draws[1]) - max(support[0], draws[0]) <= 0.0

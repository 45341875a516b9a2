"""stats: the one place a margin comes from (findings.csv, the heads table, the benchmark's gaps).

Imports NumPy, pandas and SciPy only. docs/measurements/power/README.md measures what it assumes.
A model's estimates come from its rows of an aggregate success table (:func:`success_values`,
:func:`pct_change_values`); a gap's interval from :func:`difference` or ``SeedValues`` subtraction;
its reading from :func:`verdict`.

The unit. A quantity is measured once per training seed: a success rate, a % change, or a
difference of those between two conditions of one model or between two models. Every model meets
the same episodes of a condition (the evaluation seed fixes them), so what changes when the same
configuration is run again, on another CPU or with another seed, is the trained model: the seeds
are the independent units. A :class:`SeedValues` holds the per-seed values ``x_s`` and, for each,
``v_s``, the binomial variance of its episodes (:func:`binomial_variance`).

The interval. For S seeds, mean ``m``, between-seed variance ``s^2`` (ddof 1) and mean within-seed
variance ``v``, the two-sided 95 % interval is ``m +- q SE`` with

    SE^2 = max(s^2, v) / S,    q = t_{0.975, S - 1} (Student's t, S - 1 degrees of freedom; S >= 2),
    q = z_{0.975} = 1.96 and SE^2 = v_1 for S = 1 (the episodes the units: binomial only).

Why a t-interval over seeds. ``s^2`` is estimated from S values, so its quantile has S - 1 degrees
of freedom: with 2 seeds q = 12.7, not the normal 1.96 that "2 SE" used, and 2 seeds can hold
almost nothing. A bootstrap over seeds has S^S resamples (4 with 2 seeds, 46,656 with 6, but its
SE is biased low by sqrt((S - 1) / S) and it reads normal quantiles); a permutation over seeds of
two models has C(2S, S) orderings (6 with 2 seeds: no two-sided p below 1/3). Both are worse than
the t at the seed counts this workflow runs (2-10). The floor ``max(s^2, v)``: with few seeds ``s^2``
reads 0 whenever the seeds tie (20 / 20 twice), and each seed's value carries at least its
episodes' binomial noise as a sample of the condition; measured over the 144 cells of two runs,
the mean seed variance is the binomial one (power.md), so the floor rarely binds from 4 seeds up.

Pairing. A difference between two conditions of one model is taken seed by seed (the same
trained model on both). A difference between two models is also taken seed by seed, seed ids
matched, when both have the same seeds: each seed's two values are measured on the same episodes,
so a hard episode counts against both and cancels. Its floor is ``v_a + v_b`` (as if their episodes
were independent; the measured correlation of outcomes on shared episodes, power.md, says what
that leaves). Models with different seed sets are compared by Welch's t (Satterthwaite's degrees
of freedom), unpaired.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats as _scipy

LEVEL = 0.95
CANONICAL = "canonical"  # the condition a % change is measured from


def binomial_variance(successes, n):
    """Variance of a success rate over ``n`` episodes, the rate shrunk to (successes + 1) / (n + 2)
    (so that 0 / 20 and 20 / 20 are not exact)."""
    p = (successes + 1.0) / (n + 2.0)
    return p * (1.0 - p) / n


def quantile(n_seeds: int | float, level: float = LEVEL) -> float:
    """The interval's multiplier for ``n_seeds`` seeds (module docstring): Student's t with
    n_seeds - 1 degrees of freedom (a float df: Welch's), the normal one for a single seed."""
    if n_seeds <= 1:
        return float(_scipy.norm.ppf(0.5 + level / 2))
    return float(_scipy.t.ppf(0.5 + level / 2, n_seeds - 1))


@dataclass(frozen=True)
class Interval:
    """A mean over seeds with its 95 % half-width (``margin``): ``value +- margin``.

    Attributes:
        value: the mean (NaN when undefined, e.g. a % change with a collapsed seed).
        margin: the half-width, q SE (NaN likewise).
        se: the standard error.
        df: degrees of freedom of q (0 for a single seed: the normal quantile).
        n_seeds: seeds behind it.
    """

    value: float
    margin: float
    se: float
    df: float
    n_seeds: int

    @property
    def low(self) -> float:
        return self.value - self.margin

    @property
    def high(self) -> float:
        return self.value + self.margin

    def above(self, threshold: float = 0.0) -> bool:
        """Whether the whole interval lies above ``threshold`` (separated, ~95 %)."""
        return self.low > threshold

    def below(self, threshold: float = 0.0) -> bool:
        return self.high < threshold


@dataclass(frozen=True)
class SeedValues:
    """One value per seed and the binomial variance of each (module docstring).

    Attributes:
        values: per-seed values, indexed by seed.
        variances: each value's within-seed (episode) variance, same index.
        n_episodes: episodes behind all of it.
        collapsed: seeds whose value is undefined (canonical success 0 under a % change).
    """

    values: pd.Series
    variances: pd.Series
    n_episodes: int = 0
    collapsed: tuple[int, ...] = ()

    @property
    def seeds(self) -> tuple:
        return tuple(self.values.index)

    @property
    def value(self) -> float:
        return math.nan if self.collapsed else float(self.values.mean())

    def interval(self, level: float = LEVEL) -> Interval:
        """The t-interval over seeds, floored at the binomial variance (module docstring)."""
        n = len(self.values)
        if self.collapsed or n == 0:
            return Interval(math.nan, math.nan, math.nan, math.nan, n)
        se = math.sqrt(self.variance_of_mean())
        return Interval(float(self.values.mean()), quantile(n, level) * se, se, max(n - 1, 0), n)

    def variance_of_mean(self) -> float:
        """SE^2 of the mean over seeds: max(between-seed variance, mean binomial variance) / S."""
        n = len(self.values)
        between = float(self.values.var(ddof=1)) if n >= 2 else 0.0
        return max(between, float(self.variances.mean())) / n

    def __sub__(self, other: SeedValues) -> SeedValues:
        """Seed-by-seed difference over the seeds both have (see :func:`difference` for the rule)."""
        seeds = [s for s in self.values.index if s in set(other.values.index)]
        return SeedValues(
            self.values[seeds] - other.values[seeds],
            self.variances[seeds] + other.variances[seeds],
            self.n_episodes + other.n_episodes,
            tuple(sorted(set(self.collapsed) | set(other.collapsed))),
        )

    def shift(self, by: float) -> SeedValues:
        """The values less a constant (e.g. a threshold)."""
        return SeedValues(self.values - by, self.variances, self.n_episodes, self.collapsed)


def difference(a: SeedValues, b: SeedValues, level: float = LEVEL) -> Interval:
    """Interval of ``a - b``: paired seed by seed when both have the same seeds, else Welch's."""
    if set(a.seeds) == set(b.seeds):
        return (a - b).interval(level)
    if a.collapsed or b.collapsed:
        return Interval(math.nan, math.nan, math.nan, math.nan, min(len(a.values), len(b.values)))
    parts = [(side.variance_of_mean(), len(side.values)) for side in (a, b)]
    se2 = sum(p for p, _ in parts)
    denominator = sum(p**2 / (n - 1) for p, n in parts if n >= 2)
    df = se2**2 / denominator if denominator > 0 and all(n >= 2 for _, n in parts) else 0.0
    se = math.sqrt(se2)
    q = quantile(df + 1 if df > 0 else 1, level)
    return Interval(a.value - b.value, q * se, se, df, min(len(a.values), len(b.values)))


def mean_of(parts: Mapping[object, SeedValues]) -> SeedValues:
    """Per seed, the mean of several quantities measured on disjoint episodes (e.g. conditions):
    variance sum / count^2, over the seeds all of them have."""
    seeds = sorted(set.intersection(*(set(p.values.index) for p in parts.values())))
    values = pd.concat([p.values[seeds] for p in parts.values()], axis=1)
    variances = pd.concat([p.variances[seeds] for p in parts.values()], axis=1)
    count = len(parts)
    collapsed = tuple(sorted(set().union(*(p.collapsed for p in parts.values()))))
    return SeedValues(values.mean(axis=1), variances.sum(axis=1) / count**2,
                      sum(p.n_episodes for p in parts.values()), collapsed)  # fmt: skip


def rates(successes: pd.Series, n: pd.Series) -> SeedValues:
    """Per-seed success rates from per-seed counts (indexed by seed)."""
    return SeedValues(successes / n, binomial_variance(successes, n), int(n.sum()))


def pct_change(condition: SeedValues, canonical: SeedValues) -> SeedValues:
    """The paper's % success-rate change 100 (g - c) / c per seed, g and c from disjoint episodes of
    one model, its variance by the delta method: (100 / c)^2 (v_g + (g / c)^2 v_c). A seed with
    c = 0 is collapsed: the value is undefined (not dropped, which would judge the model on its
    other seeds)."""
    seeds = [s for s in condition.values.index if s in set(canonical.values.index)]
    g, c = condition.values[seeds], canonical.values[seeds]
    collapsed = tuple(int(s) for s in c.index[c == 0])
    safe = c.where(c != 0, np.nan)
    values = 100.0 * (g - safe) / safe
    variances = (100.0 / safe) ** 2 * (condition.variances[seeds] + (g / safe) ** 2 * canonical.variances[seeds])
    return SeedValues(values, variances, condition.n_episodes + canonical.n_episodes, collapsed)


def success_values(rows: pd.DataFrame, conditions) -> SeedValues:
    """Per seed of one model (``rows``: its rows of an aggregate ``success.csv``, with ``seed``,
    ``condition``, ``successes``, ``n_episodes``), success averaged over ``conditions``."""
    parts = {}
    for condition in conditions:
        picked = rows[rows["condition"] == condition].set_index("seed")
        parts[condition] = rates(picked["successes"].astype(float), picked["n_episodes"].astype(float))
    return parts[conditions[0]] if len(parts) == 1 else mean_of(parts)


def pct_change_values(rows: pd.DataFrame, conditions) -> SeedValues:
    """Per seed of one model, the % change from canonical of its success averaged over ``conditions``
    (the mean of their % changes, as the canonical is shared)."""
    return pct_change(success_values(rows, conditions), success_values(rows, [CANONICAL]))


def verdict(interval: Interval, up: str, down: str) -> str:
    """A gap's reading: ``up`` or ``down`` where its 95 % interval excludes 0, else ``within noise``
    (also where the margin is undefined)."""
    if not abs(interval.value) > interval.margin:
        return "within noise"
    return up if interval.value > 0 else down


def predict(
    effect: float,
    sd: float,
    within: float,
    n_seeds: int,
    episode_ratio: float = 1.0,
    test: str = "above",
    draws: int = 4000,
    rng: np.random.Generator | None = None,
    other_seeds: int | None = None,
) -> tuple[float, float]:
    """(median margin, probability the verdict holds) of a per-seed statistic at another design.

    The statistic was measured with per-seed standard deviation ``sd`` and mean binomial variance
    ``within`` at some number of episodes; at ``episode_ratio`` times as many episodes its seed
    variance is ``max(sd^2 - within, 0) + within / episode_ratio`` (the training part stays, the
    episodes' part shrinks). ``n_seeds`` normal draws of it, ``draws`` times, each judged as
    :meth:`SeedValues.interval` judges (floor ``within / episode_ratio``): ``test`` ``above`` (the
    interval above 0: a separated effect), ``not_below`` (not below 0: "comparable") or
    ``not_above`` (not above 0: "does not help"). A difference of two models with unequal seed
    counts (``other_seeds``, the second model's) is judged by :func:`difference`'s Welch interval,
    each model carrying half the variance.
    """
    rng = rng if rng is not None else np.random.default_rng(0)
    floor = within / episode_ratio
    variance = max(sd**2 - within, 0.0) + floor
    if other_seeds is None or other_seeds == n_seeds:
        x = rng.normal(effect, math.sqrt(variance), size=(draws, n_seeds))
        mean = x.mean(axis=1)
        between = x.var(axis=1, ddof=1) if n_seeds >= 2 else np.zeros(draws)
        margin = quantile(n_seeds) * np.sqrt(np.maximum(between, floor) / n_seeds)
    else:
        parts, mean = [], 0.0
        for n, sign in ((n_seeds, 1.0), (other_seeds, -1.0)):
            x = rng.normal(effect / 2 * sign, math.sqrt(variance / 2), size=(draws, n))
            between = x.var(axis=1, ddof=1) if n >= 2 else np.zeros(draws)
            parts.append((np.maximum(between, floor / 2) / n, n))
            mean = mean + sign * x.mean(axis=1)
        se2 = parts[0][0] + parts[1][0]
        df = se2**2 / sum(p**2 / (n - 1) for p, n in parts)
        margin = _scipy.t.ppf(0.5 + LEVEL / 2, df) * np.sqrt(se2)
    held = {"above": mean - margin > 0, "not_below": mean + margin >= 0, "not_above": mean - margin <= 0}[test]
    return float(np.median(margin)), float(held.mean())

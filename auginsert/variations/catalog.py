"""The ``variations:`` config section: factors with train/eval instances, training sets and the
derived evaluation conditions (canonical, each factor alone, all variations composed).

Member keys inside a set are ``<factor>/<entry key>``, so values recorded with an episode say
which factor produced them.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping

from auginsert.variations.base import VariationSet, build, entry_key

CANONICAL = "canonical"
ALL_VARIATIONS = "all_variations"


@dataclasses.dataclass(frozen=True)
class Factor:
    """One task-variation factor of paper Table I.

    Attributes:
        name: factor name (``grasp_pose``, ``scene_appearance``...).
        train: variation entries of its training instances.
        eval: variation entries of its evaluation instances.
        disjoint: whether training and evaluation instances must never coincide.
    """

    name: str
    train: tuple[Mapping, ...]
    eval: tuple[Mapping, ...]
    disjoint: bool

    def entries(self, split: str) -> list[dict]:
        """The ``train`` or ``eval`` entries, named ``<factor>/<key>``."""
        if split not in ("train", "eval"):
            raise ValueError(f"split must be 'train' or 'eval', got {split!r}")
        return [{**e, "name": f"{self.name}/{entry_key(e)}"} for e in getattr(self, split)]


@dataclasses.dataclass(frozen=True)
class Catalog:
    """Validated factors and training sets.

    Attributes:
        factors: factor name -> :class:`Factor`.
        train_sets: training-set name -> factor names whose training instances it composes.
    """

    factors: dict[str, Factor]
    train_sets: dict[str, tuple[str, ...]]

    def train_entries(self, name: str) -> list[dict]:
        """The variation entries of training set ``name``, factor by factor (none for ``none``)."""
        if name not in self.train_sets:
            raise KeyError(f"unknown training set {name!r}; configured: {sorted(self.train_sets)}")
        return [e for f in self.train_sets[name] for e in self.factors[f].entries("train")]

    def train_set(self, name: str) -> VariationSet:
        """The training variation set ``name`` (``none`` is the canonical task)."""
        return VariationSet.from_entries(name, self.train_entries(name))

    @property
    def eval_conditions(self) -> list[str]:
        """``canonical``, every factor, then ``all_variations``."""
        return [CANONICAL, *self.factors, ALL_VARIATIONS]

    def eval_entries(self, name: str) -> list[dict]:
        """The variation entries of held-out evaluation condition ``name`` (none for canonical)."""
        if name == CANONICAL:
            return []
        if name == ALL_VARIATIONS:
            return [e for f in self.factors.values() for e in f.entries("eval")]
        if name not in self.factors:
            raise KeyError(f"unknown evaluation condition {name!r}; configured: {self.eval_conditions}")
        return self.factors[name].entries("eval")

    def eval_condition(self, name: str) -> VariationSet:
        """The held-out evaluation condition ``name``."""
        return VariationSet.from_entries(name, self.eval_entries(name))

    def condition(self, name: str) -> Condition:
        """Evaluation condition ``name`` resolved for an evaluation job (:class:`Condition`)."""
        disjoint = {f.name: tuple(f.entries("train")) for f in self.factors.values() if f.disjoint}
        return Condition(name, tuple(self.eval_entries(name)), disjoint)


@dataclasses.dataclass(frozen=True)
class Condition:
    """One evaluation condition as an evaluation job uses it: resolved entries, no catalog.

    Attributes:
        name: ``canonical``, a factor name or ``all_variations``.
        entries: its evaluation variation entries, named ``<factor>/<key>`` (none for canonical).
        disjoint_train: factor -> its training entries, for every factor declared disjoint whose
            training instances no episode of the condition may draw.
    """

    name: str
    entries: tuple[Mapping, ...]
    disjoint_train: Mapping[str, tuple[Mapping, ...]]

    @classmethod
    def from_factors(cls, factors: Mapping[str, Mapping], name: str) -> Condition:
        """Resolve condition ``name`` from a ``variations.factors`` section holding (at least) the
        factors it draws from; the section was validated as a whole at ``snakemake -n``."""
        parsed = {n: Factor(n, tuple(s["train"]), tuple(s["eval"]), bool(s["disjoint"])) for n, s in factors.items()}
        return Catalog(parsed, {}).condition(name)

    def variation_set(self) -> VariationSet:
        """Its entries as a ready variation set."""
        return VariationSet.from_entries(self.name, list(self.entries))

    @functools.cached_property
    def _train_sets(self) -> dict[str, VariationSet]:
        return {f: VariationSet.from_entries(f"{f}:train", list(e)) for f, e in self.disjoint_train.items()}

    def check(self, values: Mapping[str, Mapping]) -> None:
        """Raise AssertionError if an episode's ``values`` could have come from a disjoint factor's
        training instances (only factors declared disjoint are checked: for the others training and
        evaluation share their range by design)."""
        for fname, train in self._train_sets.items():
            if not any(factor_of(k) == fname for k in values):
                continue
            if all(k in values for k, _ in train.members) and train.contains({k: values[k] for k, _ in train.members}):
                raise AssertionError(
                    f"evaluation condition {self.name!r}: factor {fname!r} drew a training instance {values}"
                )


def load_catalog(section: Mapping) -> Catalog:
    """Build and check the ``variations:`` section; every error names the factor and entry."""
    factors, built_by_factor = {}, {}
    for name, spec in section["factors"].items():
        if name in (CANONICAL, ALL_VARIATIONS):
            raise ValueError(f"variations.factors: {name!r} is reserved for a derived evaluation condition")
        if not spec["eval"]:
            raise ValueError(
                f"variations.factors.{name}.eval: no evaluation instance (the {name!r} condition would be the "
                "canonical task under another name); list at least one entry, or remove the factor"
            )
        factor = Factor(name, tuple(spec["train"]), tuple(spec["eval"]), bool(spec["disjoint"]))
        built = {}
        for split in ("train", "eval"):
            for i, entry in enumerate(factor.entries(split)):
                try:
                    built[split, entry["name"]] = build(entry)
                except (KeyError, ValueError, TypeError) as err:
                    raise ValueError(f"variations.factors.{name}.{split}[{i}]: {err}") from err
        if factor.disjoint and not _disjoint(built):
            raise ValueError(
                f"variations.factors.{name}: training and evaluation instances overlap, but the factor is "
                "declared disjoint (give them no shared choice or range, or set disjoint: false)"
            )
        factors[name], built_by_factor[name] = factor, built
    train_sets = {}
    for set_name, members in section["train_sets"].items():
        unknown = sorted(set(members) - set(factors))
        if unknown:
            raise ValueError(
                f"variations.train_sets.{set_name}: unknown factor(s) {unknown}; factors: {sorted(factors)}"
            )
        train_sets[set_name] = tuple(members)
        _check_foreign_training(set_name, members, factors, built_by_factor)
    return Catalog(factors, train_sets)


def _check_foreign_training(set_name: str, members, factors: Mapping[str, Factor], built: Mapping) -> None:
    """Raise if the training set trains on a disjoint factor's evaluation instances through another
    factor's entry that sets the same thing (the per-factor check cannot see that)."""
    for fname, factor in factors.items():
        if not factor.disjoint:
            continue
        evals = [(k, v) for (split, k), v in built[fname].items() if split == "eval"]
        for other in members:
            if other == fname:
                continue
            for (split, tkey), tvar in built[other].items():
                clash = [k for k, e in evals if split == "train" and tvar.same_target(e) and not tvar.disjoint_from(e)]
                if clash:
                    raise ValueError(
                        f"variations.train_sets.{set_name}: training entry {tkey!r} of factor {other!r} overlaps "
                        f"the evaluation instances {clash} of factor {fname!r}, which is declared disjoint"
                    )


def _disjoint(built: Mapping[tuple[str, str], object]) -> bool:
    """An instance is the tuple of its entries' values: disjoint if one entry pair (same key) is."""
    train = {key: var for (split, key), var in built.items() if split == "train"}
    evals = {key: var for (split, key), var in built.items() if split == "eval"}
    return any(key in evals and var.disjoint_from(evals[key]) for key, var in train.items())


def factor_of(member_key: str) -> str:
    """The factor that produced a recorded member key ``<factor>/<entry>``."""
    return member_key.split("/", 1)[0]

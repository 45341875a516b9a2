"""The ``experiments`` config section -> the training runs, evaluations and figures of the DAG.

An experiment is the cross product training sets x k x modalities x heads x seeds, evaluated under
its conditions. Each member is a :class:`Member` (the experiment's view: its declared training set
and ``k``, augmented copies per demo) backed by a :class:`Run` (what is trained). Runs are shared: every k = 0 member,
and every member of a training set without variations, is the canonical-data run
``Run("none", 0, modalities, seed)``, trained once whichever experiments use it.

Heads (``experiments.<name>.heads``, default: the type of ``train.model``) are model types. The
default head is ``train.model`` itself and its runs keep the folder ``{train_set}/k{k}/{modalities}/seed{seed}``;
any other head is an entry of ``train.heads`` and its runs live under ``heads/{head}/``.

A scale overrides an experiment's fields (``scales.<scale>.experiments.<name>``). A list of names
(``train_sets``, ``modalities``, ``heads``, ``conditions``) is best *narrowed*, ``{without: [...]}``:
the experiment's list less those entries, so a training set a user adds to the experiment is
trained at every scale. A plain list replaces the experiment's; where it leaves out names the
experiment lists, :func:`resolve` logs a warning naming the key (``snakemake -n`` shows it).
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Mapping, Sequence

from auginsert import modalities as modality_table
from auginsert.variations.catalog import Catalog

CANONICAL_SET = "none"
NAME_LISTS = ("train_sets", "modalities", "heads", "conditions")  # fields a scale may narrow with {without: [...]}

log = logging.getLogger(__name__)


@dataclasses.dataclass(frozen=True, order=True)
class Run:
    """One training run (a train_policy job): training set, k, modalities, seed and head (``""``:
    the default model, ``train.model``; else an entry of ``train.heads``)."""

    train_set: str
    k: int
    modalities: str
    seed: int
    head: str = ""

    @property
    def path(self) -> str:
        """Its folder below ``results/train`` and ``results/evaluate``."""
        model = f"{self.train_set}/k{self.k}/{self.modalities}/seed{self.seed}"
        return f"heads/{self.head}/{model}" if self.head else model


@dataclasses.dataclass(frozen=True)
class Member:
    """A model as an experiment reports it (``k``: augmented copies per demo; a member of training
    set ``base`` with k = 0 is trained as the canonical-data run ``none/k0``; ``head``: its model type)."""

    experiment: str
    train_set: str
    k: int
    modalities: str
    seed: int
    run: Run
    head: str

    def record(self, tables: Sequence, **override) -> dict:
        """The member as the aggregate stage reads it (:func:`member_record`), with its tables; ``override``
        replaces fields (the benchmark's label as ``head``, its own ``experiment``)."""
        fields = dict(experiment=self.experiment, train_set=self.train_set, k=self.k, modalities=self.modalities,
                      head=self.head, seed=self.seed, model=self.run.path)  # fmt: skip
        return member_record(**{**fields, **override}, tables=list(tables))


def member_record(experiment: str, train_set: str, k: int, modalities: str, head: str, seed: int, model: str,
                  tables: list) -> dict:  # fmt: skip
    """One aggregate member: a model (``model``: its folder, or ``policy:<name>`` for a benchmark
    policy) and its evaluation tables, as :func:`auginsert.aggregate.success_table` reads it."""
    return {"experiment": experiment, "train_set": train_set, "k": k, "modalities": modalities, "head": head,
            "seed": seed, "model": model, "tables": tables}  # fmt: skip


@dataclasses.dataclass(frozen=True)
class Experiment:
    """A resolved experiment: members, conditions and how it is drawn."""

    name: str
    title: str
    caption: str
    members: tuple[Member, ...]
    conditions: tuple[str, ...]
    plot: Mapping
    in_all: bool = True

    @property
    def runs(self) -> list[Run]:
        """Distinct training runs, sorted."""
        return sorted({m.run for m in self.members})


def resolve(section: Mapping, overrides: Mapping, catalog: Catalog, copies: int, seeds: Sequence[int],
            default_head: str = "perceiver_bc", heads: Sequence[str] = ()) -> dict:  # fmt: skip
    """Experiments by name, with the scale's ``overrides`` applied; errors name the field.

    ``default_head`` is the type of ``train.model``; ``heads`` the entries of ``train.heads``.
    """
    unknown = sorted(set(overrides) - set(section))
    if unknown:
        raise ValueError(
            f"scales.*.experiments: override(s) for unknown experiment(s) {unknown}; known: {sorted(section)}"
        )
    _check_seeds(seeds, "scales.*.train_seeds")
    out = {}
    defaults = {"heads": [default_head], "conditions": list(catalog.eval_conditions)}
    for name, spec in section.items():
        spec = _apply_override(name, spec, overrides.get(name, {}), defaults)
        where = f"experiments.{name}"
        seeds_of = _seeds_of(spec.get("seeds", seeds), f"scales.*.experiments.{name}.seeds")
        bad = sorted(set(spec["modalities"]) - set(modality_table.NAMES))
        if bad:
            raise ValueError(f"{where}.modalities: unknown setting(s) {bad}; known: {list(modality_table.NAMES)}")
        bad = sorted(set(spec["train_sets"]) - set(catalog.train_sets))
        if bad:
            raise ValueError(
                f"{where}.train_sets: unknown training set(s) {bad}; configured: {sorted(catalog.train_sets)}"
            )
        conditions = tuple(spec.get("conditions") or catalog.eval_conditions)
        bad = sorted(set(conditions) - set(catalog.eval_conditions))
        if bad:
            raise ValueError(f"{where}.conditions: unknown condition(s) {bad}; derived: {catalog.eval_conditions}")
        exp_heads = list(spec.get("heads") or [default_head])
        bad = sorted(set(exp_heads) - {default_head, *heads})
        if bad:
            raise ValueError(f"{where}.heads: {bad} is neither train.model's type ({default_head!r}) nor an entry "
                             f"of train.heads {sorted(heads)}")  # fmt: skip
        too_big = [k for k in spec["k"] if k > copies]
        if too_big:
            raise ValueError(f"{where}.k: {too_big} exceed the {copies} augmented copies stored per demo at this scale")
        members, named = [], set()
        for train_set in spec["train_sets"]:
            varied = bool(catalog.train_sets[train_set])
            for k in dict.fromkeys(spec["k"] if varied else [0]):
                for modalities in spec["modalities"]:
                    for head in exp_heads:
                        run_head = "" if head == default_head else head
                        named.add(f"{train_set}/k{k}/{modalities}")
                        for seed in seeds_of(train_set, k, modalities):
                            run = (Run(train_set, k, modalities, seed, run_head) if k > 0
                                   else Run(CANONICAL_SET, 0, modalities, seed, run_head))  # fmt: skip
                            members.append(Member(name, train_set, k, modalities, seed, run, head))
        by_member = spec.get("seeds") if isinstance(spec.get("seeds"), Mapping) else {}
        stray = sorted(set(by_member) - named - {"default"})
        if stray:
            raise ValueError(f"scales.*.experiments.{name}.seeds: {stray} name no member of the experiment; its "
                             f"members: {sorted(named)}")  # fmt: skip
        if any(m.run.train_set == CANONICAL_SET for m in members) and catalog.train_sets.get(CANONICAL_SET) != ():
            raise ValueError(f"{where}: k = 0 needs variations.train_sets.{CANONICAL_SET}: [] (the canonical data)")
        out[name] = Experiment(name, spec["title"], spec["caption"], tuple(members), conditions, dict(spec["plot"]),
                               bool(spec.get("in_all", True)))  # fmt: skip
    return out


def _apply_override(name: str, spec: Mapping, override: Mapping, defaults: Mapping) -> dict:
    """``spec`` with a scale's ``override`` of it: ``{without: [...]}`` narrows a list of names, any
    other value replaces the field (a warning names a replacing list that leaves names out)."""
    out = {**spec}
    for field, value in override.items():
        where = f"scales.*.experiments.{name}.{field}"
        listed = list(spec.get(field) or defaults.get(field, []))
        if isinstance(value, Mapping) and field != "seeds":  # {without: [...]}
            if field not in NAME_LISTS or set(value) != {"without"}:
                raise ValueError(f"{where}: {dict(value)} is not a list; only {list(NAME_LISTS)} may be "
                                 f"narrowed, as {{without: [names]}}")  # fmt: skip
            out[field] = [n for n in listed if n not in set(value["without"])]
            if not out[field]:
                raise ValueError(f"{where}: without {list(value['without'])} leaves none of experiments.{name}."
                                 f"{field} {listed}")  # fmt: skip
            continue
        dropped = [n for n in listed if n not in set(value)] if field in NAME_LISTS else []
        if dropped and field in spec:
            log.warning("%s replaces experiments.%s.%s and leaves out %s; write {without: [...]} to narrow "
                        "the experiment's list instead", where, name, field, dropped)  # fmt: skip
        out[field] = value
    return out


def _seeds_of(seeds: Sequence[int] | Mapping[str, Sequence[int]], where: str):
    """The seeds of each member: ``seeds`` a list (every member), or a mapping from a member's name
    ``{train_set}/k{k}/{modalities}`` (as the experiment declares it: ``base/k0/full`` for the
    augmentations' k = 0) to its seeds, with ``default`` for the members not named."""
    if not isinstance(seeds, Mapping):
        _check_seeds(seeds, where)
        return lambda train_set, k, modalities: list(seeds)
    for key, listed in seeds.items():
        _check_seeds(listed, f"{where}.{key}")
    if "default" not in seeds:
        raise ValueError(f"{where}: a mapping of member names to seeds needs a 'default' entry (the others' seeds)")
    return lambda train_set, k, modalities: list(seeds.get(f"{train_set}/k{k}/{modalities}", seeds["default"]))


def _check_seeds(seeds: Sequence[int], where: str) -> None:
    repeated = sorted({s for s in seeds if list(seeds).count(s) > 1})
    if repeated:
        raise ValueError(f"{where}: {list(seeds)} repeats seed(s) {repeated}; a seed is one training run")


def all_runs(experiments: Mapping[str, Experiment]) -> list[Run]:
    """Every distinct training run of the experiments."""
    return sorted({r for e in experiments.values() for r in e.runs})


def datasets(experiments: Mapping[str, Experiment]) -> list[str]:
    """Training sets whose augmented datasets the runs need (``none`` for canonical-only runs)."""
    return sorted({r.train_set for r in all_runs(experiments)})


def check_model(entry: Mapping, scale: str, where: str = "", optimizer: Mapping | None = None) -> None:
    """Raise, naming the field, unless ``entry`` (``train.model`` or a head of ``train.heads``, with
    the scale's fields) is a valid model config and ``optimizer`` (its ``optimizer`` fields) a valid
    :class:`auginsert.config.OptimizerConfig` (imports torch: the model configs live beside their modules)."""
    from auginsert.config import OptimizerConfig
    from auginsert.models import model_config
    from auginsert.params import params_from_dict

    try:
        model_config(entry)
        params_from_dict(OptimizerConfig, optimizer or {}, where="optimizer")
    except (KeyError, TypeError, ValueError) as err:
        raise ValueError(f"{where or f'train.model (with scales.{scale}.model)'}: {err}") from err

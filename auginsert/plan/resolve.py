"""The workflow's config read once: :func:`resolve` checks it across sections and returns a :class:`Plan`."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from auginsert import experiments, paths
from auginsert import modalities as modality_table
from auginsert.params import params_from_dict
from auginsert.plan import models
from auginsert.plan.scale import Scale
from auginsert.variations.catalog import Catalog, load_catalog

STAGES = ("demos", "augment", "train", "evaluate", "aggregate", "figures")  # the stage targets of the Snakefile


@dataclasses.dataclass(frozen=True)
class BenchmarkPolicy:
    """One entry of ``benchmark.policies``, with its defaults.

    Attributes:
        name: its key. factory: ``package.module:factory`` (``""`` for a command-served policy).
        kwargs: the factory's keyword arguments. modalities: the observation keys it gets.
        privileged: it also gets the simulator's state. command: a shell command serving it from its
            own process (``""``: none). train: ``{trainer, train_set, kwargs}`` of a policy the
            workflow trains first (None: nothing to train).
    """

    name: str
    factory: str = ""
    kwargs: Mapping[str, Any] = dataclasses.field(default_factory=dict)
    modalities: str = "full"
    privileged: bool = False
    command: str = ""
    train: Mapping[str, Any] | None = None

    def as_params(self) -> dict:
        """The policy as its evaluation job's params hold it (``command`` and ``train`` only where set,
        so a factory entry's params are those it always had)."""
        out = {"name": self.name, "factory": self.factory, "kwargs": dict(self.kwargs),
               "modalities": self.modalities, "privileged": self.privileged}  # fmt: skip
        if self.command:
            out["command"] = self.command
        if self.train is not None:
            out["train"] = dict(self.train)
        return out


@dataclasses.dataclass(frozen=True)
class Plan:
    """The resolved workflow of one config at its scale: what every rule, target and param reads.

    Attributes:
        config: the whole config (``config/config.yaml`` with ``--config`` overrides), validated.
        scale: the scale's name; sizes: its :class:`Scale`.
        catalog: the validated ``variations`` section.
        heads: the entries of ``train.heads`` (the policy heads besides ``train.model``).
        experiments: experiment name -> :class:`auginsert.experiments.Experiment`.
        in_all: the experiments of the ``all`` target and the stage targets (the others are their
            own targets only, e.g. ``snakemake --cores 2 policy_heads``).
        runs: every distinct training run; train_sets: the datasets they need.
        conditions: the evaluation conditions (canonical, each factor, all_variations).
        policies: the benchmark's policies by name.
    """

    config: Mapping[str, Any]
    scale: str
    sizes: Scale
    catalog: Catalog
    heads: tuple[str, ...]
    experiments: Mapping[str, experiments.Experiment]
    in_all: tuple[str, ...]
    runs: tuple[experiments.Run, ...]
    train_sets: tuple[str, ...]
    conditions: tuple[str, ...]
    policies: Mapping[str, BenchmarkPolicy]


def resolve(config: Mapping) -> Plan:
    """The :class:`Plan` of a validated config; a bad cross-section reference raises ValueError naming
    the config key (a variations section, model field, experiment, modality setting, head or
    benchmark entry), so ``snakemake -n`` fails on it, not the first job."""
    scale = config["scale"]
    sizes = params_from_dict(Scale, config["scales"][scale], where=f"scales.{scale}")
    catalog = load_catalog(config["variations"])
    heads = tuple(config["train"].get("heads", {}))
    unknown = sorted(set(sizes.heads) - set(heads))
    if unknown:
        raise ValueError(f"scales.{scale}.heads: {unknown} are not entries of train.heads {list(heads)}")
    # a model field typo (train.model, a head, or the scale's fields) fails here, not in the first training job
    model = models.model(config, sizes)
    experiments.check_model(model, scale, optimizer=models.optimizer(config, sizes))
    for head in heads:
        where = f"train.heads.{head} (with scales.{scale}.model's encoder fields and .heads)"
        experiments.check_model(
            models.head_model(config, sizes, head), scale, where, models.optimizer(config, sizes, head)
        )
    resolved = experiments.resolve(config["experiments"], sizes.experiments, catalog, sizes.copies,
                                   list(sizes.train_seeds), model["type"], heads)  # fmt: skip
    clash = sorted(set(resolved) & {"all", *STAGES})
    if clash:
        raise ValueError(f"experiments: {clash} is the name of a stage target; rename the experiment")
    if paths.BENCHMARK in resolved:
        raise ValueError(
            f"experiments: {paths.BENCHMARK!r} is the benchmark's name (benchmark:); rename the experiment"
        )
    return Plan(
        config=config, scale=scale, sizes=sizes, catalog=catalog, heads=heads, experiments=resolved,
        in_all=tuple(name for name, exp in resolved.items() if exp.in_all),
        runs=tuple(experiments.all_runs(resolved)), train_sets=tuple(experiments.datasets(resolved)),
        conditions=tuple(catalog.eval_conditions), policies=_policies(config["benchmark"], catalog, resolved),
    )  # fmt: skip


def _policies(section: Mapping, catalog: Catalog, resolved: Mapping) -> dict[str, BenchmarkPolicy]:
    """``benchmark.policies`` with defaults, checked: modality settings, trainers' sets, ``beside``."""
    out = {}
    for name, entry in section["policies"].items():
        where = f"benchmark.policies.{name}"
        if entry.get("command") and entry.get("train"):
            raise ValueError(f"{where}: a command-served policy cannot have train (the trainer's checkpoint goes "
                             "to a factory)")  # fmt: skip
        modalities = entry.get("modalities", "full")
        if modalities not in modality_table.NAMES:
            raise ValueError(f"{where}.modalities: unknown setting {modalities!r}; known: {list(modality_table.NAMES)}")
        train = None
        if entry.get("train"):
            t = entry["train"]
            if t["train_set"] not in catalog.train_sets:
                raise ValueError(f"{where}.train.train_set: {t['train_set']!r} is not a training set; known: "
                                 f"{list(catalog.train_sets)}")  # fmt: skip
            train = {"trainer": t["trainer"], "train_set": t["train_set"], "kwargs": dict(t.get("kwargs") or {})}
        out[name] = BenchmarkPolicy(name=name, factory=entry.get("factory", ""), kwargs=dict(entry.get("kwargs") or {}),
                                    modalities=modalities, privileged=bool(entry.get("privileged")),
                                    command=entry.get("command") or "", train=train)  # fmt: skip
    beside = section["beside"]["experiment"]
    if beside not in resolved:
        raise ValueError(f"benchmark.beside.experiment: {beside!r} is not an experiment; known: {sorted(resolved)}")
    return out

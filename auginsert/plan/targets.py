"""What each target of the Snakefile makes, and the wildcards' patterns (functions of a plan)."""

from __future__ import annotations

from auginsert import experiments, paths
from auginsert import modalities as modality_table
from auginsert.plan.resolve import STAGES, Plan


def wildcard_constraints(plan: Plan) -> dict[str, str]:
    """The regular expression of every wildcard."""
    return {
        "train_set": "|".join(plan.catalog.train_sets), "shard": r"\d+", "k": r"\d+", "seed": r"\d+",
        "modalities": modality_table.wildcard(), "condition": "|".join(plan.conditions),
        "experiment": "|".join(plan.experiments), "head": "|".join(plan.heads) or "(?!)",
        "policy": "|".join(plan.policies) or "(?!)",
    }  # fmt: skip


def shards(plan: Plan) -> list[int]:
    """Shard indices of an augment dataset."""
    return list(range(plan.sizes.shards))


def _named(plan: Plan, names: list[str] | None) -> dict:
    """The experiments ``names`` by name (default: those of ``all``)."""
    return {n: plan.experiments[n] for n in (plan.in_all if names is None else names)}


def learning_curves(plan: Plan, names: list[str] | None = None) -> list[str]:
    """The learning-curve figure of every training run of the experiments ``names`` (default: ``all``'s)."""
    return [paths.learning_curve(r) for r in experiments.all_runs(_named(plan, names))]


def figures(plan: Plan, names: list[str] | None = None) -> list[str]:
    """The figures of the experiments ``names`` (default: those of ``all``)."""
    return [f for name in _named(plan, names) for f in paths.figures(name)]


def experiment_target(plan: Plan, name: str) -> list[str]:
    """What ``snakemake <experiment>`` makes: its figure, tables and its runs' learning curves."""
    return [*figures(plan, [name]), paths.experiment_success(name), *learning_curves(plan, [name])]


def tables(plan: Plan, experiment: str) -> list[str]:
    """Every evaluation table of one experiment."""
    exp = plan.experiments[experiment]
    return sorted({paths.evaluation_table(m.run, c) for m in exp.members for c in exp.conditions})


def benchmark_target(plan: Plan) -> list[str]:
    """What ``snakemake benchmark`` makes: its tables and figure."""
    return [*paths.benchmark_aggregates(), *paths.figures(paths.BENCHMARK)]


def benchmark_record(plan: Plan, policy: str) -> list[str]:
    """The training record a benchmark policy's evaluation reads (its checkpoint), or none."""
    return [paths.benchmark_record(policy)] if plan.policies[policy].train is not None else []


def targets(plan: Plan) -> dict[str, list[str]]:
    """The files of each stage target (``snakemake demos``, ...), of ``all`` and of ``benchmark``."""
    included = _named(plan, None)
    bench = benchmark_target(plan) if plan.config["benchmark"]["in_all"] and plan.policies else []
    bench_tables = [t for p in plan.policies for t in paths.benchmark_tables(p, plan.conditions)] if bench else []
    stage = {
        "demos": [paths.DEMOS],
        "augment": [paths.dataset(s) for s in experiments.datasets(included)],
        "train": [paths.checkpoint(r) for r in experiments.all_runs(included)],
        "evaluate": sorted({t for name in plan.in_all for t in tables(plan, name)} | set(bench_tables)),
        "aggregate": [*paths.AGGREGATE, *[b for b in bench if b.startswith("results/aggregate/")]],
        "figures": [*figures(plan), *learning_curves(plan), *[b for b in bench if b.startswith("results/fig")]],
    }
    assert set(stage) == set(STAGES)
    every = [*paths.ENV_CHECKS, *paths.AGGREGATE, *figures(plan), *learning_curves(plan), *bench]
    return {**stage, "all": every, paths.BENCHMARK: benchmark_target(plan) if plan.policies else []}

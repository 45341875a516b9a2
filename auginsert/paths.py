"""Where the workflow writes each result: the one place rules, targets and params name output files.

Every path is relative to the workflow's directory. A training run's folder below ``results/train``
and ``results/evaluate`` is :attr:`auginsert.experiments.Run.path`
(``<train_set>/k<k>/<modalities>/seed<seed>``, ``heads/<head>/...`` for a head of ``train.heads``).
"""

from __future__ import annotations

from collections.abc import Iterable

from auginsert.experiments import Run

DEMOS = "results/demos/demos.hdf5"
AGGREGATE = ("results/aggregate/success.csv", "results/aggregate/summary.csv")
ENV_CHECKS = ("results/env/demonstrator.json", "results/env/gallery.png", "results/env/variations.png")
FIGURE_EXTS = ("png", "pdf")
BENCHMARK = "benchmark"  # the benchmark's folder below results/evaluate, aggregate and figures, and its target


def dataset(train_set: str) -> str:
    """The augmented training set (every demo and its replays)."""
    return f"results/augment/{train_set}/dataset.hdf5"


def checkpoint(run: Run) -> str:
    """A training run's selected weights."""
    return f"results/train/{run.path}/checkpoint.pt"


def evaluation_table(run: Run, condition: str) -> str:
    """The evaluation table of one training run under one condition."""
    return f"results/evaluate/{run.path}/{condition}.csv"


def learning_curve(run: Run) -> str:
    """A training run's learning-curve figure."""
    return f"results/figures/learning_curves/{run.path}.png"


def figures(name: str) -> list[str]:
    """An experiment's (or the benchmark's) figure, one file per format."""
    return [f"results/figures/{name}.{ext}" for ext in FIGURE_EXTS]


def experiment_success(name: str) -> str:
    """An experiment's own success table."""
    return f"results/aggregate/{name}/success.csv"


def benchmark_tables(policy: str, conditions: Iterable[str]) -> list[str]:
    """The evaluation tables of one benchmark policy, one per condition."""
    return [f"results/evaluate/{BENCHMARK}/{policy}/{c}.csv" for c in conditions]


def benchmark_aggregates() -> list[str]:
    """The benchmark's success, summary and gaps tables."""
    return [f"results/aggregate/{BENCHMARK}/{name}.csv" for name in ("success", "summary", "gaps")]


def benchmark_record(policy: str) -> str:
    """The training record (its checkpoint) of a benchmark policy with a trainer."""
    return f"results/train/{BENCHMARK}/{policy}/trained.json"

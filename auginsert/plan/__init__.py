"""plan: the workflow's one reading of its config.

``workflow/rules/common.smk`` calls :func:`resolve` once on the validated config (a bad cross-section
reference fails ``snakemake -n``, naming the key) and asks the :class:`Plan` it returns, one module
per job: :mod:`~auginsert.plan.params` (each rule's params, from a plan and a job's wildcards),
:mod:`~auginsert.plan.targets` (each target's files, the wildcards' patterns),
:mod:`~auginsert.plan.resources` (a job's scheduler resources) and :mod:`~auginsert.plan.models`
(each model's fields at the scale). Output paths are :mod:`auginsert.paths`. Benchmarks and
scripts build their runs from the same functions.
"""

from auginsert.plan.resolve import STAGES, BenchmarkPolicy, Plan, Scale, resolve

__all__ = ["STAGES", "BenchmarkPolicy", "Plan", "Scale", "resolve"]

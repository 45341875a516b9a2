"""Each rule's params: pure functions of a :class:`~auginsert.plan.Plan` and a job's wildcards.

A param is plain JSON data with sorted keys (:func:`auginsert.utils.plain.plain`), so a rule's
params, and with them its rerun trigger, change only when a value it uses does. A stage config
(:mod:`auginsert.config`) is filled from its section by :func:`stage_fields`: each field of its
dataclass from the section's key of the same name, or the scale's or the job's where the tables
below say so. A field added later reaches the params only where its value differs from the
dataclass default, so adding one (a schema entry and a dataclass field, nothing else) reruns no
finished job.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

from auginsert import config as stage_config
from auginsert import modalities as modality_table
from auginsert import paths
from auginsert.experiments import member_record
from auginsert.plan import models
from auginsert.plan.resolve import Plan
from auginsert.utils.plain import plain

# Fields every finished run's params hold, whatever their value (the params before fields became
# default-omitted): keeping them keeps those runs' rerun triggers. Any other field: only where set.
ALWAYS = {
    stage_config.DemosConfig: {"source", "seed", "import_path", "labels", "n_train", "n_valid"},
    stage_config.TrainConfig: {
        "modalities",
        "k",
        "seed",
        "steps",
        "batch_size",
        "lr",
        "eval_every",
        "rollout_episodes",
        "rollout_seed",
        "rollout_envs",
        "rollout_workers",
        "model",
        "precision",
        "threads",
        "normalize",
        "ft_std",
        "stop_when_perfect",
    },  # fmt: skip
    stage_config.EvaluateConfig: {
        "condition",
        "episodes",
        "seed",
        "envs",
        "workers",
        "threads",
        "precision",
        "videos",
    },  # fmt: skip
}
# Fields that come from the scale (field -> scales.<scale> key) ...
FROM_SCALE = {
    stage_config.DemosConfig: {"n_train": "n_train_demos", "n_valid": "n_valid_demos"},
    stage_config.TrainConfig: {
        "steps": "train_steps",
        "batch_size": "batch_size",
        "lr": "lr",
        "eval_every": "eval_every",
        "rollout_episodes": "rollout_episodes",
    },  # fmt: skip
    stage_config.EvaluateConfig: {"episodes": "eval_episodes"},
}
# ... and the fields a job reads from the config itself: where a model trains or evaluates changes
# nothing it computes (up to the precision), so moving a workflow to a GPU reruns nothing
READ_BY_JOB = {"device"}


def _params(value):
    return plain(value, sort_keys=True)


def stage_fields(cls: type, section: Mapping, scale: Mapping, given: Mapping) -> dict:
    """The params of stage config ``cls``: ``given`` (the job's wildcards and derived values) first,
    then each field from ``scale`` (:data:`FROM_SCALE`) or ``section``; a field outside
    :data:`ALWAYS` only where its value differs from the dataclass default."""
    out = {}
    for f in dataclasses.fields(cls):
        if f.name in READ_BY_JOB:
            continue
        if f.name in given:
            value = given[f.name]
        elif f.name in FROM_SCALE.get(cls, {}):
            value = scale[FROM_SCALE[cls][f.name]]
        elif f.name in section:
            value = section[f.name]
        elif f.default is not dataclasses.MISSING:
            value = f.default
        else:
            raise ValueError(f"{cls.__name__}.{f.name}: no value in the config section, the scale or the job")
        if f.name in ALWAYS.get(cls, set()) or not _is_default(value, f.default):
            out[f.name] = value
    return out


def _is_default(value, default) -> bool:
    """Whether ``value`` is the field's default; for a nested config (a dataclass default) the value is
    its fields set over the default's (``{}``: the default itself)."""
    if default is dataclasses.MISSING:
        return False
    if dataclasses.is_dataclass(default):
        fields = dataclasses.asdict(default)
        return plain({**fields, **value}, sort_keys=True) == plain(fields, sort_keys=True)
    return plain(value, sort_keys=True) == plain(default, sort_keys=True)


def _scale(plan: Plan) -> dict:
    return dataclasses.asdict(plan.sizes)


# ------------------------------------------------------------------ env, demos, augment
def env(plan: Plan) -> dict:
    """The env checks' params."""
    return _params({"seed": plan.config["env"]["seed"], "episodes": plan.sizes.demonstrator_episodes})


def variations(plan: Plan) -> dict:
    """The whole ``variations`` section (the variation gallery draws every factor)."""
    return _params(plan.config["variations"])


def demos(plan: Plan) -> dict:
    """The demos stage's params (a DemosConfig)."""
    return _params(stage_fields(stage_config.DemosConfig, plan.config["demos"], _scale(plan), {}))


def augment(plan: Plan, train_set: str) -> dict:
    """The augment params of one training set (an AugmentConfig): its entries, not the whole catalog."""
    copies = plan.sizes.copies
    return _params({
        "train_set": train_set, "entries": plan.catalog.train_entries(train_set), "copies": copies,
        "seed": plan.config["augment"]["seed"],
        "max_attempts": math.ceil(plan.config["augment"]["max_attempts_factor"] * copies),
        "shards": plan.sizes.shards,
    })  # fmt: skip


# ------------------------------------------------------------------ train
def train(plan: Plan, modalities: str, k: int | str, seed: int | str, head: str = "") -> dict:
    """The params of one training run (a TrainConfig); ``head``: an entry of ``train.heads``, or
    ``""`` for ``train.model``. A head's ``budget`` replaces the scale's steps and rounds."""
    scale = {**_scale(plan), **models.budget(plan.sizes, head)}
    given = {"modalities": modalities, "k": int(k), "seed": int(seed),
             "model": models.head_model(plan.config, plan.sizes, head),
             "optimizer": models.optimizer(plan.config, plan.sizes, head)}  # fmt: skip
    return _params(stage_fields(stage_config.TrainConfig, plan.config["train"], scale, given))


def train_entries(plan: Plan, train_set: str) -> list[dict]:
    """The training set's variation entries (the rollout condition of checkpoint selection)."""
    return _params(plan.catalog.train_entries(train_set))


def model_id(train_set: str, k: int | str, modalities: str, seed: int | str, head: str = "") -> dict:
    """The identity of one trained model, as every evaluation row stores it (``head`` in the sidecar
    only, for a run of ``train.heads``: the tables of ``train.model``'s runs stay as they were)."""
    model = {"train_set": train_set, "k": int(k), "modalities": modalities, "seed": int(seed)}
    return _params({**model, "head": head} if head else model)


# ------------------------------------------------------------------ evaluate
def evaluate(plan: Plan, condition: str) -> dict:
    """The params of one evaluation under one condition (an EvaluateConfig)."""
    section = plan.config["evaluate"]
    return _params(stage_fields(stage_config.EvaluateConfig, section, _scale(plan), {"condition": condition}))


def evaluate_variations(plan: Plan, condition: str) -> dict:
    """The factors one evaluation needs: its condition's (all of them for ``all_variations``).

    The job resolves them with :meth:`auginsert.variations.catalog.Condition.from_factors`. The
    ``train_sets: {}`` key is kept so that the params of existing evaluations stay the same.
    """
    factors = plan.config["variations"]["factors"]
    names = list(factors) if condition == "all_variations" else [condition]
    return _params({"factors": {n: factors[n] for n in names if n in factors}, "train_sets": {}})


def evaluate_model(plan: Plan) -> dict:
    """The params of an ``evaluate.job: model`` job, per condition: each value is the per-condition
    job's params, so switching ``evaluate.job`` changes no table."""
    return _params({c: {"cfg": evaluate(plan, c), "variations": evaluate_variations(plan, c)}
                    for c in plan.conditions})  # fmt: skip


# ------------------------------------------------------------------ aggregate and figures
def aggregate_members(plan: Plan, experiment: str) -> list[dict]:
    """An experiment's members with their tables (no plot or caption, so restyling reruns nothing)."""
    exp = plan.experiments[experiment]
    return _params([m.record(paths.evaluation_table(m.run, c) for c in exp.conditions) for m in exp.members])


def figure(plan: Plan, experiment: str) -> dict:
    """One experiment figure's plot spec, title, caption and the order of its categories."""
    exp = plan.experiments[experiment]
    model_type = models.model(plan.config, plan.sizes)["type"]
    order = [*plan.conditions, *plan.catalog.train_sets, *modality_table.NAMES, model_type, *plan.heads]
    return _params({"plot": exp.plot, "title": exp.title, "caption": exp.caption, "order": order})


# ------------------------------------------------------------------ the benchmark (auginsert.benchmark)
def benchmark_training(plan: Plan, policy: str) -> dict:
    """The params of a benchmark policy's training job (an entry with ``train``): its trainer, its
    training set and the trainer's kwargs, the scale's gradient budget (``train_steps`` x
    ``batch_size``), the first training seed and ``train.threads`` under the entry's own."""
    train_entry = plan.policies[policy].train
    budget = {"steps": plan.sizes.train_steps, "batch_size": plan.sizes.batch_size,
              "seed": plan.sizes.train_seeds[0], "threads": plan.config["train"]["threads"]}  # fmt: skip
    return _params({"trainer": train_entry["trainer"], "train_set": train_entry["train_set"],
                    "kwargs": {**budget, **train_entry["kwargs"]}})  # fmt: skip


def benchmark_policy(plan: Plan, policy: str) -> dict:
    """The params of one policy's evaluation job: the policy and every condition's evaluation params."""
    return _params({"policy": plan.policies[policy].as_params(), "conditions": evaluate_model(plan)})


def benchmark_members(plan: Plan) -> list[dict]:
    """The benchmark's aggregate members: the ``beside`` models (labelled by head, training set and
    k) and each policy (its name as training set; ``(privileged)`` in its label)."""
    beside = plan.config["benchmark"]["beside"]
    exp = plan.experiments[beside["experiment"]]
    sets, settings = beside.get("train_sets"), beside.get("modalities")  # None: every one
    out = []
    for m in exp.members:
        if (sets and m.train_set not in sets) or (settings and m.modalities not in settings):
            continue
        label = f"{m.head} {m.train_set} k{m.k}" + ("" if m.modalities == "full" else f" {m.modalities}")
        tables = [paths.evaluation_table(m.run, c) for c in plan.conditions]
        out.append(m.record(tables, experiment=paths.BENCHMARK, head=label))
    for name, p in plan.policies.items():
        label = f"{name} (privileged)" if p.privileged else name
        out.append(member_record(paths.BENCHMARK, name, 0, p.modalities, label, 0, f"policy:{name}",
                                 paths.benchmark_tables(name, plan.conditions)))  # fmt: skip
    return _params(out)


def benchmark_figure(plan: Plan) -> dict:
    """The benchmark figure: success and F/T-limit endings per condition, a bar per model or policy."""
    heads = [m["head"] for m in benchmark_members(plan)]
    return _params({"plot": {"x": "condition", "y": "success", "hue": "head", "more_y": ["limit_failure"]},
                    "title": "Policies beside this workflow's models (benchmark)",
                    "caption": "Success rate (top) and the fraction of episodes ended by the force/torque limit "
                               "(bottom) per evaluation condition for the benchmark's policies and this "
                               "workflow's models beside them, on the same episodes; +-1 std over seeds (a "
                               "policy has one). A privileged policy sees the simulator's state.",
                    "order": [*plan.conditions, *dict.fromkeys(heads)]})  # fmt: skip

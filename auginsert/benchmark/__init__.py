"""benchmark: any policy on the held-out conditions, in the evaluation's tables, figure and margins.

The question a researcher brings is "which variations break *my* policy?". This module rolls a
policy that this workflow did not train over the same held-out episodes as every model of
``evaluate`` (the evaluation seed, the same plan per condition) and writes the same tables.

The policy protocol
-------------------
A policy comes from a **factory**, named ``package.module:factory`` (importable: on
``sys.path`` or ``PYTHONPATH``) and called with keyword arguments: ``factory(**kwargs) -> policy``.
The policy has

* ``act(observations, episodes) -> actions``: one call per control step for a batch of B envs
  stepped in lockstep. ``observations`` maps each key of the policy's ``modalities`` to a (B, ...)
  array; ``episodes`` is the list of B episode indices, so a policy with memory can keep it per
  episode (a finished env starts the next pending episode in the same row). It returns a (B, 3)
  array of floats in [-1, 1]: the world-frame delta of the peg arm's target, 3 mm per unit
  (in the canonical pose world +y pushes the peg into the hole, x and z move it across the
  mouth), one action per 50 ms of simulation (20 Hz).
* ``reset(episode)`` or ``reset(episode, seed)`` (optional): called before an episode's first
  action; a ``reset`` that takes ``seed`` gets :func:`policy_seed` (evaluation seed, condition,
  episode), the same whatever the batch.
* ``modalities`` (optional attribute): the keys it is given by default (``--modalities`` wins);
  ``privileged``: a policy that says True is refused unless the caller declares it too
  (``--privileged``, ``privileged: true`` in a config entry: one rule for both).

The batch: one row per env; a finished env starts the next pending episode in its row and B
shrinks at a condition's tail, so a policy whose state is one per batch runs with ``envs`` 1.
An action beyond [-1, 1] is clipped as the env clips and counted (``out_of_range: refuse``: an
error); every call is bounded by ``timeout_s`` (:class:`PolicyTimeoutError`).

Observations (:mod:`auginsert.env.insertion`, the same arrays our models see; which keys:
:func:`auginsert.modalities.input_keys` of the modality setting, e.g. ``full``: all four):

* ``left_wrist_rgb``, ``right_wrist_rgb``: (B, 84, 84, 3) uint8, upright;
* ``ft_history``: (B, 32, 12) float32, the last 32 wrenches, oldest first: [left F xyz (N), left T
  xyz (N m), right F, right T], each in its sensor's frame, gravity removed; under Sensor Noise
  with the noise in it;
* ``proprio``: (B, 14) float32, [left eef position (world, m), left quaternion (xyzw), right
  position, right quaternion].

What a policy may not see, the simulator's state, it does not get, unless it is declared
**privileged** (a reference, marked ``privileged`` in every table, summary and figure): then also
``state_peg_in_hole`` (B, 3) m, the peg centre in the hole's frame, ``state_hole_rot`` (B, 3, 3)
and ``state_ft`` (B, 12), the noise-free wrench (:data:`auginsert.rollout.PRIVILEGED_KEYS`).

An episode starts in contact (the paper's start, under the condition's sampled variation) and ends
at success (the peg in, the authors' rule), a force or torque limit (100 N / 6 N m, from step 10
on) or 200 steps; the policy is not told which. Bad input is named: a factory that does not
import or fails, an action of the wrong shape or dtype, a return that is not an array, a call
past the timeout (:class:`PolicyError`, the run stops); a row of NaN or inf ends that episode as
failed with ``failure`` = ``invalid_action`` and the others go on; a policy that raises is named
with its traceback in the log.

A policy the workflow trains with someone else's code (a config entry's ``train``: robomimic's
BC in :mod:`auginsert.benchmark.robomimic`) comes from a **trainer**, also named
``package.module:trainer``: ``trainer(dataset, out, steps, batch_size, seed, threads, **kwargs) ->
checkpoint`` trains on an augmented dataset of this workflow (``results/augment/<set>/dataset.hdf5``),
writes whatever it needs under the folder ``out`` and returns its checkpoint's path, which the
factory then gets as ``checkpoint`` (:func:`train_policy`).

Outputs (``out``): ``{condition}.csv`` and ``.json`` per condition (the evaluation tables of
:mod:`auginsert.evaluate`, the policy's name in their ``train_set`` column), ``success.csv`` and
``summary.csv`` (:mod:`auginsert.aggregate`'s columns, experiment ``benchmark``, the policy's name
as ``head``), ``gaps.csv`` (each condition's success gap to canonical and its 95 % half-width, from
:mod:`auginsert.stats`: one policy's episodes the units, binomial), ``summary.md`` (the
one-page table) and ``benchmark.png`` / ``.pdf`` (success and F/T-limit endings per condition).
"""

from __future__ import annotations

import dataclasses
import json
import logging
import pathlib
import shutil
import time
import traceback
from collections.abc import Mapping, Sequence

from auginsert.benchmark.config import BenchmarkConfig
from auginsert.benchmark.errors import PolicyError, PolicyTimeoutError
from auginsert.benchmark.protocol import (
    ACTION_DIM,
    COUNTS,
    OUT_OF_RANGE,
    RANGE_TOLERANCE,
    ProtocolPolicy,
    build,
    load_factory,
    policy_seed,
)
from auginsert.benchmark.tables import action_counts, describe_policy, gap_table, summarize, summary_markdown

log = logging.getLogger(__name__)
EXPERIMENT = "benchmark"


def train_policy(trainer: str, dataset: pathlib.Path, out: pathlib.Path, record: pathlib.Path,
                 kwargs: Mapping) -> pathlib.Path:  # fmt: skip
    """Run ``trainer(dataset, out, **kwargs)`` (the workflow passes steps, batch_size, seed and
    threads in ``kwargs``) and write ``record`` (JSON: the checkpoint it returned, the trainer,
    its kwargs, provenance), which the policy's evaluation reads; a trainer that raises is named,
    its traceback logged, and no record is written. Returns the checkpoint's path."""
    from auginsert.utils.atomic import atomic_path
    from auginsert.utils.provenance import provenance

    function = load_factory(trainer)
    start = time.perf_counter()
    try:
        checkpoint = pathlib.Path(function(pathlib.Path(dataset), pathlib.Path(out), **dict(kwargs)))
    except Exception as err:
        log.error("trainer %s raised\n%s", trainer, traceback.format_exc())
        raise PolicyError(f"trainer {trainer!r} raised {type(err).__name__}: {err}") from err
    if not checkpoint.exists():
        raise PolicyError(f"trainer {trainer!r} returned {checkpoint}, which does not exist")
    entry = {
        "checkpoint": str(checkpoint),
        "trainer": trainer,
        "kwargs": dict(kwargs),
        "dataset": str(dataset),
        "seconds": round(time.perf_counter() - start, 1),
        "provenance": provenance(seed=kwargs.get("seed")),
    }
    with atomic_path(pathlib.Path(record)) as tmp:
        tmp.write_text(json.dumps(entry, indent=1, sort_keys=True, default=str))
    return checkpoint


def run(cfg: BenchmarkConfig, variations: Mapping, out: pathlib.Path, overwrite: bool = False) -> dict:
    """Roll ``cfg.policy`` over every condition of ``variations`` (the config's section); write the
    outputs of the module docstring under ``out``. Returns the gap rows by condition.

    The tables are written to ``<out>.partial`` and moved to ``out`` only when every condition is
    done, so a run that fails leaves no ``out`` for a rerun to refuse; the rerun keeps the
    conditions the failed run finished with the same policy and settings (their sidecars say so)
    and rolls the rest."""
    from auginsert import figures
    from auginsert.experiments import member_record
    from auginsert.variations.catalog import load_catalog

    out = pathlib.Path(out)
    if out.exists() and any(out.glob("*.csv")) and not overwrite:
        raise FileExistsError(f"benchmark: {out} already holds tables; pass another --out, or --overwrite")
    catalog = load_catalog(variations)
    names = list(cfg.conditions) or list(catalog.eval_conditions)
    unknown = [c for c in names if c not in catalog.eval_conditions]
    if unknown:
        raise ValueError(f"benchmark: unknown condition(s) {unknown}; configured: {catalog.eval_conditions}")
    if "canonical" not in names:
        names = ["canonical", *names]  # every gap is to canonical
    staging = out.with_name(out.name + ".partial")
    tables = [staging / f"{c}.csv" for c in names]
    start = time.perf_counter()
    who = evaluate_tables(cfg, [catalog.condition(c) for c in names], tables, reuse=True)
    member = member_record(EXPERIMENT, who["name"], 0, who["modalities"], who["label"], 0, f"policy:{who['name']}",
                           tables)  # fmt: skip
    gaps = summarize([member], staging / "success.csv", staging / "summary.csv", staging / "gaps.csv")
    (staging / "summary.md").write_text(summary_markdown(cfg, who["label"], gaps, time.perf_counter() - start))
    figures.run(staging / "summary.csv", {"x": "condition", "y": "success", "more_y": ["limit_failure"]},
                f"Benchmark: {who['label']}", staging / "benchmark.png", staging / "benchmark.pdf")  # fmt: skip
    if out.exists():  # empty of tables, or --overwrite
        shutil.rmtree(out)
    staging.rename(out)
    return {row.condition: row._asdict() for row in gaps.itertuples(index=False)}


def _settings(cfg: BenchmarkConfig, name: str, setting: str, privileged: bool) -> dict:
    """What a table's rows depend on (its sidecar's ``benchmark`` entry, which a resumed run matches)."""
    return json.loads(json.dumps({**dataclasses.asdict(cfg), "name": name, "modalities": setting,
                                  "privileged": privileged, "kwargs": dict(cfg.kwargs)}))  # fmt: skip


def _kept(table: pathlib.Path, settings: Mapping) -> bool:
    """Whether ``table`` was written by an earlier run of the same policy and settings (any conditions)."""
    sidecar = table.with_suffix(".json")
    if not (table.exists() and sidecar.exists()):
        return False
    try:
        earlier = json.loads(sidecar.read_text()).get("benchmark", {})
    except json.JSONDecodeError:
        return False
    ignore = ("conditions", "videos", "video_every", "timeout_s")
    return {k: v for k, v in earlier.items() if k not in ignore} == {
        k: v for k, v in settings.items() if k not in ignore
    }


def evaluate_tables(cfg: BenchmarkConfig, conditions: Sequence, tables: Sequence[pathlib.Path],
                    reuse: bool = False) -> dict:  # fmt: skip
    """Build the policy, roll it over each condition's planned episodes (those of every model of
    the workflow: :func:`auginsert.rollout.plan_episodes` with ``cfg.seed``) and write each
    condition's evaluation table and sidecar to ``tables`` (same order); with ``reuse``, a table
    an earlier run of the same policy and settings wrote is kept. Returns who it was: ``name``,
    ``label`` (with ``(privileged)``), ``modalities``, ``privileged``. With ``cfg.policy_cmd`` the
    policy's process is started first and ended when this returns or fails."""
    if cfg.episodes < 1:
        raise ValueError(f"benchmark: episodes must be >= 1, not {cfg.episodes}")
    if len(conditions) != len(tables):
        raise ValueError(f"benchmark: {len(conditions)} conditions for {len(tables)} tables")
    if cfg.videos and cfg.privileged:
        raise ValueError("benchmark: videos of a privileged policy are not recorded (the clips' env has no state keys)")
    if bool(cfg.policy) == bool(cfg.policy_cmd):
        raise ValueError("benchmark: give a policy factory or a policy command (--policy or --policy-cmd), one of them")
    if cfg.policy_cmd:
        from auginsert.benchmark.remote import RemotePolicy

        policy = RemotePolicy(cfg.policy_cmd, cfg.timeout_s)
        try:
            return _evaluate(cfg, policy, cfg.name or policy.name, conditions, tables, reuse)
        finally:
            policy.close()
    return _evaluate(cfg, build(cfg.policy, cfg.kwargs), cfg.name or cfg.policy.rpartition(":")[2], conditions,
                     tables, reuse)  # fmt: skip


def _evaluate(cfg: BenchmarkConfig, policy, name: str, conditions: Sequence, tables: Sequence[pathlib.Path],
              reuse: bool) -> dict:  # fmt: skip
    """:func:`evaluate_tables` once the policy is built."""
    from auginsert import modalities
    from auginsert.config import EvaluateConfig
    from auginsert.evaluate import plan_checked, roll
    from auginsert.rollout import RolloutRunner
    from auginsert.utils.provenance import provenance

    setting = cfg.modalities or getattr(policy, "modalities", "full")
    if setting not in modalities.NAMES:
        raise ValueError(f"benchmark: modalities {setting!r} unknown; known: {list(modalities.NAMES)}")
    privileged = bool(cfg.privileged)
    if getattr(policy, "privileged", False) and not privileged:
        raise PolicyError(f"policy {name!r} declares privileged = True (it reads the simulator's state): run it "
                          "with --privileged, or privileged: true in its benchmark.policies entry")  # fmt: skip
    keys = modalities.input_keys(setting)
    timeout = None if cfg.policy_cmd else cfg.timeout_s  # a remote policy's replies carry their own
    wrapped = ProtocolPolicy(policy, name, keys, privileged, cfg.out_of_range, timeout, cfg.seed)
    plans = [plan_checked(c, cfg.seed, cfg.episodes) for c in conditions]  # before any rollout
    label = f"{name} (privileged)" if privileged else name
    model_id = {"train_set": name, "k": 0, "modalities": setting, "seed": 0}
    settings = _settings(cfg, name, setting, privileged)
    todo = [i for i, t in enumerate(tables) if not (reuse and _kept(pathlib.Path(t), settings))]
    if len(todo) < len(tables):
        kept = [conditions[i].name for i in range(len(tables)) if i not in todo]
        log.info("benchmark %s: %d condition(s) kept from an earlier run of the same settings: %s", label,
                 len(kept), kept)  # fmt: skip
    log.info("benchmark %s: %s, %d conditions x %d episodes, keys %s", label, describe_policy(cfg), len(todo),
             cfg.episodes, list(wrapped.keys))  # fmt: skip
    if not todo:
        return {"name": name, "label": label, "modalities": setting, "privileged": privileged}
    use_images = any(k.endswith("_rgb") for k in keys)
    runner = RolloutRunner(list(conditions[todo[0]].entries), min(cfg.envs, cfg.episodes), cfg.workers, use_images,
                           privileged=privileged)  # fmt: skip
    start = time.perf_counter()
    try:
        for n, i in enumerate(todo):
            c, plan, table = conditions[i], plans[i], pathlib.Path(tables[i])
            ecfg = EvaluateConfig(condition=c.name, episodes=cfg.episodes, seed=cfg.seed, envs=cfg.envs,
                                  workers=cfg.workers, threads=1, precision="fp32", videos=cfg.videos,
                                  video_every=cfg.video_every)  # fmt: skip
            wrapped.condition = c.name
            before = dict(wrapped.counts)

            def after(before=before) -> dict:  # this condition's action counts, known after its rollouts
                return {**{k: wrapped.counts[k] - before[k] for k in COUNTS}, "provenance": provenance(seed=cfg.seed)}

            meta = {"config": dataclasses.asdict(ecfg), "model": model_id, "benchmark": settings}
            result = roll(
                runner, wrapped, c, ecfg, plan, model_id, table, meta, after, table.parent / "videos" / c.name
            )
            log.info("benchmark %s: %d / %d conditions, %s success %.2f (%.0f s)", label, n + 1, len(todo),
                     c.name, result["success_rate"], time.perf_counter() - start)  # fmt: skip
    finally:
        runner.close()
    return {"name": name, "label": label, "modalities": setting, "privileged": privileged}


__all__ = [
    "ACTION_DIM",
    "COUNTS",
    "OUT_OF_RANGE",
    "RANGE_TOLERANCE",
    "BenchmarkConfig",
    "PolicyError",
    "PolicyTimeoutError",
    "ProtocolPolicy",
    "action_counts",
    "build",
    "evaluate_tables",
    "gap_table",
    "load_factory",
    "policy_seed",
    "run",
    "summarize",
    "summary_markdown",
    "train_policy",
]

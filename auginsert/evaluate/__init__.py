"""evaluate: held-out rollouts of one trained policy under one evaluation condition (paper §V-B).

Interface (one table = one model x one condition; a job writes one table, :func:`run`, or every
condition's table of one model, :func:`run_conditions`, as ``evaluate.job`` says: the tables are
byte-identical either way, since each condition draws its own episodes and every start re-applies
the canonical env before its variations):

* input: a training checkpoint (``results/train/.../checkpoint.pt``; its *selected* weights) and
  the resolved :class:`~auginsert.variations.catalog.Condition` (its evaluation entries and, for
  the check, the training entries of every factor declared disjoint);
* episodes: episode ``i`` draws its variation values and initial condition from
  ``episode_rng(seed, "evaluate", i)`` with the evaluation seed shared by all models (authors:
  20262027), so every model meets the same starts; horizon 200 (the env's);
* output: ``{condition}.csv``, one row per episode with the columns :data:`COLUMNS`
  (``variations`` and ``initial`` are JSON; ``success`` is the authors' verdict, a success on
  the step the peg is in even if the F/T limit trips on it, limits checked from step 10;
  ``failure`` is empty on success, else ``force_limit``, ``torque_limit`` or ``horizon``; the
  strict reading beside it: ``peak_force_n`` / ``peak_torque_nm``, the episode's largest
  noise-free |force| / |torque| component, ``limit_crossed`` whether either exceeded 100 N /
  6 N m on any step, ``strict_success`` = success with no limit crossed), and
  ``{condition}.json`` beside it (config slice, model identity, selected checkpoint step,
  strict success rate, provenance with the device the policy ran on);
* device: the envs run on the CPU, the policy's batched forward on ``device`` (``auto``: CUDA
  when torch sees a GPU, else the CPU); a checkpoint holds CPU tensors, so one trained on a GPU
  evaluates on a CPU-only machine;
* check: after the rollouts the stored variation values are read back from the CSV and no
  episode may hold a training instance of a factor declared disjoint (``AssertionError``).

Optional videos: the first ``videos`` episodes as animated GIFs (left wrist view | front view,
every ``video_every``-th step, the last frame tinted green on success, red on failure).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import logging
import pathlib
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from auginsert.config import EvaluateConfig
from auginsert.utils.atomic import atomic_path
from auginsert.utils.plain import json_default
from auginsert.utils.provenance import provenance
from auginsert.utils.seeding import STAGE_IDS
from auginsert.variations.catalog import Condition

log = logging.getLogger(__name__)
STAGE = "evaluate"
COLUMNS = ("train_set", "k", "modalities", "seed", "condition", "episode", "episode_seed", "success", "steps",
           "failure", "strict_success", "limit_crossed", "peak_force_n", "peak_torque_nm", "variations",
           "initial")  # fmt: skip
MODEL_ID = ("train_set", "k", "modalities", "seed")


def episode_rows(model_id: Mapping, cfg: EvaluateConfig, plan: list, results: list[dict]) -> list[dict]:
    """One CSV row per episode."""
    rows = []
    for (values, initial), r in zip(plan, results, strict=True):
        rows.append({
            **{k: model_id[k] for k in MODEL_ID}, "condition": cfg.condition, "episode": r["episode"],
            "episode_seed": json.dumps([cfg.seed, STAGE_IDS[STAGE], r["episode"], 0]),
            "success": int(bool(r["success"])), "steps": r["steps"], "failure": r["failure"] or "",
            "strict_success": int(bool(r["strict_success"])), "limit_crossed": int(bool(r["limit_crossed"])),
            "peak_force_n": round(float(r["peak_force_n"]), 3), "peak_torque_nm": round(float(r["peak_torque_nm"]), 4),
            "variations": json.dumps(values, sort_keys=True, default=json_default),
            "initial": json.dumps(dataclasses.asdict(initial), default=json_default),
        })  # fmt: skip
    return rows


def read_rows(path: pathlib.Path) -> list[dict]:
    """The rows of an evaluation CSV, with ``variations`` decoded; a wrong header raises naming the file."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        if tuple(reader.fieldnames or ()) != COLUMNS:
            raise ValueError(f"{path}: columns {reader.fieldnames} are not an evaluation table's {list(COLUMNS)}")
        rows = list(reader)
    for row in rows:
        row["variations"] = json.loads(row["variations"])
    return rows


def check_rows(condition: Condition, rows: list[dict]) -> None:
    """No stored episode of an evaluation condition may hold a training instance."""
    for row in rows:
        condition.check(row["variations"])


def run(cfg: EvaluateConfig, checkpoint: pathlib.Path, condition: Condition, model_id: Mapping,
        out_csv: pathlib.Path, video_dir: pathlib.Path | None = None) -> dict:  # fmt: skip
    """Roll the checkpoint's policy over the condition's episodes; write the table and its sidecar.

    ``condition`` is ``cfg.condition`` resolved (:meth:`auginsert.variations.catalog.Catalog.condition`,
    or :meth:`~auginsert.variations.catalog.Condition.from_factors` on the rule's ``variations`` slice).

    Returns ``{"episodes", "success_rate", "strict_success_rate"}``. Nothing is written until every episode has run and
    passed the training-instance check (an interrupted job leaves no partial table).
    """
    if condition.name != cfg.condition:
        raise ValueError(f"evaluate: condition {condition.name!r} given for evaluate.condition {cfg.condition!r}")
    return run_conditions(cfg, checkpoint, [condition], model_id, [out_csv], [video_dir])[condition.name]


def run_conditions(cfg: EvaluateConfig, checkpoint: pathlib.Path, conditions: Sequence[Condition],
                   model_id: Mapping, out_csvs: Sequence[pathlib.Path],
                   video_dirs: Sequence[pathlib.Path | None] | None = None) -> dict[str, dict]:  # fmt: skip
    """:func:`run` for several conditions of one model in one process (``evaluate.job: model``).

    The policy is loaded and the envs are built once; each condition then draws its own episodes
    (``cfg`` with ``condition`` replaced by the condition's name) and writes its own table, so a
    table is the one :func:`run` writes for that condition alone. Returns the result per condition.
    """
    import torch

    from auginsert.models import load_policy
    from auginsert.rollout import RolloutRunner
    from auginsert.utils.device import configure_determinism, describe, record, resolve_device

    missing = [k for k in MODEL_ID if k not in model_id]
    if missing:
        raise ValueError(f"evaluate: model identity lacks {missing}")
    video_dirs = list(video_dirs) if video_dirs is not None else [None] * len(conditions)
    if not len(conditions) == len(out_csvs) == len(video_dirs):
        n_c, n_t, n_v = len(conditions), len(out_csvs), len(video_dirs)
        raise ValueError(f"evaluate: {n_c} conditions for {n_t} tables, {n_v} video folders")
    cfgs = [dataclasses.replace(cfg, condition=c.name) for c in conditions]
    # fail before any rollout if a condition could draw a training instance
    plans = [plan_checked(c, cfg_c.seed, cfg_c.episodes) for c, cfg_c in zip(conditions, cfgs, strict=True)]
    torch.set_num_threads(cfg.threads)
    device = resolve_device(cfg.device, "evaluate.device")
    configure_determinism(device)
    policy, state = load_policy(checkpoint, cfg.precision, device)
    log.info("policy on %s, bf16=%s (evaluate.device: %s)", describe(device), policy.bf16, cfg.device)
    use_images = "vision" in policy.model.cfg.uses
    runner = RolloutRunner(list(conditions[0].entries), min(cfg.envs, cfg.episodes), cfg.workers, use_images)
    out = {}
    try:
        log.info("rollouts: %s", runner.renderer())
        for c, cfg_c, plan, out_csv, video_dir in zip(conditions, cfgs, plans, out_csvs, video_dirs, strict=True):
            meta = {"config": dataclasses.asdict(cfg_c), "model": dict(model_id), "checkpoint": str(checkpoint),
                    "selected": state.get("selected")}  # fmt: skip
            provenance_of = {"checkpoint_provenance": state["provenance"],
                             "provenance": {**provenance(seed=cfg_c.seed), **record(device)}}  # fmt: skip
            out[c.name] = roll(runner, policy, c, cfg_c, plan, model_id, pathlib.Path(out_csv), meta,
                               lambda p=provenance_of: p, video_dir)  # fmt: skip
            log.info("%s: %s", c.name, out[c.name])  # a condition's line: its success rates
    finally:
        runner.close()
    return out


def roll(runner, policy, condition: Condition, cfg: EvaluateConfig, plan: list, model_id: Mapping,
         out_csv: pathlib.Path, meta: Mapping, after: Callable[[], Mapping] = dict,
         video_dir: pathlib.Path | None = None) -> dict:  # fmt: skip
    """One policy under one condition, from rollouts to its table: the one path of this stage and
    the benchmark. The runner takes the condition's entries and rolls ``plan``; the rows
    (:func:`episode_rows`) and a sidecar of ``meta``, the rates and ``after()`` (what only the
    rollouts know, e.g. the benchmark's action counts) are written by :func:`write_table`; then the
    first ``cfg.videos`` episodes are recorded as GIFs under ``video_dir``. Returns
    ``{"episodes", "success_rate", "strict_success_rate"}``."""
    runner.use(list(condition.entries))
    results = runner.run(policy, plan)
    rows = episode_rows(model_id, cfg, plan, results)
    success, strict = rates(rows)
    record = {**meta, "success_rate": success, "strict_success_rate": strict, "episodes": len(rows), **after()}
    out_csv.parent.mkdir(parents=True, exist_ok=True)
    write_table(condition, rows, out_csv, record)
    if cfg.videos and video_dir is not None:
        from auginsert.evaluate.video import record as record_videos

        record_videos(policy, list(condition.entries), plan[: cfg.videos], pathlib.Path(video_dir), cfg.video_every)
    return {"episodes": len(rows), "success_rate": success, "strict_success_rate": strict}


def plan_checked(condition: Condition, seed: int, episodes: int) -> list:
    """The condition's planned episodes (:func:`auginsert.rollout.plan_episodes`, the same for
    every policy), each checked to hold no training instance: call before any rollout."""
    from auginsert.rollout import plan_episodes

    plan = plan_episodes(condition.variation_set(), seed, STAGE, episodes)
    for values, _ in plan:
        condition.check(values)
    return plan


def rates(rows: Sequence[Mapping]) -> tuple[float, float]:
    """(success rate, strict success rate) of a table's rows."""
    return float(np.mean([r["success"] for r in rows])), float(np.mean([r["strict_success"] for r in rows]))


def write_table(condition: Condition, rows: Sequence[Mapping], out_csv: pathlib.Path, meta: Mapping) -> None:
    """A condition's table and its ``.json`` sidecar (``meta``), both only after the stored rows
    passed the training-instance check (nothing partial is left behind)."""
    out_csv = pathlib.Path(out_csv)
    with atomic_path(out_csv) as tmp:
        with open(tmp, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=COLUMNS, lineterminator="\n")
            writer.writeheader()
            writer.writerows(rows)
        check_rows(condition, read_rows(tmp))  # from the stored values, as they will be aggregated
        with atomic_path(out_csv.with_suffix(".json")) as meta_tmp:
            meta_tmp.write_text(json.dumps(meta, indent=1, default=json_default) + "\n")


__all__ = [
    "COLUMNS",
    "check_rows",
    "episode_rows",
    "plan_checked",
    "rates",
    "read_rows",
    "roll",
    "run",
    "run_conditions",
    "write_table",
]

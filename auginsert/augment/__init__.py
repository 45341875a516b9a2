"""The augment stage: online augmentation by trajectory replay (paper §IV-C).

For every demo: its canonical replay (copy 0) and ``copies`` (T) augmented replays, each under one
sample of the training variation set, held for the whole episode, from the demo's own initial
condition, with the demo's actions replayed open-loop and observations recorded at every step
(``D^ = D u augmentations``); measured-motion labels are followed by ``SETTLE_STEPS`` zero actions.
A replay counts when the evaluation would score it a success (the env's verdict, the authors'
rule: the peg in, even on a step where the F/T limit trips; no limit crossed before it from step
10 on); the strict reading (limit crossed, peak force and torque) is kept in the replay's
attributes. The demonstrator only keeps demos that cross no limit at all,
so every canonical replay passes. Failed replays are retried with new samples up to
``max_attempts`` per demo.
Nothing vanishes silently: ``summary.json`` counts kept and dropped replays and demos per reason
and per variation.

Output (robomimic layout, ``auginsert.dataset``): group ``demo_<k * (T + 1) + j>`` is copy ``j``
of demo ``k``; its ``episode`` attribute holds the source demo, copy index, seed and variation
values. ``mask/train`` / ``mask/valid`` list every copy of the train / valid demos.
"""

from __future__ import annotations

import collections
import dataclasses
import json
import logging
import pathlib
from collections.abc import Mapping, Sequence

import h5py
import numpy as np

from auginsert import dataset
from auginsert.config import AugmentConfig
from auginsert.env import InitialCondition, InsertionEnv
from auginsert.utils.atomic import atomic_path
from auginsert.utils.seeding import episode_rng
from auginsert.variations.base import VariationSet

log = logging.getLogger(__name__)
OBS_KEYS = tuple(dataset.OBS_SHAPES)
# A demo whose labels are the measured motion (``demos.labels: eef_delta``; it keeps its commands as
# ``key_actions``) replays them as commands, and the arm lags them as it lagged the keys (~0.5 s),
# so the replayed peg ends short of the demo's. Zero actions after the last let it catch up with
# its target: canonical replays that succeed, 0.54 with none, 0.81 with 10 or more (the rest trip
# the force limit first; docs/measurements/touch/operator.md).
SETTLE_STEPS = 10


def replayed_actions(group: h5py.Group) -> np.ndarray:
    """A demo's actions as augment replays them: measured-motion labels get ``SETTLE_STEPS`` zeros."""
    actions = group["actions"][()]
    if "key_actions" in group:
        actions = np.concatenate([actions, np.zeros((SETTLE_STEPS, actions.shape[1]), actions.dtype)])
    return actions


@dataclasses.dataclass
class Tally:
    """Kept / dropped counts (by reason)."""

    kept: int = 0
    dropped: collections.Counter = dataclasses.field(default_factory=collections.Counter)

    def add(self, reason: str | None) -> None:
        """Count one outcome (None = kept)."""
        if reason is None:
            self.kept += 1
        else:
            self.dropped[reason] += 1

    def as_dict(self) -> dict:
        """JSON-ready."""
        return {"kept": self.kept, "dropped": dict(sorted(self.dropped.items()))}


def replay(env: InsertionEnv, actions: np.ndarray, initial: InitialCondition) -> tuple[dict | None, str | None]:
    """Open-loop replay from ``initial``: (episode arrays or None, drop reason or None).

    Stops at the first success (the episode is over, as in evaluation); an F/T failure, or no
    success by the last action, drops the replay.
    """
    obs = env.reset(initial)
    record = {key: [] for key in OBS_KEYS}
    states, info = [], {"success": False, "failure": None}
    for action in actions:
        for key in OBS_KEYS:
            record[key].append(obs[key])
        states.append(dataset.mj_state(env))
        obs, _, done, info = env.step(action)
        if done:
            break
    if not info["success"]:
        return None, info["failure"] or "no_success"
    n = len(states)
    realized = {"structure": dataclasses.asdict(env.structure),
                "grasps": {name: dataclasses.asdict(g) for name, g in env.grasps.items()},
                "limit_crossed": bool(info["limit_crossed"]), "peak_force_n": round(float(info["peak_force_n"]), 3),
                "peak_torque_nm": round(float(info["peak_torque_nm"]), 4)}  # fmt: skip
    return {"actions": np.asarray(actions[:n]), "states": np.array(states), "realized": realized,
            "obs": {key: np.stack(v) for key, v in record.items()}}, None  # fmt: skip


def _demo_replays(env, cfg, varset, k, actions, spec, tallies):
    """Copy 0 (canonical) and up to ``copies`` augmented replays of demo ``k``, or a drop reason."""
    initial = InitialCondition(**{f: tuple(v) for f, v in spec["initial"].items()})
    env.clear_variations()
    canonical, reason = replay(env, actions, initial)
    tallies["replays"].add(reason and f"canonical_{reason}")
    if canonical is None:
        return [], f"canonical_replay_failed_{reason}"
    out = [(canonical, {"copy": 0, "replay_seed": None, "variations": {}})]
    for attempt in range(1, cfg.max_attempts + 1):
        if len(out) > cfg.copies:
            break
        seed = [cfg.seed, "augment", k, attempt]
        values = varset.sample(episode_rng(cfg.seed, "augment", k, attempt))
        varset.apply(env, values)
        episode, reason = replay(env, actions, initial)
        tallies["replays"].add(reason)
        for key, _ in varset.members:
            tallies.setdefault(key, Tally()).add(reason)
        if episode is not None:
            out.append((episode, {"copy": len(out), "replay_seed": seed, "variations": values, "attempt": attempt}))
    env.clear_variations()
    if len(out) <= cfg.copies:
        return [], "too_few_valid_replays"
    return out, None


def run_shard(cfg: AugmentConfig, demos_path: pathlib.Path, shard: int, out: pathlib.Path) -> dict:
    """Replay the demos ``k`` with ``k % shards == shard`` into ``out``; returns its tallies."""
    from auginsert.env import make_env

    varset = VariationSet.from_entries(cfg.train_set, cfg.entries)
    copies = cfg.copies if varset.members else 0  # nothing to vary: the canonical replay only
    cfg = dataclasses.replace(cfg, copies=copies)
    keys = dataset.validate_demo_file(demos_path)
    env = make_env(seed=cfg.seed)
    tallies, demos, episodes = {"replays": Tally()}, Tally(), []
    with h5py.File(demos_path, "r") as f:
        source_masks = dataset.masks(f)
        env_args = {**json.loads(f["data"].attrs["env_args"]), "augment": _augment_args(cfg)}
        for k, key in enumerate(keys):
            if k % cfg.shards != shard:
                continue
            group = f["data"][key]
            spec = dataset.read_attrs(group)["episode"]
            replays, reason = _demo_replays(env, cfg, varset, k, replayed_actions(group), spec, tallies)
            demos.add(reason)
            if reason:
                log.warning("demo %s dropped: %s", key, reason)
            for episode, meta in replays:
                realized = episode.pop("realized")
                attrs = {
                    "episode": {**spec, **meta, "replay": realized, "source_demo": key, "train_set": cfg.train_set}
                }
                key_out = dataset.demo_key(k * (cfg.copies + 1) + meta["copy"])
                episodes.append({**episode, "key": key_out, "attrs": attrs})
    env.close()
    masks = {name: [ep["key"] for ep in episodes if ep["attrs"]["episode"]["source_demo"] in listed]
             for name, listed in source_masks.items()}  # fmt: skip
    dataset.write_dataset(out, episodes, env_args, masks)
    summary = {"demos": demos.as_dict(), **{k: t.as_dict() for k, t in tallies.items()},
               "steps": int(sum(len(ep["actions"]) for ep in episodes))}  # fmt: skip
    log.info("shard %d of %s: %s", shard, cfg.train_set, json.dumps(summary, sort_keys=True))
    return summary


def _augment_args(cfg: AugmentConfig) -> dict:
    return {"train_set": cfg.train_set, "entries": [dict(e) for e in cfg.entries], "copies": cfg.copies,
            "seed": cfg.seed}  # fmt: skip


def merge(
    shards: Sequence[pathlib.Path], summaries: Sequence[Mapping], out: pathlib.Path, summary_out: pathlib.Path
) -> dict:
    """Merge shard files into one dataset (groups in demo order) and their tallies into one JSON."""
    entries = []
    for path in shards:
        with h5py.File(path, "r") as f:
            entries += [(dataset.demo_index(k), path) for k in f["data"]]
    with atomic_path(out) as tmp_out, atomic_path(summary_out) as tmp_summary:  # a kill leaves neither
        summary = _merge_into(sorted(entries), summaries, tmp_out, tmp_summary)
    log.info("merged %d shards: %s", len(shards), json.dumps(summary, sort_keys=True))
    return summary


def _merge_into(entries: list, summaries: Sequence[Mapping], out: pathlib.Path, summary_out: pathlib.Path) -> dict:
    total, masks, env_args = 0, collections.defaultdict(list), None
    with h5py.File(out, "w") as dst:
        data = dst.create_group("data")
        for index, path in entries:
            with h5py.File(path, "r") as src:
                key = dataset.demo_key(index)
                src.copy(src["data"][key], data, name=key)
                total += int(src["data"][key].attrs["num_samples"])
                env_args = src["data"].attrs["env_args"]
                for name, listed in dataset.masks(src).items():
                    if key in listed:
                        masks[name].append(key)
        data.attrs["total"] = total
        data.attrs["env_args"] = env_args or "{}"
        for name in sorted(masks):
            dst.create_dataset(f"mask/{name}", data=np.array(masks[name], dtype="S"), track_times=False)
    summary = _sum_summaries(summaries)
    summary_out.write_text(json.dumps(summary, indent=2, sort_keys=True) + "\n")
    return summary


def _sum_summaries(summaries: Sequence[Mapping]) -> dict:
    out: dict = {}
    for summary in summaries:
        for name, value in summary.items():
            if name == "steps":
                out["steps"] = out.get("steps", 0) + value
                continue
            slot = out.setdefault(name, {"kept": 0, "dropped": {}})
            slot["kept"] += value["kept"]
            for reason, n in value["dropped"].items():
                slot["dropped"][reason] = slot["dropped"].get(reason, 0) + n
    for name, value in out.items():
        if isinstance(value, dict) and name != "steps":
            tried = value["kept"] + sum(value["dropped"].values())
            value["kept_rate"] = value["kept"] / tried if tried else None
    return out

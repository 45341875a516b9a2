"""The demos stage: demonstrations in the canonical env, as a robomimic-layout HDF5 file.

Sources: the keyboard operator (``auginsert.demos.operator``: a person at the authors' keyboard,
headless, seeded), the scripted demonstrator (acts on the simulator's truth), keyboard
teleoperation by a person (``auginsert.demos.teleop``, same file format) or an external
robomimic-format file (validated). File layout: ``auginsert.dataset``. ``actions`` are the labels
``demos.labels`` names: the *commanded* actions (``key``: replay in the same env reproduces the
demo exactly) or the paper's measured eef deltas (``eef_delta``; the commands stay as
``key_actions``); the measured deltas are always kept as ``eef_delta_actions``.
"""

from __future__ import annotations

import collections
import logging
import pathlib

import h5py
import numpy as np

from auginsert import __version__, dataset
from auginsert.config import DemosConfig

log = logging.getLogger(__name__)


def env_args() -> dict:
    """``data.attrs["env_args"]``: how to rebuild the env (no wall-clock values)."""
    return {"env_name": "auginsert.env.InsertionEnv", "env_version": __version__, "type": "auginsert",
            "env_kwargs": {"image_size": 84, "horizon": 200}}  # fmt: skip


def run(cfg: DemosConfig, out: pathlib.Path) -> dict:
    """Write the demonstration file ``out``; returns a summary (also logged)."""
    from auginsert.demos.collect import split_train_valid  # the simulator (training reads the dataset without it)

    episodes, attempts = (_imported(cfg), {}) if cfg.source == "import" else _recorded(cfg)
    if cfg.labels == "eef_delta" and cfg.source != "import":
        episodes = [measured_labels(ep) for ep in episodes]
    keys = [ep["key"] for ep in episodes]
    masks = split_train_valid(keys, cfg.n_valid, np.random.default_rng([cfg.seed, 7]))
    total = dataset.write_dataset(out, episodes, env_args(), masks)
    steps = [len(ep["actions"]) for ep in episodes]
    summary = {"demos": len(keys), "train": len(masks["train"]), "valid": len(masks["valid"]), "samples": total,
               "steps_median": float(np.median(steps)), "steps_max": int(max(steps)), "source": cfg.source,
               "labels": cfg.labels, **attempts}  # fmt: skip
    log.info("demos: %s", summary)
    return summary


def measured_labels(episode: dict) -> dict:
    """The episode with the measured eef deltas as ``actions`` and the commands as ``key_actions``."""
    return {**episode, "actions": episode["eef_delta_actions"], "key_actions": episode["actions"]}


def _recorded(cfg: DemosConfig) -> tuple[list[dict], dict]:
    """Demos of the scripted or keyboard source, and their attempts: count, acceptance, discarded."""
    from auginsert.demos.collect import keyboard_demo, scripted_demo
    from auginsert.env import make_env

    record = keyboard_demo if cfg.source == "keyboard" else scripted_demo
    env = make_env(seed=cfg.seed, use_images=False, step_after_done=True)  # a demo's success tail
    episodes, failures, tried = [], collections.Counter(), 0
    for index in range(cfg.n_train + cfg.n_valid):
        episode, took = record(env, dataset.demo_key(index), cfg.seed, index)
        tried += took["attempts"]
        failures.update(took["failures"])
        if took["failures"]:
            log.info("demo %d needed %d attempts (failures: %s)", index, took["attempts"], took["failures"])
        episodes.append(episode)
    env.close()
    return episodes, {"attempts": tried, "acceptance_rate": round(len(episodes) / tried, 4),
                      "discarded": dict(sorted(failures.items()))}  # fmt: skip


def _imported(cfg: DemosConfig) -> list[dict]:
    """Demos of an external file, re-keyed ``demo_0..``; each needs the start it was recorded from."""
    path = pathlib.Path(cfg.import_path)
    keys = dataset.validate_demo_file(path)
    if len(keys) != cfg.n_train + cfg.n_valid:
        expected = cfg.n_train + cfg.n_valid
        raise dataset.DemoFileError(f"{path}: {len(keys)} demos, but demos.n_train + n_valid = {expected}")
    episodes = []
    with h5py.File(path, "r") as f:
        for i, key in enumerate(keys):
            group = f["data"][key]
            attrs = dataset.read_attrs(group) if "episode" in group.attrs else {}
            spec = attrs.get("episode", {})
            if "initial" not in spec:
                raise dataset.DemoFileError(f"{path}: data/{key} has no attrs['episode'] with the 'initial' condition "
                                       "(offset_m, split) needed to replay it")  # fmt: skip
            actions = group["actions"][()]
            states = group["states"][()] if "states" in group else np.zeros((len(actions), 0))
            ep = {"key": dataset.demo_key(i), "actions": actions, "states": states,
                  "attrs": {"episode": {**spec, "source": "import"}}}  # fmt: skip
            for extra in ("eef_delta_actions", "key_actions"):
                if extra in group:
                    ep[extra] = group[extra][()]
            episodes.append(ep)
    return episodes

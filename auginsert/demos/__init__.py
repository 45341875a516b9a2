"""The demos stage: demonstrations in the canonical env, as a robomimic-layout HDF5 file.

Sources: the scripted demonstrator (headless, seeded), keyboard teleoperation
(``auginsert.demos.teleop``, same file format) or an external robomimic-format file (validated).
File layout: ``auginsert.dataset``. Actions are the *commanded* actions (so replay in the same env
reproduces the demo exactly); the paper's measured eef deltas are kept as ``eef_delta_actions``.
"""

from __future__ import annotations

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

    episodes = _imported(cfg) if cfg.source == "import" else _scripted(cfg)
    keys = [ep["key"] for ep in episodes]
    masks = split_train_valid(keys, cfg.n_valid, np.random.default_rng([cfg.seed, 7]))
    total = dataset.write_dataset(out, episodes, env_args(), masks)
    steps = [len(ep["actions"]) for ep in episodes]
    summary = {"demos": len(keys), "train": len(masks["train"]), "valid": len(masks["valid"]), "samples": total,
               "steps_median": float(np.median(steps)), "steps_max": int(max(steps)), "source": cfg.source}  # fmt: skip
    log.info("demos: %s", summary)
    return summary


def _scripted(cfg: DemosConfig) -> list[dict]:
    from auginsert.demos.collect import scripted_demo
    from auginsert.env import make_env

    env = make_env(seed=cfg.seed, use_images=False)
    episodes = []
    for index in range(cfg.n_train + cfg.n_valid):
        episode, attempts = scripted_demo(env, dataset.demo_key(index), cfg.seed, index)
        if attempts["failures"]:
            log.info("demo %d needed %d attempts (failures: %s)", index, attempts["attempts"], attempts["failures"])
        episodes.append(episode)
    env.close()
    return episodes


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
            if "eef_delta_actions" in group:
                ep["eef_delta_actions"] = group["eef_delta_actions"][()]
            episodes.append(ep)
    return episodes

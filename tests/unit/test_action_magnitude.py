"""benchmarks/action_magnitude.py: the first executed action of trained heads on validation states."""

import importlib.util
import pathlib

import numpy as np
import yaml

from auginsert import train
from auginsert.config import TrainConfig
from auginsert.variations.catalog import load_catalog

ROOT = pathlib.Path(__file__).resolve().parents[2]
SPEC = importlib.util.spec_from_file_location("action_magnitude", ROOT / "benchmarks/action_magnitude.py")
action_magnitude = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(action_magnitude)
ENCODER = {"dim": 32, "heads": 4, "latents": 4, "latent_depth": 1, "head_hidden": [16, 8, 32, 16]}
HEADS = {"bc": {"type": "perceiver_bc", "actor_hidden": [32]},
         "act": {"type": "perceiver_act", "horizon": 4, "action_steps": 4, "cvae_layers": 1},
         "diffusion": {"type": "perceiver_diffusion", "horizon": 4, "action_steps": 2, "down_dims": [16, 32],
                       "groups": 4, "step_embed": 16, "obs_horizon": 2}}  # fmt: skip


def test_every_head_gives_its_first_executed_action_at_the_same_validation_rows(tiny_dataset, tmp_path):
    catalog = load_catalog(yaml.safe_load((ROOT / "config/config.yaml").read_text())["variations"])
    entries = [e for f in catalog.train_sets["noise"] for e in catalog.factors[f].entries("train")]
    labels = {}
    for name, head in HEADS.items():
        cfg = TrainConfig.from_dict({"modalities": "no_vision", "k": 0, "seed": 0, "steps": 2, "batch_size": 4,
                                     "lr": 1e-3, "eval_every": 2, "rollout_episodes": 0, "rollout_seed": 5,
                                     "rollout_envs": 1, "rollout_workers": 0, "model": {**ENCODER, **head},
                                     "precision": "fp32", "threads": 1})  # fmt: skip
        train.run(cfg, tiny_dataset, entries, tmp_path / name)
        pred, labels[name] = action_magnitude.first_actions(tmp_path / name / "checkpoint.pt", tiny_dataset, 16, 0)
        assert pred.shape == (16, 3) and np.isfinite(pred).all() and np.abs(pred).max() <= 1 + 1e-6
        row = action_magnitude.summary(pred)
        assert len(row["mean_abs"]) == 3 and 0 <= row["share_under_0.1"] <= 1
    # the same rows: the step t a head acts at carries the same label in every head's batch
    np.testing.assert_array_equal(labels["bc"], labels["act"])
    np.testing.assert_array_equal(labels["bc"], labels["diffusion"])

"""The picture helpers render real, non-blank images (the full galleries run in the workflow)."""

import pathlib

import numpy as np
import yaml

from auginsert.env import constants as const
from auginsert.env.gallery import free_view
from auginsert.variations.catalog import load_catalog
from auginsert.variations.gallery import instance_views

ROOT = pathlib.Path(__file__).resolve().parents[3]


def test_free_view_and_instance_views(env):
    env.clear_variations()
    env.reset()
    image = free_view(env, (60, 80), const.INSERTION_POINT, 0.5, 150.0, -25.0)
    assert image.shape == (60, 80, 3) and image.std() > 10
    catalog = load_catalog(yaml.safe_load((ROOT / "config/config.yaml").read_text())["variations"])
    views = instance_views(env, catalog, "scene_appearance", "eval", 0, seed=0)
    assert [v.shape for v in views] == [(84, 84, 3), (84, 84, 3), (84, 112, 3)]
    assert not np.array_equal(views[0], env.clear_variations() or env.reset()["left_wrist_rgb"])
    env.clear_variations()

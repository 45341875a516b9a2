"""Shared fixtures: one canonical env per test session (building the scene costs a few seconds) and
one tiny augmented dataset (2 + 1 scripted demos, 2 Sensor Noise copies each)."""

import os
import pathlib

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture(scope="session")
def env():
    """The canonical env with images (tests must not leave a different structure behind)."""
    from auginsert.env import make_env

    e = make_env(seed=0)
    yield e
    e.close()


@pytest.fixture(scope="session")
def env_noimg():
    """The canonical env without cameras, for physics-only tests."""
    from auginsert.env import make_env

    e = make_env(seed=0, use_images=False)
    yield e
    e.close()


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory) -> pathlib.Path:
    """``dataset.hdf5`` of the noise training set: 2 train + 1 valid scripted demos, 2 copies each."""
    import yaml

    from auginsert import augment, demos
    from auginsert.config import AugmentConfig, DemosConfig
    from auginsert.variations.catalog import load_catalog

    root = pathlib.Path(__file__).resolve().parents[1]
    catalog = load_catalog(yaml.safe_load((root / "config/config.yaml").read_text())["variations"])
    entries = [e for f in catalog.train_sets["noise"] for e in catalog.factors[f].entries("train")]
    out = tmp_path_factory.mktemp("tiny_dataset")
    demos.run(DemosConfig(source="scripted", seed=2, n_train=2, n_valid=1), out / "demos.hdf5")
    cfg = AugmentConfig(train_set="noise", entries=tuple(entries), copies=2, seed=3, max_attempts=4, shards=1)
    summary = augment.run_shard(cfg, out / "demos.hdf5", 0, out / "shard.hdf5")
    augment.merge([out / "shard.hdf5"], [summary], out / "dataset.hdf5", out / "summary.json")
    return out / "dataset.hdf5"

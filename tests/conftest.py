"""Shared fixtures: one canonical env per test session (building the scene costs a few seconds)."""

import os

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

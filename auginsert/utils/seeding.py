"""One seeded generator per episode, derived from (base seed, stage, demo index, copy index)."""

from __future__ import annotations

import numpy as np

# Fixed ids keep derived seeds stable if stages are added or renamed in code.
STAGE_IDS = {"demos": 1, "augment": 2, "train": 3, "evaluate": 4, "gallery": 5, "check": 6, "operator": 7}


def episode_seed(base_seed: int, stage: str, demo: int, copy: int = 0) -> np.random.SeedSequence:
    """The SeedSequence of one episode; independent streams for every (stage, demo, copy)."""
    if stage not in STAGE_IDS:
        raise KeyError(f"unknown stage {stage!r}; known: {sorted(STAGE_IDS)}")
    if min(base_seed, demo, copy) < 0:
        raise ValueError(f"seed, demo and copy must be >= 0, got {(base_seed, demo, copy)}")
    return np.random.SeedSequence([base_seed, STAGE_IDS[stage], demo, copy])


def episode_rng(base_seed: int, stage: str, demo: int, copy: int = 0) -> np.random.Generator:
    """A generator for one episode (never the global NumPy or torch RNG)."""
    return np.random.default_rng(episode_seed(base_seed, stage, demo, copy))

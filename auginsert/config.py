"""Stage configs: frozen dataclasses filled strictly from the resolved config slice of each rule.

The workflow resolves the ``scale`` preset before a rule sees its slice, so these hold plain
values. ``from_dict`` rejects unknown keys and names the allowed ones; ``__post_init__`` checks
ranges and says what is allowed.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from auginsert.utils.params import params_from_dict


@dataclasses.dataclass(frozen=True)
class DemosConfig:
    """The demos stage.

    Attributes:
        source: ``scripted`` (the headless demonstrator) or ``import`` (an external file).
        seed: base seed of the demonstrations (authors: 20242025).
        n_train: training demonstrations (paper: 50).
        n_valid: validation demonstrations (paper: 7), split off with a seeded draw.
        import_path: robomimic-format HDF5 file when ``source`` is ``import``.
    """

    source: str
    seed: int
    n_train: int
    n_valid: int
    import_path: str | None = None

    def __post_init__(self) -> None:
        if self.source not in ("scripted", "import"):
            raise ValueError(f"demos.source must be 'scripted' or 'import', got {self.source!r}")
        if self.source == "import" and not self.import_path:
            raise ValueError("demos.import_path is required when demos.source is 'import'")
        if self.n_train < 1 or self.n_valid < 0:
            raise ValueError(f"demos.n_train must be >= 1 and n_valid >= 0, got {self.n_train}, {self.n_valid}")

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> DemosConfig:
        """Strict construction (unknown keys raise)."""
        return params_from_dict(cls, values, where="demos")


@dataclasses.dataclass(frozen=True)
class AugmentConfig:
    """The augment stage for one training set.

    Attributes:
        train_set: name of the training variation set (``variations.train_sets``).
        entries: its variation entries (resolved from the catalog, so a rule reruns when they change).
        copies: augmented replays stored per demo (T; paper: 12).
        seed: base seed of the replays (authors: 12345678).
        max_attempts: replay attempts allowed per demo for its T copies, canonical excluded.
        shards: number of parallel jobs the demos are split over.
    """

    train_set: str
    entries: tuple[Mapping, ...]
    copies: int
    seed: int
    max_attempts: int
    shards: int

    def __post_init__(self) -> None:
        if self.copies < 0:
            raise ValueError(f"augment.copies must be >= 0, got {self.copies}")
        if self.max_attempts < self.copies:
            raise ValueError(f"augment.max_attempts ({self.max_attempts}) must be >= copies ({self.copies})")
        if self.shards < 1:
            raise ValueError(f"augment.shards must be >= 1, got {self.shards}")

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> AugmentConfig:
        """Strict construction (unknown keys raise)."""
        return params_from_dict(cls, values, where="augment")

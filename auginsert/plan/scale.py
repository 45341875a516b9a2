"""One entry of ``scales``, typed."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any


@dataclasses.dataclass(frozen=True)
class Scale:
    """One entry of ``scales``: the size of every stage (``workflow/schemas/config.schema.yaml``
    documents each field; ``config/README.md`` too)."""

    demonstrator_episodes: int
    n_train_demos: int
    n_valid_demos: int
    copies: int
    shards: int
    train_steps: int
    batch_size: int
    lr: float
    eval_every: int
    rollout_episodes: int
    train_seeds: tuple[int, ...]
    eval_episodes: int
    runtime_min: Mapping[str, int]
    model: Mapping[str, Any]
    experiments: Mapping[str, Any]
    heads: Mapping[str, Any] = dataclasses.field(default_factory=dict)

"""One benchmark run's settings."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping


@dataclasses.dataclass(frozen=True)
class BenchmarkConfig:
    """One benchmark run: the policy and the episodes it meets."""

    policy: str  # package.module:factory ("" with policy_cmd)
    kwargs: Mapping = dataclasses.field(default_factory=dict)
    policy_cmd: str = ""  # instead of policy: a command serving it from its own process (auginsert.benchmark.remote)
    name: str = ""  # default: the factory's name
    modalities: str = ""  # default: the policy's attribute, else full
    privileged: bool = False  # declared by the caller; a policy whose attribute says so needs it
    conditions: tuple[str, ...] = ()  # default: every evaluation condition of the catalog
    episodes: int = 50
    seed: int = 20262027  # the evaluation seed of every model of the workflow
    envs: int = 10
    workers: int = 0
    out_of_range: str = "clip"  # an action beyond [-1, 1]: clip (as the env does) and count, or refuse
    timeout_s: float | None = 60.0  # the longest one call of the policy may take
    videos: int = 0  # the first episodes of each condition as GIFs (auginsert.evaluate.video), under videos/
    video_every: int = 2

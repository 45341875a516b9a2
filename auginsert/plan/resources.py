"""What one job of a stage asks a scheduler for (Slurm: memory, wall time, cores, a GPU)."""

from __future__ import annotations

from auginsert.plan.resolve import Plan


def resources(plan: Plan, stage: str) -> dict:
    """What one job of ``stage`` (``train``, ``evaluate``) asks a scheduler for: memory (MB), wall
    time (minutes, the scale's ``runtime_min``), cores and, for training, a GPU unless
    ``train.device`` is ``cpu``. Every rule of the stage (train_policy, train_policy_head, ...)
    takes this one mapping, so a new rule of a stage cannot miss it; local runs count ``gpu``
    only against ``--resources gpu=N`` and ignore the rest."""
    if stage not in ("train", "evaluate"):
        raise ValueError(f"resources: no job resources for stage {stage!r}; known: ['train', 'evaluate']")
    runtime = plan.sizes.runtime_min[stage]
    if stage == "train":
        t = plan.config["train"]
        # torch threads (and the replay sampler) + one core for the rollout envs + their workers
        return {"mem_mb": 6000, "runtime": runtime, "cpus_per_task": t["threads"] + 1 + t["rollout_workers"],
                "gpu": 0 if t["device"] == "cpu" else 1}  # fmt: skip
    e = plan.config["evaluate"]
    # max RSS 5.4 GB for a job of every condition (laptop, 10 envs, 8 conditions: the envs keep
    # every compiled structure); one condition: 3 GB
    return {"mem_mb": 7000 if e["job"] == "model" else 3000, "runtime": runtime,
            "cpus_per_task": e["threads"] + e["workers"]}  # fmt: skip

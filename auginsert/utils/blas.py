"""numpy's BLAS at one thread in every process that simulates: the same episode however it is launched.

The simulation's linear algebra (robosuite's operational-space controller, the env's kinematics)
runs on numpy's BLAS, whose results round differently with the number of threads that split a
product, and a contact rollout turns a last-bit difference into another episode: the same ACT
weights on 20 selection episodes succeeded in 11 with numpy's default (a thread per core) and in
10 with one thread (docs/measurements/heads_keyboard/README.md). Snakemake sets ``OPENBLAS_NUM_THREADS``
to a job's threads, a plain ``python`` process does not; these matrices are 6 x 7, so one thread
costs nothing. Every :class:`auginsert.env.insertion.InsertionEnv` calls it when built (~3 ms), so
every process that simulates (demos, augment, training's and evaluation's rollouts, rollout workers,
benchmarks) is covered; torch's own threads stay the job's ``threads``.
"""

from __future__ import annotations

import threadpoolctl


def single_threaded_blas() -> None:
    """Limit every BLAS pool loaded in this process to one thread (idempotent; for the process's life)."""
    threadpoolctl.threadpool_limits(limits=1, user_api="blas")

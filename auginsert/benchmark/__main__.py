"""Benchmark a policy on the held-out conditions (the protocol: ``auginsert.benchmark``'s docstring).

    python -m auginsert.benchmark (--policy mypkg.policies:make_policy | --policy-cmd "COMMAND")
        [--kwargs '{"checkpoint": "x.pt"}'] [--name mine] [--modalities full] [--privileged]
        [--conditions all | canonical grasp_pose ...] [--episodes 50] [--envs 10] [--workers 0]
        [--out-of-range clip|refuse] [--timeout-s 60] [--videos 0] [--config config/config.yaml]
        [--out results/benchmark/NAME]

``--policy-cmd`` runs a policy in its own process and environment (``policy_server.py``, numpy
and the standard library only; docs/benchmark.md). Writes the evaluation tables,
success/summary/gaps CSVs, ``summary.md`` and ``benchmark.png`` under ``--out`` (refused if it
already holds tables, unless ``--overwrite``; a failed run leaves its finished conditions in
``<out>.partial``, which the rerun keeps); logs a line per finished condition and, within a
condition, one a minute. Exit status 2 with one line naming the problem for bad input (a policy
that does not import, a wrong action, an unknown condition, a policy that hangs past the timeout
or whose process ends, a rollout worker that died).
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import pathlib
import sys

import yaml

from auginsert.benchmark import OUT_OF_RANGE, BenchmarkConfig, PolicyError, run
from auginsert.rollout import RolloutError

SINGLE_THREAD = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")  # read at import: set them before starting Python


def main(argv: list[str] | None = None, prog: str = "python -m auginsert.benchmark") -> int:
    parser = argparse.ArgumentParser(prog=prog, description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    which = parser.add_mutually_exclusive_group(required=True)
    which.add_argument("--policy", default="", help="package.module:factory")
    which.add_argument(
        "--policy-cmd", default="", help="a shell command serving the policy from its own process (policy_server.py)"
    )
    parser.add_argument("--kwargs", default="{}", help="the factory's keyword arguments, as JSON")
    parser.add_argument("--name", default="", help="its name in the tables (default: the factory's)")
    parser.add_argument("--modalities", default="", help="the observation keys it gets (default: full)")
    parser.add_argument(
        "--privileged",
        action="store_true",
        help="also give it the simulator's state (required by a policy declaring privileged = True)",
    )
    parser.add_argument("--conditions", nargs="+", default=["all"], help="'all' or evaluation conditions")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--envs", type=int, default=10, help="envs stepped in lockstep (the policy's batch)")
    parser.add_argument("--workers", type=int, default=0, help="processes holding the envs")
    parser.add_argument(
        "--out-of-range",
        choices=OUT_OF_RANGE,
        default="clip",
        help="an action beyond [-1, 1]: clip it as the env does and count it, or stop with an error",
    )
    parser.add_argument("--timeout-s", type=float, default=60.0, help="the longest one policy call may take (0: none)")
    parser.add_argument("--videos", type=int, default=0, help="the first N episodes of each condition as GIFs")
    parser.add_argument("--seed", type=int, help="episode seed (default: the workflow's evaluate.seed)")
    parser.add_argument("--config", type=pathlib.Path, default=pathlib.Path("config/config.yaml"),
                        help="its variations section gives the conditions")  # fmt: skip
    parser.add_argument("--out", type=pathlib.Path, help="default: results/benchmark/<name>")
    parser.add_argument("--overwrite", action="store_true", help="replace the tables already in --out")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    from auginsert.utils.logs import quiet_robosuite

    quiet_robosuite()
    logging.getLogger("robosuite_logs").setLevel(logging.WARNING)  # its controller-loading lines, per env
    threads = {k: os.environ.get(k) for k in SINGLE_THREAD}
    if any(v != "1" for v in threads.values()):  # the reset's IK solve and a torch forward sum in another order
        logging.getLogger("auginsert.benchmark").warning(
            "%s: the rows equal the workflow's evaluation tables byte for byte only single-threaded, as its jobs "
            "run (%s); otherwise the same episodes with float-level differences",
            threads, " ".join(f"{k}=1" for k in SINGLE_THREAD))  # fmt: skip
    try:
        kwargs = json.loads(args.kwargs)
        if not isinstance(kwargs, dict):
            raise ValueError(f"--kwargs must be a JSON object, not {type(kwargs).__name__}")
        if not args.config.is_file():
            raise ValueError(f"--config {args.config}: no such file (its variations section gives the conditions)")
        config = yaml.safe_load(args.config.read_text())
        conditions = () if args.conditions == ["all"] else tuple(args.conditions)
        seed = args.seed if args.seed is not None else int(config["evaluate"]["seed"])
        cfg = BenchmarkConfig(policy=args.policy, policy_cmd=args.policy_cmd, kwargs=kwargs, name=args.name,
                              modalities=args.modalities,
                              privileged=args.privileged, conditions=conditions, episodes=args.episodes,
                              seed=seed, envs=args.envs, workers=args.workers, out_of_range=args.out_of_range,
                              timeout_s=args.timeout_s or None, videos=args.videos)  # fmt: skip
        name = args.name or (args.policy.rpartition(":")[2] if args.policy else "remote")
        out = args.out or pathlib.Path("results/benchmark") / name
        run(cfg, config["variations"], out, overwrite=args.overwrite)
    except (PolicyError, RolloutError, ValueError, FileExistsError, json.JSONDecodeError) as err:
        print(f"benchmark: {err}", file=sys.stderr)
        return 2
    print((out / "summary.md").read_text())
    print(f"tables, summary.md and benchmark.png in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

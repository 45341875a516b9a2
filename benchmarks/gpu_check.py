"""The GPU check of issue 18: the paper model's training speed on a device, a short training on a real
augmented dataset there, and its checkpoint evaluated back on a CPU-only machine.

    python benchmarks/gpu_check.py train DATASET OUT [--device cuda] [--steps 300] [--bench-steps 20]
    python benchmarks/gpu_check.py verify OUT DATASET [--episodes 4]     # afterwards, on the CPU

``train`` needs only torch, h5py, NumPy and this package's model and training code (no simulator,
tqdm or PyYAML), so it runs on a bare GPU node with its own Python and CUDA torch. It writes
``OUT/gpu_check.json`` and ``OUT/train/checkpoint.pt``:

1. throughput: the paper's model (``perceiver_bc`` defaults, 6.78 M parameters) at batch 128 with
   the run's own training step (``Trainer.train_step``: replay sampler, uint8 images to the device,
   bf16 autocast where native, fused AdamW), ``--rounds`` interleaved blocks of ``--bench-steps``
   steps after a warm-up, the best block of each kind; samples/s, the projected time of the
   paper's 25,000 steps (training only: the selection rollouts run on the CPU), and the fraction
   of step time spent waiting for data (1 - the rate with the sampler / the rate with one batch
   already on the device; beside it the sampler's own time per batch);
2. training: ``--steps`` steps of ``auginsert.train.run`` on DATASET (the workflow's code path,
   without selection rollouts: the last round's weights are kept), its validation losses, and the
   policy's actions on the first 256 validation steps, computed on the device in fp32 (TF32
   convolutions off) and in the run's precision.

``verify`` loads that checkpoint on the CPU, recomputes the actions from DATASET and compares them
(exit status 1 beyond the tolerance of the precision), and with ``--episodes`` rolls it out in
canonical episodes on the CPU (this needs the simulator). DATASET: any ``results/augment/<set>/
dataset.hdf5``, e.g. ``snakemake --cores 2 --config scale=smoke results/augment/none/dataset.hdf5``.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import platform
import sys
import time

import numpy as np
import torch

from auginsert import train
from auginsert.config import TrainConfig
from auginsert.models import load_policy
from auginsert.train.data import ReplayData
from auginsert.train.loop import Trainer
from auginsert.utils import device as devices
from auginsert.utils.digest import file_sha256

PAPER_STEPS = 25_000
TOLERANCE = {"fp32": 1e-4, "run": 6e-2}  # max |action| difference device vs CPU: fp32 order of sums; bf16


def _cfg(args, steps: int, rollout_episodes: int = 0) -> TrainConfig:
    return TrainConfig(
        modalities="full", k=args.k, seed=0, steps=steps, batch_size=args.batch, lr=1e-4,
        eval_every=max(1, steps // 2), rollout_episodes=rollout_episodes, rollout_seed=20252025, rollout_envs=1,
        rollout_workers=0, model={"type": "perceiver_bc", **json.loads(args.model)}, precision=args.precision,
        threads=args.threads, device=args.device,
    )  # fmt: skip


def _timed(trainer: Trainer, steps: int, step) -> float:
    """Steps per second of ``step()`` (the device finishes every step before the clock stops)."""
    sync = torch.cuda.synchronize if trainer.device.type == "cuda" else lambda: None
    sync()
    start = time.perf_counter()
    for _ in range(steps):
        step()
    sync()
    return steps / (time.perf_counter() - start)


def throughput(args) -> dict:
    """Part 1: samples/s of the training step with the sampler and with a batch held on the device."""
    trainer = Trainer(_cfg(args, PAPER_STEPS), args.dataset, [])
    fixed = trainer.inputs(*trainer.data.batch(np.random.default_rng(1), args.batch))
    _timed(trainer, 5, trainer.train_step)  # warm-up: kernels, allocator, first autocast casts
    rates: dict[str, list[float]] = {"with_data": [], "held": []}
    for _ in range(args.rounds):  # interleaved, best block of each: a shared machine's load drifts
        rates["with_data"].append(_timed(trainer, args.bench_steps, trainer.train_step))
        rates["held"].append(_timed(trainer, args.bench_steps, lambda: trainer.optimize(*fixed)))
    with_data, held = max(rates["with_data"]), max(rates["held"])
    sample_rng = np.random.default_rng(2)
    start = time.perf_counter()
    for _ in range(args.bench_steps):
        trainer.data.batch(sample_rng, args.batch)
    sampler_ms = 1e3 * (time.perf_counter() - start) / args.bench_steps
    return {
        "batch": args.batch, "bf16": trainer.bf16, "steps_per_s": with_data, "samples_per_s": with_data * args.batch,
        "samples_per_s_batch_on_device": held * args.batch, "data_wait_fraction": max(0.0, 1 - with_data / held),
        "sampler_ms_per_batch": sampler_ms, "sampler_fraction_of_step": sampler_ms * with_data / 1e3,
        "projected_paper_training_h": PAPER_STEPS / with_data / 3600,
        "blocks_steps_per_s": {k: [round(r, 3) for r in v] for k, v in rates.items()},
    }  # fmt: skip


def _actions(checkpoint: pathlib.Path, dataset: pathlib.Path, device: torch.device) -> dict[str, np.ndarray]:
    """The checkpoint's actions on the first 256 validation steps, in fp32 and in the run's precision."""
    obs, _, _ = next(ReplayData(dataset, "valid", 0, ("left_wrist_rgb", "right_wrist_rgb", "ft_history", "proprio"))
                  .ordered(256))  # fmt: skip
    precision = torch.load(checkpoint, map_location="cpu", weights_only=False)["config"]["precision"]
    tf32 = torch.backends.cudnn.allow_tf32
    torch.backends.cudnn.allow_tf32 = False  # fp32 means fp32 here: cuDNN convolutions default to TF32
    try:
        fp32 = load_policy(checkpoint, "fp32", device)[0](obs)
    finally:
        torch.backends.cudnn.allow_tf32 = tf32
    return {"fp32": fp32, "run": load_policy(checkpoint, precision, device)[0](obs)}


def run_check(args) -> dict:
    """``train``: parts 1 and 2 on ``args.device``; writes OUT/gpu_check.json and OUT/actions.npz."""
    args.out.mkdir(parents=True, exist_ok=True)
    device = devices.resolve_device(args.device, "--device")
    report = {**devices.record(device), "python": platform.python_version(), "dataset": str(args.dataset),
              "dataset_sha256": file_sha256(args.dataset), "throughput": throughput(args)}  # fmt: skip
    report["description"] = devices.describe(device)  # after the trainer set its torch threads
    start = time.perf_counter()
    train.run(_cfg(args, args.steps), args.dataset, [], args.out / "train")
    rows = [json.loads(line) for line in (args.out / "train/metrics.jsonl").read_text().splitlines()]
    report["training"] = {"steps": args.steps, "wall_s": time.perf_counter() - start,
                          "curve": [p for row in rows for p in row["curve"]]}  # fmt: skip
    actions = _actions(args.out / "train/checkpoint.pt", args.dataset, device)
    np.savez(args.out / "actions.npz", **actions)
    (args.out / "gpu_check.json").write_text(json.dumps(report, indent=1) + "\n")
    return report


def verify(args) -> dict:
    """``verify``: the checkpoint on the CPU gives the device's actions; optional CPU rollouts."""
    report = json.loads((args.out / "gpu_check.json").read_text())
    if file_sha256(args.dataset) != report["dataset_sha256"]:
        raise SystemExit(f"{args.dataset} is not the dataset the check trained on ({report['dataset']})")
    here = _actions(args.out / "train/checkpoint.pt", args.dataset, torch.device("cpu"))
    there = np.load(args.out / "actions.npz")
    diff = {name: float(np.abs(here[name] - there[name]).max()) for name in here}
    result = {"trained_on": report["description"], "max_abs_action_diff": diff,
              "within_tolerance": all(diff[n] <= TOLERANCE[n] for n in diff)}  # fmt: skip
    if args.episodes:
        from auginsert.rollout import RolloutRunner, plan_episodes
        from auginsert.variations.base import VariationSet

        policy, _ = load_policy(args.out / "train/checkpoint.pt", "auto", "cpu")
        plan = plan_episodes(VariationSet("canonical", ()), 20262027, "evaluate", args.episodes)
        runner = RolloutRunner([], min(args.episodes, 4), 0, use_images=True)
        try:
            results = runner.run(policy, plan)
        finally:
            runner.close()
        result["cpu_rollouts"] = {"episodes": len(results), "successes": sum(bool(r["success"]) for r in results),
                                  "steps": [r["steps"] for r in results]}  # fmt: skip
    (args.out / "verify.json").write_text(json.dumps(result, indent=1) + "\n")
    return result


def main(argv: list[str] | None = None) -> int:
    """Parse arguments, run ``train`` or ``verify``, print the JSON result."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("train", help="on the device: throughput and a short training")
    run.add_argument("dataset", type=pathlib.Path)
    run.add_argument("out", type=pathlib.Path)
    run.add_argument("--device", default="cuda", choices=devices.DEVICES)
    run.add_argument("--steps", type=int, default=300, help="training steps of part 2")
    run.add_argument("--bench-steps", type=int, default=20, help="timed steps per block of part 1")
    run.add_argument("--rounds", type=int, default=3, help="blocks of part 1, each way, interleaved")
    run.add_argument("--batch", type=int, default=128)
    run.add_argument("--k", type=int, default=0, help="augmented copies per demo sampled (<= those stored)")
    run.add_argument("--precision", default="auto", choices=("auto", "bf16", "fp32"))
    run.add_argument("--threads", type=int, default=4, help="torch CPU threads")
    run.add_argument("--model", default="{}", help="JSON fields over the paper model, e.g. '{\"dim\": 64}'")
    check = sub.add_parser("verify", help="on a CPU: the checkpoint's actions match the device's")
    check.add_argument("out", type=pathlib.Path)
    check.add_argument("dataset", type=pathlib.Path)
    check.add_argument("--episodes", type=int, default=0, help="canonical CPU rollouts (needs the simulator)")
    args = parser.parse_args(argv)
    result = run_check(args) if args.command == "train" else verify(args)
    print(json.dumps(result, indent=1))
    return 0 if result.get("within_tolerance", True) else 1


if __name__ == "__main__":
    sys.exit(main())

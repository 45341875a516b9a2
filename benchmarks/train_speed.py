"""Benchmark: our training step against a plain fp32 PyTorch reference of the same model, and the
policy-rollout throughput, in one run on this machine.

    .venv/bin/python benchmarks/train_speed.py [--batch 128] [--steps 10] [--episodes 16] [--side-by-side]

Training: the authors' full model (6.78 M parameters), batch of real-shaped random inputs,
forward + backward + optimizer step, 2 threads. Ours = bf16 autocast (where the CPU has AMX or
AVX512-bf16) + fused AdamW; reference = fp32 + default AdamW. Rollouts: ``--envs`` envs in
lockstep over ``--workers`` processes, one batched forward per step, canonical episodes.
``--side-by-side`` also times two 1-thread trainings running at once in two processes (how the
workflow runs trainings on 2 cores, ``train.threads: 1``) against one 2-thread training.
Targets (issue 5): >= 300 samples/s and >= 1.7x the reference at batch 128; >= 150 policy steps/s.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import json
import multiprocessing
import time

import numpy as np
import torch

from auginsert.models import InputScaling, build_model, input_keys
from auginsert.models.policy import bf16_supported


def _batch(n: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    return {
        "left_wrist_rgb": rng.integers(0, 256, (n, 84, 84, 3), dtype=np.uint8),
        "right_wrist_rgb": rng.integers(0, 256, (n, 84, 84, 3), dtype=np.uint8),
        "ft_history": rng.normal(0, 20, (n, 32, 12)).astype(np.float32),
        "proprio": rng.normal(0, 0.3, (n, 14)).astype(np.float32),
    }


def samples_per_s(batch: int, steps: int, bf16: bool, fused: bool, model_fields: dict | None = None) -> float:
    """Training throughput of the full model (``model_fields`` override the paper's architecture)."""
    torch.manual_seed(0)
    model = build_model({"type": "perceiver_bc", **(model_fields or {})})
    opt = (
        torch.optim.AdamW(model.parameters(), lr=1e-4, fused=fused)
        if fused
        else torch.optim.AdamW(model.parameters(), lr=1e-4)
    )
    keys, scaling = input_keys("full"), InputScaling()
    raw, target = _batch(batch), torch.zeros(batch, 3)

    def step() -> None:
        obs = scaling(raw, keys)
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
            pred = model(obs)
        loss = torch.nn.functional.mse_loss(pred.float(), target)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()

    for _ in range(3):
        step()
    start = time.perf_counter()
    for _ in range(steps):
        step()
    return batch * steps / (time.perf_counter() - start)


def _one_thread_samples_per_s(batch: int, steps: int) -> float:
    torch.set_num_threads(1)
    return samples_per_s(batch, steps, bf16=bf16_supported(), fused=True)


def side_by_side_samples_per_s(batch: int, steps: int, jobs: int = 2) -> float:
    """Summed throughput of ``jobs`` 1-thread trainings running at once, one process each."""
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(jobs, mp_context=ctx) as pool:
        return sum(pool.map(_one_thread_samples_per_s, [batch] * jobs, [steps] * jobs))


def rollout_steps_per_s(envs: int, workers: int, episodes: int) -> float:
    """Policy steps per second of batched rollouts of the (untrained) full model."""
    from auginsert.train.rollout import RolloutRunner, plan_episodes
    from auginsert.variations.base import VariationSet

    model = build_model({"type": "perceiver_bc"}).eval()
    keys, scaling, bf16 = input_keys("full"), InputScaling(), bf16_supported()

    @torch.no_grad()
    def policy(obs):
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
            return model(scaling(obs, keys)).float().numpy()

    runner = RolloutRunner([], envs, workers, use_images=True)
    plan = plan_episodes(VariationSet("canonical", ()), 0, "evaluate", episodes)
    runner.run(policy, plan[: max(1, envs)])  # warm-up: worker start-up and first renders
    start = time.perf_counter()
    results = runner.run(policy, plan)
    elapsed = time.perf_counter() - start
    runner.close()
    return sum(r["steps"] for r in results) / elapsed


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--batch", type=int, default=128)
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--episodes", type=int, default=16)
    parser.add_argument("--envs", type=int, default=16)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--side-by-side", action="store_true", help="also time two 1-thread trainings at once")
    parser.add_argument("--variant", action="append", default=[], metavar="JSON",
                        help='also time a variant of the model, e.g. \'{"latent_depth": 2}\' (repeatable)')  # fmt: skip
    args = parser.parse_args()
    torch.set_num_threads(2)
    ours = samples_per_s(args.batch, args.steps, bf16=bf16_supported(), fused=True)
    ref = samples_per_s(args.batch, args.steps, bf16=False, fused=False)
    print(f"training, batch {args.batch}, 2 threads: ours {ours:.0f} samples/s (bf16={bf16_supported()}, fused AdamW), "
          f"fp32 reference {ref:.0f} samples/s, ratio {ours / ref:.2f}x")  # fmt: skip
    if args.side_by_side:
        rate = side_by_side_samples_per_s(args.batch, args.steps)
        print(f"two 1-thread trainings side by side: {rate:.0f} samples/s together ({rate / ours:.2f}x one 2-thread)")
    for variant in args.variant:
        fields = json.loads(variant)
        rate = samples_per_s(args.batch, args.steps, bf16=bf16_supported(), fused=True, model_fields=fields)
        print(f"variant {fields}: {rate:.0f} samples/s ({rate / ours:.2f}x the paper's model, same run)")
    rate = rollout_steps_per_s(args.envs, args.workers, args.episodes)
    print(f"rollouts: {rate:.0f} policy steps/s ({args.envs} envs in lockstep, {args.workers} worker processes)")


if __name__ == "__main__":
    main()

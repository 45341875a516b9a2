"""Benchmark: our training step against a plain fp32 PyTorch reference of the same model and against
the previous version of ours, where the step's time goes, and the policy-rollout throughput, in one
run on this machine.

    .venv/bin/python benchmarks/train_speed.py [--batch 128] [--steps 10] [--episodes 16] [--side-by-side]
        [--model JSON] [--variant JSON ...]

Training: the authors' full model (6.78 M parameters; ``--model`` changes its fields for every
timing below, e.g. the laptop scale's ``'{"dim": 192, "latent_depth": 2}'``), batch of real-shaped random inputs,
forward + backward + optimizer step, 2 threads (``--threads``). Ours = bf16 autocast (where the
CPU has AMX or AVX512-bf16) + fused AdamW + attention on torch's math backend + the patch
embedding as one matrix product; previous = the same before issue 20 (torch's default attention
backend, flash, and the patch embedding as a conv); reference = fp32 + default AdamW + the
previous model code. The breakdown times the step's phases (input scaling, forward, backward,
optimizer) and lists the operators with the most self time (torch's profiler). Rollouts: ``--envs`` envs in
lockstep over ``--workers`` processes, one batched forward per step, canonical episodes.
``--side-by-side`` also times two 1-thread trainings running at once in two processes (how the
workflow runs trainings on 2 cores, ``train.threads: 1``) against one 2-thread training.
Targets (issue 5): >= 300 samples/s and >= 1.7x the reference at batch 128; >= 150 policy steps/s.

``--head TYPE`` times a registered policy head instead, training at batch 64, 128 and ``--batch``
(``perceiver_diffusion``, ``perceiver_act``: the encoder with ``--model``'s fields): its own
training loss on (batch, horizon, 3) action chunks, and rollouts through its chunking policy (a
diffusion head samples a chunk with its DDIM inference steps every ``action_steps`` steps; ACT
decodes a chunk every step and ensembles). The previous-code and fp32-reference comparisons are
of the BC model's history, so with a head the baseline in the same run is ``perceiver_bc`` with
the same encoder fields instead, and ``--variant`` gives the head's own fields (each timed at ``--batch``
with its rollouts), e.g. ``'{"down_dims": [256, 512, 1024], "step_embed": 256}'``.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import contextlib
import json
import multiprocessing
import time

import numpy as np
import torch

from auginsert.modalities import input_keys
from auginsert.models import InputScaling, build_model, perceiver
from auginsert.models.head import traits_of
from auginsert.models.policy import make_policy
from auginsert.utils.device import bf16_supported

BC = "perceiver_bc"


def _batch(n: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    return {
        "left_wrist_rgb": rng.integers(0, 256, (n, 84, 84, 3), dtype=np.uint8),
        "right_wrist_rgb": rng.integers(0, 256, (n, 84, 84, 3), dtype=np.uint8),
        "ft_history": rng.normal(0, 20, (n, 32, 12)).astype(np.float32),
        "proprio": rng.normal(0, 0.3, (n, 14)).astype(np.float32),
    }


@contextlib.contextmanager
def previous_model_code():
    """The model's code before issue 20: torch's default attention backend, the patch conv."""
    kernel, embed = perceiver.sdpa_kernel, perceiver.PerceiverBC.embed_patches
    perceiver.sdpa_kernel = lambda *_: contextlib.nullcontext()
    perceiver.PerceiverBC.embed_patches = lambda self, image: self.patch_embed(image).flatten(2).transpose(1, 2)
    try:
        yield
    finally:
        perceiver.sdpa_kernel, perceiver.PerceiverBC.embed_patches = kernel, embed


def _training_step(batch: int, bf16: bool, fused: bool, model_fields: dict | None = None, clock=None):
    """A closure running one training step; ``clock(phase)`` is called after each phase when given."""
    torch.manual_seed(0)
    model = build_model({"type": BC, **(model_fields or {})})
    opt = (
        torch.optim.AdamW(model.parameters(), lr=1e-4, fused=fused)
        if fused
        else torch.optim.AdamW(model.parameters(), lr=1e-4)
    )
    keys, scaling = input_keys("full"), InputScaling()
    chunked = traits_of(model).chunked  # a head's own loss on (B, horizon, 3) chunks
    raw = _batch(batch)
    target = torch.rand(batch, model.cfg.horizon, 3) * 2 - 1 if chunked else torch.zeros(batch, 3)
    tick = clock or (lambda _: None)

    def step() -> None:
        obs = scaling(raw, keys)
        tick("input scaling")
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16):
            if chunked:
                loss = model.training_loss(obs, target).float()
            else:
                loss = torch.nn.functional.mse_loss(model(obs).float(), target)
        tick("forward")
        opt.zero_grad(set_to_none=True)
        loss.backward()
        tick("backward")
        opt.step()
        tick("optimizer")

    return step


def samples_per_s(
    batch: int, steps: int, bf16: bool, fused: bool, model_fields: dict | None = None, previous: bool = False
) -> float:
    """Training throughput of the full model (``model_fields`` override the paper's architecture;
    ``previous``: the model code before issue 20)."""
    with previous_model_code() if previous else contextlib.nullcontext():
        step = _training_step(batch, bf16, fused, model_fields)
        for _ in range(3):
            step()
        start = time.perf_counter()
        for _ in range(steps):
            step()
        return batch * steps / (time.perf_counter() - start)


def breakdown(
    batch: int, steps: int, top: int = 8, model_fields: dict | None = None
) -> tuple[dict[str, float], list[tuple[str, float]]]:
    """(ms per step of each phase, [(operator, ms per step)] of the ``top`` operators by self time)."""
    phases: dict[str, float] = {}
    last, timing = [0.0], [True]

    def clock(phase: str) -> None:
        if not timing[0]:
            return
        now = time.perf_counter()
        phases[phase] = phases.get(phase, 0.0) + now - last[0]
        last[0] = now

    step = _training_step(batch, bf16_supported(), True, model_fields, clock=clock)
    for _ in range(3):
        last[0] = time.perf_counter()
        step()
    phases.clear()
    for _ in range(steps):  # phases unprofiled (the profiler slows small operators)
        last[0] = time.perf_counter()
        step()
    timing[0] = False
    with torch.profiler.profile(activities=[torch.profiler.ProfilerActivity.CPU]) as prof:
        for _ in range(steps):
            step()
    ops = sorted(prof.key_averages(), key=lambda e: e.self_cpu_time_total, reverse=True)[:top]
    return (
        {k: 1e3 * v / steps for k, v in phases.items()},
        [(e.key, e.self_cpu_time_total / 1e3 / steps) for e in ops],
    )


def _one_thread_samples_per_s(batch: int, steps: int, model_fields: dict | None) -> float:
    torch.set_num_threads(1)
    return samples_per_s(batch, steps, bf16=bf16_supported(), fused=True, model_fields=model_fields)


def side_by_side_samples_per_s(batch: int, steps: int, jobs: int = 2, model_fields: dict | None = None) -> float:
    """Summed throughput of ``jobs`` 1-thread trainings running at once, one process each."""
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(jobs, mp_context=ctx) as pool:
        return sum(pool.map(_one_thread_samples_per_s, [batch] * jobs, [steps] * jobs, [model_fields] * jobs))


def rollout_steps_per_s(
    envs: int, workers: int, episodes: int, runs: int = 1, model_fields: dict | None = None
) -> list[tuple[float, float]]:
    """[(policy steps per second, share of the wall time in the policy's batched forward)] of
    ``runs`` timed passes of batched rollouts of the (untrained) full model; the rest of the time
    is env stepping, rendering and, with workers, their pipes."""
    from auginsert.rollout import RolloutRunner, plan_episodes
    from auginsert.variations.base import VariationSet

    model = build_model({"type": BC, **(model_fields or {})}).eval()
    keys, scaling, bf16 = input_keys("full"), InputScaling(), bf16_supported()
    inner = make_policy(model, scaling, keys, bf16)  # the rollout engine's policy (a head's: chunked)
    in_policy = [0.0]

    class Timed:
        def act(self, batch, episodes, steps):
            start = time.perf_counter()
            actions = inner.act(batch, episodes, steps)
            in_policy[0] += time.perf_counter() - start
            return actions

    policy = Timed()

    runner = RolloutRunner([], envs, workers, use_images=True)
    plan = plan_episodes(VariationSet("canonical", ()), 0, "evaluate", episodes)
    runner.run(policy, plan[: max(1, envs)])  # warm-up: worker start-up and first renders
    rates = []
    for _ in range(runs):
        in_policy[0] = 0.0
        start = time.perf_counter()
        results = runner.run(policy, plan)
        elapsed = time.perf_counter() - start
        rates.append((sum(r["steps"] for r in results) / elapsed, in_policy[0] / elapsed))
    runner.close()
    return rates


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--batch", type=int, default=128)
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--episodes", type=int, default=16)
    parser.add_argument("--envs", type=int, default=16)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--rollout-runs", type=int, default=3, help="timed rollout passes (median reported)")
    parser.add_argument("--threads", type=int, default=2, help="torch threads of the single-process timings")
    parser.add_argument("--side-by-side", action="store_true", help="also time two 1-thread trainings at once")
    parser.add_argument("--variant", action="append", default=[], metavar="JSON",
                        help='also time a variant of the model, e.g. \'{"latent_depth": 2}\' (repeatable)')  # fmt: skip
    parser.add_argument("--model", default="{}", metavar="JSON",
                        help="model fields of every timing (default: the paper's architecture)")  # fmt: skip
    parser.add_argument("--head", default=BC, help=f"model type timed (default {BC}; e.g. perceiver_diffusion)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    base = json.loads(args.model)
    if base:
        print(f"model fields: {base}")
    if args.head != BC:
        head_speed(args, base)
        return
    ours = samples_per_s(args.batch, args.steps, bf16=bf16_supported(), fused=True, model_fields=base)
    previous = samples_per_s(
        args.batch, args.steps, bf16=bf16_supported(), fused=True, model_fields=base, previous=True
    )
    ref = samples_per_s(args.batch, args.steps, bf16=False, fused=False, model_fields=base, previous=True)
    print(f"training, batch {args.batch}, {args.threads} threads: ours {ours:.0f} samples/s (bf16={bf16_supported()}, "
          f"fused AdamW), previous ours {previous:.0f} samples/s ({ours / previous:.2f}x), "
          f"fp32 reference {ref:.0f} samples/s ({ours / ref:.2f}x)")  # fmt: skip
    phases, ops = breakdown(args.batch, max(2, args.steps // 2), model_fields=base)
    total = sum(phases.values())
    print(
        f"one step of ours, {total:.0f} ms: "
        + ", ".join(f"{k} {v:.0f} ms ({v / total:.0%})" for k, v in phases.items())
    )
    print("  most self time: " + ", ".join(f"{name} {ms:.0f} ms" for name, ms in ops))
    if args.side_by_side:
        rate = side_by_side_samples_per_s(args.batch, args.steps, model_fields=base)
        print(f"two 1-thread trainings side by side: {rate:.0f} samples/s together ({rate / ours:.2f}x one 2-thread)")
    for variant in args.variant:
        fields = {**base, **json.loads(variant)}
        rate = samples_per_s(args.batch, args.steps, bf16=bf16_supported(), fused=True, model_fields=fields)
        print(f"variant {fields}: {rate:.0f} samples/s ({rate / ours:.2f}x --model, same run)")
    rates = rollout_steps_per_s(args.envs, args.workers, args.episodes, args.rollout_runs, model_fields=base)
    runs = ", ".join(f"{r:.0f} ({share:.0%} in the policy)" for r, share in rates)
    print(f"rollouts: median {np.median([r for r, _ in rates]):.0f} policy steps/s over {len(rates)} runs: {runs} "
          f"({args.envs} envs in lockstep, {args.workers} worker processes)")  # fmt: skip


def head_speed(args, base: dict) -> None:
    """``--head``: the head's training samples/s and rollout policy steps/s beside perceiver_bc's
    with the same encoder fields, in this run."""
    from auginsert.models.perceiver import encoder_fields

    bc = {k: v for k, v in base.items() if k != "type"}
    head = {"type": args.head, **encoder_fields(bc)}
    bf16 = bf16_supported()
    for name, fields in ((BC, bc), (args.head, head)):
        for batch in sorted({args.batch, 64, 128}):
            rate = samples_per_s(batch, args.steps, bf16=bf16, fused=True, model_fields=fields)
            print(f"{name}: training, batch {batch}, {args.threads} threads: {rate:.0f} samples/s (bf16={bf16})",
                  flush=True)  # fmt: skip
        rates = rollout_steps_per_s(args.envs, args.workers, args.episodes, args.rollout_runs, model_fields=fields)
        runs = ", ".join(f"{r:.0f} ({share:.0%} in the policy)" for r, share in rates)
        print(f"{name}: rollouts: median {np.median([r for r, _ in rates]):.0f} policy steps/s over {len(rates)} "
              f"runs: {runs} ({args.envs} envs, {args.workers} workers)", flush=True)  # fmt: skip
    for variant in args.variant:  # the head's own fields, e.g. the reference's sizes
        fields = {**head, **json.loads(variant)}
        rate = samples_per_s(args.batch, args.steps, bf16=bf16, fused=True, model_fields=fields)
        rates = rollout_steps_per_s(args.envs, args.workers, args.episodes, args.rollout_runs, model_fields=fields)
        print(f"variant {json.loads(variant)}: training, batch {args.batch}: {rate:.0f} samples/s; rollouts: median "
              f"{np.median([r for r, _ in rates]):.0f} policy steps/s", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()

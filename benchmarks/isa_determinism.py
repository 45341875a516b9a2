"""Benchmark: does an fp32 training give the same weights when the CPU's instruction set differs?

    .venv/bin/python benchmarks/isa_determinism.py [--steps 30] [--model '{"dim": 192, "latent_depth": 2}']

Trains the model from the same seed on the same real-shaped batches, fp32, one thread, in fresh
processes: twice as this CPU runs it (the same weights bit for bit are expected) and once with each
instruction-set cap torch, oneDNN and MKL honour (``ATEN_CPU_CAPABILITY=default``,
``ONEDNN_MAX_CPU_ISA=SSE41``, ``MKL_ENABLE_INSTRUCTIONS=SSE4_2``, and all three), the way a CPU
of another class would pick its kernels. Prints the largest weight difference of each against the
first run. Nonzero differences mean that pinning ``precision: fp32`` does not by itself make two
CPU classes train the same model: the kernels each ISA selects round differently.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

CAPS = {
    "this CPU (again)": {},
    "ATEN_CPU_CAPABILITY=default": {"ATEN_CPU_CAPABILITY": "default"},
    "ONEDNN_MAX_CPU_ISA=SSE41": {"ONEDNN_MAX_CPU_ISA": "SSE41"},
    "MKL_ENABLE_INSTRUCTIONS=SSE4_2": {"MKL_ENABLE_INSTRUCTIONS": "SSE4_2"},
    "all three": {"ATEN_CPU_CAPABILITY": "default", "ONEDNN_MAX_CPU_ISA": "SSE41", "MKL_ENABLE_INSTRUCTIONS": "SSE4_2"},
}


def train(steps: int, fields: dict, out: str) -> None:
    """``steps`` fp32 AdamW steps from seed 0 on seeded batches; the weights saved to ``out``."""
    import numpy as np
    import torch

    from auginsert.modalities import input_keys
    from auginsert.models import InputScaling, build_model

    torch.set_num_threads(1)
    torch.manual_seed(0)
    model = build_model({"type": "perceiver_bc", **fields})
    opt = torch.optim.AdamW(model.parameters(), lr=1e-4, weight_decay=0.0, fused=True)
    keys, scaling, rng = input_keys("full"), InputScaling(), np.random.default_rng(0)
    for _ in range(steps):
        obs = {
            "left_wrist_rgb": rng.integers(0, 256, (16, 84, 84, 3), dtype=np.uint8),
            "right_wrist_rgb": rng.integers(0, 256, (16, 84, 84, 3), dtype=np.uint8),
            "ft_history": rng.normal(0, 20, (16, 32, 12)).astype(np.float32),
            "proprio": rng.normal(0, 0.3, (16, 14)).astype(np.float32),
        }
        target = torch.as_tensor(rng.uniform(-1, 1, (16, 3)).astype(np.float32))
        loss = torch.nn.functional.mse_loss(model(scaling(obs, keys)), target)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
    torch.save(model.state_dict(), out)
    print(torch.backends.cpu.get_cpu_capability())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=30)
    parser.add_argument("--model", default='{"dim": 192, "latent_depth": 2}')
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        train(args.steps, json.loads(args.model), args.child)
        return
    import torch

    with tempfile.TemporaryDirectory() as tmp:
        first = os.path.join(tmp, "first.pt")
        runs = {"this CPU": first, **{name: os.path.join(tmp, f"{i}.pt") for i, name in enumerate(CAPS)}}
        for name, path in runs.items():
            env = {**os.environ, **CAPS.get(name, {})}
            cmd = [sys.executable, __file__, "--steps", str(args.steps), "--model", args.model, "--child", path]
            capability = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout.split()[-1]
            if path == first:
                print(f"{name}: torch CPU capability {capability}")
                continue
            a, b = torch.load(first), torch.load(path)
            diff = max(float((a[k] - b[k]).abs().max()) for k in a)
            print(f"{name} (torch CPU capability {capability}): largest weight difference {diff:.3g}")


if __name__ == "__main__":
    main()

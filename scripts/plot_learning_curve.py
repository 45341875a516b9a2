"""Plot a training run's metrics.jsonl: training / validation loss and rollout success per round.

.venv/bin/python scripts/plot_learning_curve.py results/train/none/k0/full/seed0/metrics.jsonl out.png
"""

import argparse
import json
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("metrics", type=pathlib.Path)
    parser.add_argument("out", type=pathlib.Path)
    args = parser.parse_args()
    rows = [json.loads(line) for line in args.metrics.read_text().splitlines() if line]
    steps = [r["step"] for r in rows]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(7, 2.6), dpi=130, layout="constrained")
    ax1.plot(steps, [r["loss"] for r in rows], marker="o", label="train")
    ax1.plot(steps, [r["valid_loss"] for r in rows], marker="s", label="valid")
    ax1.set(xlabel="gradient step", ylabel="L2 loss", title="loss")
    ax1.legend(fontsize=7)
    ax2.plot(steps, [r["rollout_success"] for r in rows], marker="o", color="tab:green")
    ax2.set(xlabel="gradient step", ylabel="success rate", ylim=(-0.02, 1.02), title="selection rollouts")
    fig.savefig(args.out)
    print(args.out)

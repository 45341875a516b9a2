"""Plot demos of a demos file: the peg's offset from the hole and the labels, step by step.

    .venv/bin/python scripts/plot_demo.py results/demos/demos.hdf5 docs/keyboard_demo.png [--demos 0 1 2]

Each demo is replayed (its ``actions`` as commands, from its recorded start) in the canonical env
without images; the top row shows the true lateral offsets (world x, z) and the insertion depth
(mm inserted, 22.8 = fully in), the bottom row the labels per axis. The keyboard operator's traits
(delay, gain, one axis at a time) are in each title when the demo has them.
"""

from __future__ import annotations

import argparse
import pathlib

from auginsert.utils.logs import job_logging


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("demos", type=pathlib.Path)
    parser.add_argument("out", type=pathlib.Path)
    parser.add_argument("--demos", dest="which", type=int, nargs="+", default=[0, 1, 2])
    args = parser.parse_args()
    job_logging(args.out.with_suffix(".log"))
    import h5py
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from auginsert import dataset
    from auginsert.env import InitialCondition, make_env
    from auginsert.env.objects import BODY_LENGTH_M, PEG_LENGTH_M

    env = make_env(seed=0, use_images=False, step_after_done=True)  # a keyboard demo goes on past its success
    fig, axes = plt.subplots(2, len(args.which), figsize=(4.2 * len(args.which), 5.2), sharex="col", squeeze=False)
    with h5py.File(args.demos, "r") as f:
        for col, index in enumerate(args.which):
            group = f["data"][dataset.demo_key(index)]
            spec, actions = dataset.read_attrs(group)["episode"], group["actions"][()]
            env.clear_variations()
            env.reset(InitialCondition(**{k: tuple(v) for k, v in spec["initial"].items()}))
            rows = []
            for action in actions:
                rel = env.object_rotation("hole") @ env.peg_in_hole()
                rows.append([rel[0], rel[2], BODY_LENGTH_M + PEG_LENGTH_M - abs(rel[1])])
                env.step(action)
            rows = np.array(rows) * 1000
            top, bottom = axes[0, col], axes[1, col]
            for i, name in enumerate(("x offset", "z offset", "depth in")):
                top.plot(rows[:, i], label=name)
            top.axhspan(-4.75, 4.75, color="0.9", zorder=0)
            if spec.get("success_step"):  # the first success; the demo goes on until it has held 5 steps
                top.axvline(spec["success_step"], color="0.5", linestyle=":")
            person = spec.get("operator")
            title = f"demo {index}: {len(actions)} steps"
            if person:
                title += f"\ndelay {person['delay_steps']}, gain {person['gain']:.2f}, one axis {person['one_axis']}"
            top.set_title(title, fontsize=9)
            top.set_ylabel("mm")
            for i, axis in enumerate("xyz"):
                bottom.step(np.arange(len(actions)), actions[:, i] + 0.06 * (i - 1), where="post", label=axis)
            bottom.set_ylabel("label")
            bottom.set_xlabel("control step (20 Hz)")
    axes[0, 0].legend(fontsize=8)
    axes[1, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    env.close()


if __name__ == "__main__":
    main()

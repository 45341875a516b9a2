"""Benchmark: what each demo source's data is like (issue 35's source table).

    .venv/bin/python benchmarks/demo_sources.py OUT_DIR
        [--sources keyboard:key scripted:key keyboard:eef_delta scripted:eef_delta] [--demos 50 7]
        [--seed 20242025] [--json OUT.json] [--settle 10 20]

For every ``source:labels`` pair: the demos stage (``auginsert.demos.run``) writes
``OUT_DIR/<source>_<labels>/demos.hdf5``, the augment stage replays every demo canonically
(training set ``none``, the workflow's canonical dataset) into ``dataset.hdf5`` beside it, and
``auginsert.demos.stats.source_table`` reads it: demo lengths, acceptance rate, contact, action
histogram, and the ridge fractions of the labels each modality explains. The canonical replay
drops are counted too: with ``eef_delta`` labels, a replay of the measured motion as commands need
not reproduce the demo (the OSC lags), and augment drops the demos whose canonical replay fails,
as the authors' cloning did; ``label_replay`` says how deep such replays get (and whether the
authors' looser clone check, >= 8.8 mm inserted, would pass them). Prints one JSON row per source
(and writes them to ``--json``).
Learning on each dataset: ``benchmarks/learning_probe.py --dataset OUT_DIR/<source>_<labels>/dataset.hdf5``.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

from auginsert.utils.logs import job_logging


def replay_depths(demos_path: pathlib.Path, settle_steps: int = 0) -> dict:
    """Open-loop replays of each demo's ``actions`` in the canonical env: how deep the peg gets.

    ``settle_steps`` zero actions follow the demo's (a lagging arm catches up with its target).

    Returns the share of demos whose replay succeeds (the env's verdict), reaches the authors'
    forgiving clone check (centre distance < 90 mm, >= 8.8 mm inserted; the authors' code) and the
    median deepest insertion, mm (22.8 = fully in; success needs >= 21.3 and lateral < 4.75).
    """
    import h5py
    import numpy as np

    from auginsert import dataset
    from auginsert.env import InitialCondition, make_env
    from auginsert.env.objects import BODY_LENGTH_M, PEG_LENGTH_M

    env = make_env(seed=0, use_images=False)
    success, forgiving, depth = [], [], []
    with h5py.File(demos_path, "r") as f:
        for key in dataset.validate_demo_file(demos_path):
            group = f["data"][key]
            spec = dataset.read_attrs(group)["episode"]
            env.clear_variations()
            env.reset(InitialCondition(**{k: tuple(v) for k, v in spec["initial"].items()}))
            deepest, info = 0.0, {"success": False}
            for action in np.concatenate([group["actions"][()], np.zeros((settle_steps, 3))]):
                _, _, done, info = env.step(action)
                deepest = max(deepest, BODY_LENGTH_M + PEG_LENGTH_M - abs(info["peg_in_hole"][1]))
                if done:
                    break
            success.append(info["success"])
            forgiving.append(deepest >= BODY_LENGTH_M + PEG_LENGTH_M - 0.09)
            depth.append(deepest * 1000)
    env.close()
    return {"success": round(float(np.mean(success)), 4), "forgiving_check": round(float(np.mean(forgiving)), 4),
            "depth_mm_median": round(float(np.median(depth)), 2)}  # fmt: skip


def one_source(out: pathlib.Path, source: str, labels: str, n_train: int, n_valid: int, seed: int,
               settle: tuple[int, ...] = ()) -> dict:  # fmt: skip
    """Demos, their canonical replays and the source's row (``settle``: label replays with that
    many zero actions after the demo's, ``label_replay_settle``)."""
    from auginsert import augment, demos
    from auginsert.config import AugmentConfig, DemosConfig
    from auginsert.demos.stats import source_table

    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    summary = demos.run(DemosConfig(source=source, seed=seed, n_train=n_train, n_valid=n_valid, labels=labels),
                        out / "demos.hdf5")  # fmt: skip
    demos_s = time.perf_counter() - start
    replayed = replay_depths(out / "demos.hdf5")
    cfg = AugmentConfig(train_set="none", entries=(), copies=0, seed=12345678, max_attempts=0, shards=1)
    replays = augment.run_shard(cfg, out / "demos.hdf5", 0, out / "dataset.hdf5")
    return {"source": source, "labels": labels, "demos_wall_s": round(demos_s, 1),
            "collection": {k: summary[k] for k in ("attempts", "acceptance_rate", "discarded") if k in summary},
            "label_replay": replayed,
            **({"label_replay_settle": {str(n): replay_depths(out / "demos.hdf5", n) for n in settle}}
               if settle else {}),
            "canonical_replays": replays["demos"],
            **source_table(str(out / "dataset.hdf5"))}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", type=pathlib.Path)
    parser.add_argument(
        "--sources", nargs="+", default=["keyboard:key", "scripted:key", "keyboard:eef_delta", "scripted:eef_delta"]
    )
    parser.add_argument("--demos", nargs=2, type=int, default=[50, 7], metavar=("TRAIN", "VALID"))
    parser.add_argument("--seed", type=int, default=20242025)
    parser.add_argument("--json", type=pathlib.Path)
    parser.add_argument("--settle", nargs="+", type=int, default=[], help="also replay with N zero actions after")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    job_logging(args.out / "demo_sources.log")  # before robosuite is imported
    rows = []
    for spec in args.sources:
        source, labels = spec.split(":")
        row = one_source(args.out / f"{source}_{labels}", source, labels, *args.demos, args.seed, tuple(args.settle))
        print(json.dumps(row), flush=True)
        rows.append(row)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()

"""Benchmark: where each modality's information about the labels is, canonically and under one
variation factor at a time (issue 50, item 4).

    .venv/bin/python benchmarks/modality_information.py OUT_DIR [--demos results/demos/demos.hdf5]
        [--dataset results/augment/none/dataset.hdf5] [--factors grasp_pose] [--copies 2] [--json OUT.json]

Ridge fractions (``auginsert.demos.stats.explained``: the validation MSE of a ridge fit on proprio,
on the F/T history and on both, as a fraction of a constant predictor's; fitted on ``mask/train``,
scored on ``mask/valid``) of the canonical replays in ``--dataset``, and of ``--copies`` augmented
replays per demo under each factor of ``--factors`` (augment's own replay, the factor's training
instances from ``config/config.yaml``, seed 12345678), written to ``OUT_DIR/<factor>/dataset.hdf5``.
Under Grasp Pose the held peg sits off the gripper's axis, so the eef position no longer gives the
peg's offset from the hole: if proprio carried the information, its fraction rises there, and
touch or vision must make up for it. (Vision has no ridge fraction: ``benchmarks/learning_probe.py
--modalities`` measures what a network learns from each.)
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

import yaml

from auginsert.utils.logs import job_logging

ROOT = pathlib.Path(__file__).resolve().parents[1]


def factor_dataset(demos: pathlib.Path, factor: str, copies: int, out: pathlib.Path) -> dict:
    """Augmented replays of every demo under ``factor``'s training instances; augment's tallies."""
    from auginsert import augment
    from auginsert.config import AugmentConfig
    from auginsert.variations.catalog import load_catalog

    catalog = load_catalog(yaml.safe_load((ROOT / "config/config.yaml").read_text())["variations"])
    if factor not in catalog.factors:
        raise SystemExit(f"unknown variation factor {factor!r}; known: {sorted(catalog.factors)}")
    cfg = AugmentConfig(train_set=factor, entries=tuple(catalog.factors[factor].entries("train")), copies=copies,
                        seed=12345678, max_attempts=3 * copies, shards=1)  # fmt: skip
    out.parent.mkdir(parents=True, exist_ok=True)
    return augment.run_shard(cfg, demos, 0, out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", type=pathlib.Path)
    parser.add_argument("--demos", type=pathlib.Path, default=pathlib.Path("results/demos/demos.hdf5"))
    parser.add_argument("--dataset", default="results/augment/none/dataset.hdf5")
    parser.add_argument("--factors", nargs="+", default=["grasp_pose"])
    parser.add_argument("--copies", type=int, default=2)
    parser.add_argument("--json", type=pathlib.Path)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    job_logging(args.out / "modality_information.log")  # before robosuite is imported
    from auginsert.demos.stats import explained_augmented, source_table

    rows = [{"condition": "canonical", "dataset": args.dataset, "explained": source_table(args.dataset)["explained"]}]
    print(json.dumps(rows[-1]), flush=True)
    for factor in args.factors:
        start = time.perf_counter()
        path = args.out / factor / "dataset.hdf5"
        tallies = factor_dataset(args.demos, factor, args.copies, path)
        rows.append({"condition": factor, "copies": args.copies, "replays": tallies["replays"],
                     "wall_s": round(time.perf_counter() - start, 1),
                     "explained": explained_augmented(str(path))})  # fmt: skip
        print(json.dumps(rows[-1]), flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()

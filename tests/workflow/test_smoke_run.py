"""A real smoke-scale run of the demos -> augment part of the DAG, in a scratch directory."""

import json
import pathlib
import subprocess
import sys

import h5py

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_one_augmented_dataset_and_one_policy_build_alone(tmp_path):
    target = "results/augment/base/dataset.hdf5"
    policy = "results/train/none/k0/full/seed0/checkpoint.pt"
    cmd = [sys.executable, "-m", "snakemake", target, policy, "--snakefile", str(ROOT / "Snakefile")]
    cmd += ["--configfile", str(ROOT / "config/config.yaml"), "--directory", str(tmp_path), "--cores", "2"]
    cmd += ["--config", "scale=smoke"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    assert (tmp_path / target).is_file()
    assert not (tmp_path / "results/augment/visual").exists()  # only what the target needs
    assert not list((tmp_path / "results/augment/base/shards").glob("*.hdf5"))  # shards are temporary
    summary = json.loads((tmp_path / "results/augment/base/summary.json").read_text())
    assert summary["demos"]["kept"] + sum(summary["demos"]["dropped"].values()) == 3
    with h5py.File(tmp_path / target, "r") as f:
        assert len(f["data"]) == 2 * summary["demos"]["kept"]  # canonical + 1 copy at smoke scale
    assert (tmp_path / "logs/augment/augment_merge/base.log").is_file()
    rounds = (tmp_path / "results/train/none/k0/full/seed0/metrics.jsonl").read_text().splitlines()
    assert len(rounds) == 2 and all("rollout_success" in json.loads(r) for r in rounds)  # smoke: 20 steps, every 10

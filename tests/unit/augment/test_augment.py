"""The augment stage: replays, validity accounting, provenance, determinism, robomimic as a client."""

import hashlib
import json
import pathlib

import h5py
import numpy as np
import pytest
import yaml

from auginsert import augment, demos
from auginsert import dataset as io
from auginsert.config import AugmentConfig, DemosConfig
from auginsert.variations.catalog import load_catalog

ROOT = pathlib.Path(__file__).resolve().parents[3]

CATALOG = load_catalog(yaml.safe_load((ROOT / "config/config.yaml").read_text())["variations"])


def _cfg(train_set, copies=2, shards=1):
    entries = tuple(e for f in CATALOG.train_sets[train_set] for e in CATALOG.factors[f].entries("train"))
    return AugmentConfig(train_set=train_set, entries=entries, copies=copies, seed=1, max_attempts=2 * copies,
                         shards=shards)  # fmt: skip


@pytest.fixture(scope="module")
def demo_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("aug") / "demos.hdf5"
    demos.run(DemosConfig(source="scripted", seed=9, n_train=2, n_valid=1), path)
    return path


@pytest.fixture(scope="module")
def dataset(demo_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("aug")
    cfg = _cfg("base_visual_noise", copies=2, shards=2)
    shards = [out / f"shard{s}.hdf5" for s in range(2)]
    summaries = [augment.run_shard(cfg, demo_file, s, shards[s]) for s in range(2)]
    augment.merge(shards, summaries, out / "dataset.hdf5", out / "summary.json")
    return out


def test_every_demo_gets_a_canonical_and_t_augmented_replays(dataset):
    with h5py.File(dataset / "dataset.hdf5", "r") as f:
        assert io.sorted_demo_keys(f["data"]) == [f"demo_{i}" for i in range(9)]
        for i in range(9):
            g = f["data"][f"demo_{i}"]
            spec = io.read_attrs(g)["episode"]
            assert spec["source_demo"] == f"demo_{i // 3}" and spec["copy"] == i % 3
            n = g.attrs["num_samples"]
            for key, shape in io.OBS_SHAPES.items():
                assert g[f"obs/{key}"].shape == (n, *shape)
            replay = spec["replay"]  # the strict reading of the kept replay
            assert replay["limit_crossed"] == (replay["peak_force_n"] > 100.0 or replay["peak_torque_nm"] > 6.0)
            if spec["copy"] == 0:
                assert spec["variations"] == {} and spec["replay_seed"] is None
                assert not replay["limit_crossed"]  # the demo itself crossed no limit
            else:
                assert set(spec["variations"]) == {k for k, _ in CATALOG.train_set("base_visual_noise").members}
                assert CATALOG.train_set("base_visual_noise").contains(spec["variations"])
        masks = io.masks(f)
        assert len(masks["train"]) == 6 and len(masks["valid"]) == 3


def test_labels_are_the_demo_actions(dataset, demo_file):
    with h5py.File(dataset / "dataset.hdf5", "r") as f, h5py.File(demo_file, "r") as d:
        for i in range(9):
            g = f["data"][f"demo_{i}"]
            source = d["data"][io.read_attrs(g)["episode"]["source_demo"]]["actions"][()]
            np.testing.assert_array_equal(g["actions"][()], source[: len(g["actions"])])
        canon = f["data/demo_0"]
        assert not np.array_equal(canon["obs/left_wrist_rgb"][0], f["data/demo_1"]["obs/left_wrist_rgb"][0])


def test_summary_counts_every_replay(dataset):
    summary = json.loads((dataset / "summary.json").read_text())
    assert summary["demos"]["kept"] + sum(summary["demos"]["dropped"].values()) == 3
    assert (
        summary["replays"]["kept"] == 9 - 3 * sum(summary["demos"]["dropped"].values()) or summary["demos"]["dropped"]
    )
    assert "grasp_pose/grasp_pose" in summary and "kept_rate" in summary["replays"]


def test_two_runs_are_byte_identical(dataset, demo_file, tmp_path):
    cfg = _cfg("base_visual_noise", copies=2, shards=1)
    shard = tmp_path / "one.hdf5"
    summary = augment.run_shard(cfg, demo_file, 0, shard)
    augment.merge([shard], [summary], tmp_path / "dataset.hdf5", tmp_path / "summary.json")
    # one shard or two: the same episodes (same per-demo seeds), merged in the same order
    with h5py.File(tmp_path / "dataset.hdf5", "r") as a, h5py.File(dataset / "dataset.hdf5", "r") as b:
        for key in a["data"]:
            for name in ("actions", "obs/left_wrist_rgb", "obs/ft_history", "obs/proprio"):
                np.testing.assert_array_equal(a["data"][key][name][()], b["data"][key][name][()])
    again = tmp_path / "again"
    again.mkdir()
    summary = augment.run_shard(cfg, demo_file, 0, again / "one.hdf5")
    augment.merge([again / "one.hdf5"], [summary], again / "dataset.hdf5", again / "summary.json")
    digest = [hashlib.sha256(p.read_bytes()).digest() for p in (tmp_path / "dataset.hdf5", again / "dataset.hdf5")]
    assert digest[0] == digest[1]


def test_failed_replays_are_dropped_and_counted(demo_file, tmp_path):
    # a training set whose friction makes the peg jam: replays fail on force or never finish
    jam = {"type": "model_attribute", "name": "jam/friction", "element": "geom", "names": ["peg_col*", "hole_col*"]}
    entries = ({**jam, "attribute": "friction", "component": 0, "range": [3.0, 3.0]},)
    cfg = AugmentConfig(train_set="jam", entries=entries, copies=1, seed=1, max_attempts=2, shards=1)
    summary = augment.run_shard(cfg, demo_file, 0, tmp_path / "jam.hdf5")
    assert summary["demos"]["dropped"].get("too_few_valid_replays", 0) + summary["demos"]["kept"] == 3
    dropped = sum(summary["replays"]["dropped"].values())
    assert dropped == sum(summary["jam/friction"]["dropped"].values())
    with h5py.File(tmp_path / "jam.hdf5", "r") as f:
        assert len(f["data"]) == 2 * summary["demos"]["kept"]


def test_robomimic_sequence_dataset_reads_it(dataset):
    robomimic_dataset = pytest.importorskip("robomimic.utils.dataset")
    import robomimic.utils.obs_utils as obs_utils

    obs_utils.initialize_obs_utils_with_obs_specs(
        {"obs": {"low_dim": ["proprio", "ft_history"], "rgb": ["left_wrist_rgb", "right_wrist_rgb"]}}
    )
    keys = ["left_wrist_rgb", "right_wrist_rgb", "ft_history", "proprio"]
    data = robomimic_dataset.SequenceDataset(
        hdf5_path=str(dataset / "dataset.hdf5"), obs_keys=keys, dataset_keys=["actions"], load_next_obs=False,
        filter_by_attribute="train", hdf5_cache_mode=None,
    )  # fmt: skip
    item = data[0]
    assert item["actions"].shape == (1, 3)
    assert item["obs"]["left_wrist_rgb"].shape[-3:] in ((84, 84, 3), (3, 84, 84))
    assert item["obs"]["ft_history"].shape == (1, 32, 12)
    with h5py.File(dataset / "dataset.hdf5", "r") as f:
        train = io.masks(f)["train"]
        assert len(data) == sum(int(f["data"][k].attrs["num_samples"]) for k in train)


def test_a_failed_merge_leaves_no_output(dataset, tmp_path):
    shard = tmp_path / "shard.hdf5"
    shard.write_bytes((dataset / "dataset.hdf5").read_bytes())  # a merged file is a valid one-shard input
    with pytest.raises(TypeError):
        augment.merge([shard], [{"grasp_pose": "not a tally"}], tmp_path / "out.hdf5", tmp_path / "out.json")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shard.hdf5"]


def test_measured_motion_labels_replay_with_settle_steps(tmp_path):
    """Measured-motion labels (a demo with ``key_actions``) get SETTLE_STEPS zero actions; commands none."""
    with h5py.File(tmp_path / "d.hdf5", "w") as f:
        keys = f.create_group("keys")
        keys["actions"] = np.ones((4, 3))
        measured = f.create_group("measured")
        measured["actions"], measured["key_actions"] = np.full((4, 3), 0.4), np.ones((4, 3))
        np.testing.assert_array_equal(augment.replayed_actions(keys), np.ones((4, 3)))
        replayed = augment.replayed_actions(measured)
        assert replayed.shape == (4 + augment.SETTLE_STEPS, 3) and augment.SETTLE_STEPS == 10
        np.testing.assert_array_equal(replayed[:4], 0.4)
        assert not replayed[4:].any()


def test_ridge_fractions_of_the_augmented_replays_read_only_copies(dataset):
    from auginsert.demos.stats import _split, explained_augmented, source_table

    path = str(dataset / "dataset.hdf5")
    canonical, augmented = _split(path, "train"), _split(path, "train", augmented=True)
    assert len(augmented["lengths"]) == 2 * len(canonical["lengths"])  # two copies of each train demo
    fit = explained_augmented(path)
    assert set(fit) == {"proprio", "ft_history", "both", "constant_mse"} and fit != source_table(path)["explained"]

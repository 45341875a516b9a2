"""experiments: the config's cross products, shared runs and the errors that name a field."""

import pathlib

import pytest
import yaml

from auginsert import experiments
from auginsert.variations.catalog import load_catalog

ROOT = pathlib.Path(__file__).resolve().parents[2]
CONFIG = yaml.safe_load((ROOT / "config/config.yaml").read_text())
CATALOG = load_catalog(CONFIG["variations"])


def _resolve(section=None, overrides=None, copies=12, seeds=(0, 1)):
    return experiments.resolve(section or CONFIG["experiments"], overrides or {}, CATALOG, copies, seeds,
                               CONFIG["train"]["model"]["type"], tuple(CONFIG["train"]["heads"]))  # fmt: skip


def test_paper_grid_and_shared_runs():
    exps = _resolve()
    assert len(exps["augmentations"].members) == 7 * 2 and len(exps["modality_ablation"].members) == 2 * 5 * 2
    runs = experiments.all_runs(exps)
    # none x 5 modalities, base k6 x 5, 4 other sets at k6, base k 2..12 except 6: 5; policy_heads:
    # 2 heads of train.heads on none and base k6 (its BC-MLP runs are shared); x 2 seeds
    assert len(runs) == (5 + 5 + 4 + 5 + 2 * 2) * 2
    heads = [m for m in exps["policy_heads"].members if m.head != "perceiver_bc"]
    assert {m.run.path.split("/")[1] for m in heads} == {"perceiver_diffusion", "perceiver_act"}
    assert all(m.run.path == f"heads/{m.head}/{m.run.train_set}/k{m.run.k}/full/seed{m.seed}" for m in heads)
    bc = {m.run for m in exps["policy_heads"].members if m.head == "perceiver_bc"}
    assert bc <= {m.run for m in exps["modality_ablation"].members}  # the same folders as every BC run
    k0 = [m for m in exps["augmentations"].members if m.k == 0]
    assert all(m.run == experiments.Run("none", 0, "full", m.seed) and m.train_set == "base" for m in k0)
    none_k6 = [m for m in exps["train_sets"].members if m.train_set == "none"]
    assert {m.k for m in none_k6} == {0}  # a set without variations ignores k
    assert experiments.datasets(exps) == ["base", "base_visual_noise", "noise", "none", "visual", "visual_noise"]
    assert exps["canonical"].conditions == tuple(CATALOG.eval_conditions)


def test_scale_overrides_and_errors_name_the_field():
    exps = _resolve(
        overrides={"augmentations": {"k": [0, 3]}, "train_sets": {"k": [3]}, "modality_ablation": {"k": [3]},
                   "policy_heads": {"k": [3]}}, copies=3,
    )  # fmt: skip
    with pytest.raises(ValueError, match=r"experiments.policy_heads.heads: \['perceiver_dp'\] is neither"):
        _resolve(overrides={"policy_heads": {"heads": ["perceiver_bc", "perceiver_dp"]}})
    assert sorted({m.k for m in exps["augmentations"].members}) == [0, 3]
    with pytest.raises(ValueError, match=r"experiments.augmentations.k: \[12\] exceed the 6"):
        _resolve(overrides={"augmentations": {"k": [0, 12]}}, copies=6)
    with pytest.raises(ValueError, match="experiments.canonical.train_sets: unknown training set"):
        _resolve(overrides={"canonical": {"train_sets": ["bsae"]}})
    with pytest.raises(ValueError, match="unknown experiment"):
        _resolve(overrides={"fig9": {"k": [1]}})
    with pytest.raises(ValueError, match="conditions: unknown condition"):
        _resolve(overrides={"canonical": {"conditions": ["canonical", "gravity"]}})


def test_a_scale_narrows_a_list_so_an_added_entry_survives(caplog):
    section = {**CONFIG["experiments"]}
    section["train_sets"] = {**section["train_sets"], "train_sets": [*section["train_sets"]["train_sets"], "noise"]}
    laptop = CONFIG["scales"]["laptop"]["experiments"]
    exps = _resolve(section, laptop, copies=6)
    assert {m.train_set for m in exps["train_sets"].members} == {"none", "visual", "noise", "base"}
    assert {m.modalities for m in exps["modality_ablation"].members} == {"full", "no_vision", "no_touch"}
    narrowed = _resolve(overrides={"canonical": {"conditions": {"without": ["all_variations"]}}})
    assert "all_variations" not in narrowed["canonical"].conditions  # the default (derived) list narrows too
    assert not caplog.records
    # a plain list still replaces; where it drops names the experiment lists, the warning names the key
    replaced = _resolve(overrides={"train_sets": {"train_sets": ["none", "base"]}})
    assert {m.train_set for m in replaced["train_sets"].members} == {"none", "base"}
    assert "scales.*.experiments.train_sets.train_sets replaces" in caplog.text and "'visual'" in caplog.text
    with pytest.raises(ValueError, match=r"train_sets.k: .* only \['train_sets'"):
        _resolve(overrides={"train_sets": {"k": {"without": [6]}}})
    with pytest.raises(ValueError, match=r"canonical.train_sets: without \['none'\] leaves none"):
        _resolve(overrides={"canonical": {"train_sets": {"without": ["none"]}}})


def test_an_experiment_may_have_its_own_seeds_at_a_scale():
    exps = _resolve(overrides={"modality_ablation": {"seeds": [0]}}, seeds=(0, 1))
    assert {m.seed for m in exps["modality_ablation"].members} == {0}
    assert {m.seed for m in exps["canonical"].members} == {0, 1}
    runs = experiments.all_runs(exps)
    assert experiments.Run("none", 0, "no_touch", 1) not in runs and experiments.Run("none", 0, "full", 1) in runs
    with pytest.raises(ValueError, match=r"scales.\*.experiments.canonical.seeds: \[3, 3\] repeats seed"):
        _resolve(overrides={"canonical": {"seeds": [3, 3]}})


def test_seeds_by_member_give_some_models_more_seeds_and_share_the_runs():
    seeds = {"default": [0, 1, 2], "none/k0/full": [0, 1, 2, 3, 4, 5], "base/k6/full": [0, 1, 2, 3, 4, 5]}
    exps = _resolve(overrides={"train_sets": {"seeds": seeds}, "augmentations": {"k": [0, 3, 6]}})
    by_member = {}
    for m in exps["train_sets"].members:
        by_member.setdefault(f"{m.train_set}/k{m.k}", []).append(m.seed)
    assert by_member["none/k0"] == by_member["base/k6"] == [0, 1, 2, 3, 4, 5]
    assert by_member["visual/k6"] == by_member["noise/k6"] == [0, 1, 2]
    k0 = [m.seed for m in exps["augmentations"].members if m.k == 0]
    assert k0 == [0, 1]  # the experiment's own seeds (train_seeds here); the runs are shared
    runs = experiments.all_runs(exps)
    assert experiments.Run("none", 0, "full", 5) in runs and experiments.Run("visual", 6, "full", 5) not in runs


def test_seeds_by_member_name_every_member_and_a_default():
    with pytest.raises(ValueError, match=r"seeds: \['base/k3/full'\] name no member"):
        _resolve(overrides={"train_sets": {"seeds": {"default": [0], "base/k3/full": [0, 1]}}})
    with pytest.raises(ValueError, match="needs a 'default' entry"):
        _resolve(overrides={"train_sets": {"seeds": {"none/k0/full": [0, 1]}}})
    with pytest.raises(ValueError, match=r"train_sets.seeds.default: \[0, 0\] repeats seed"):
        _resolve(overrides={"train_sets": {"seeds": {"default": [0, 0]}}})

"""slices: every rule's config slice from the config, without Snakemake (what common.smk hands the rules)."""

import copy
import json
import pathlib

import pytest
import yaml

from auginsert import modalities
from auginsert.config import AugmentConfig, DemosConfig, EvaluateConfig, TrainConfig
from auginsert.slices import STAGES, Slices
from auginsert.variations.catalog import Condition

ROOT = pathlib.Path(__file__).resolve().parents[2]
CONFIG = yaml.safe_load((ROOT / "config/config.yaml").read_text())


def _json(entry) -> str:
    return json.dumps(entry, sort_keys=True)


def _slices(scale="smoke", edit=None) -> Slices:
    config = {**copy.deepcopy(CONFIG), "scale": scale}
    if edit:
        edit(config)
    return Slices(config)


@pytest.mark.parametrize("scale", ["smoke", "laptop", "paper"])
def test_every_slice_builds_its_stage_config(scale):
    s = _slices(scale)
    DemosConfig.from_dict(s.demos())
    for train_set in s.train_sets:
        cfg = AugmentConfig.from_dict(s.augment(train_set))
        assert list(cfg.entries) == s.train_entries(train_set) == s.catalog.train_entries(train_set)
    for run in s.runs:
        cfg = TrainConfig.from_dict(s.train(run.modalities, str(run.k), str(run.seed)))  # wildcards are strings
        assert (cfg.k, cfg.seed, cfg.modalities) == (run.k, run.seed, run.modalities)
        assert s.model_id(run.train_set, str(run.k), run.modalities, str(run.seed))["k"] == run.k
    for condition in s.conditions:
        assert EvaluateConfig.from_dict(s.evaluate(condition)).condition == condition


def test_slices_are_sorted_plain_data():
    s = _slices()
    params = s.train("full", 0, 0)
    assert list(params) == sorted(params) and list(params["model"]) == sorted(params["model"])
    assert s.augment("base")["max_attempts"] == -(-CONFIG["augment"]["max_attempts_factor"] * s.sizes["copies"] // 1)


def test_the_evaluation_slice_resolves_to_the_catalog_condition():
    s = _slices("paper")
    for condition in s.conditions:
        section = s.evaluate_variations(condition)
        assert section["train_sets"] == {}  # kept: the params of existing evaluations stay the same
        resolved = Condition.from_factors(section["factors"], condition)
        expected = s.catalog.condition(condition)
        assert sorted(map(_json, resolved.entries)) == sorted(map(_json, expected.entries))
        assert set(resolved.disjoint_train) <= set(expected.disjoint_train)
    with pytest.raises(KeyError, match="unknown evaluation condition"):
        Condition.from_factors(CONFIG["variations"]["factors"], "grasp")


def test_targets_cover_every_stage_and_derive_the_wildcards():
    s = _slices()
    targets = s.targets()
    assert set(targets) == {*STAGES, "all"} and all(targets[stage] for stage in STAGES)
    assert len(targets["train"]) == len(s.runs) and len(targets["evaluate"]) == len(set(targets["evaluate"]))
    assert s.wildcard_constraints()["modalities"].split("|") == list(modalities.NAMES)
    order = s.figure("modality_ablation")["order"]
    assert [o for o in order if o in modalities.NAMES] == list(modalities.NAMES)
    members = s.aggregate_members("augmentations")
    assert {m["k"] for m in members} == set(CONFIG["scales"]["smoke"]["experiments"]["augmentations"]["k"])


def test_errors_name_the_config_key():
    def clash(config):
        config["experiments"]["train"] = config["experiments"]["canonical"]

    with pytest.raises(ValueError, match=r"\['train'\] is the name of a stage target"):
        _slices(edit=clash)

    def bad_modality(config):
        config["experiments"]["modality_ablation"]["modalities"] = ["full", "no_sight"]

    with pytest.raises(
        ValueError, match=r"experiments.modality_ablation.modalities: unknown setting\(s\) \['no_sight'\]"
    ):
        _slices("paper", edit=bad_modality)

    def bad_model(config):
        config["train"]["model"]["dimm"] = 3

    with pytest.raises(ValueError, match=r"train.model \(with scales.smoke.model\)"):
        _slices(edit=bad_model)

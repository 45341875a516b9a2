"""plan: every rule's params and target from the config, without Snakemake (what common.smk hands the rules)."""

import copy
import json
import pathlib

import pytest
import yaml

from auginsert import modalities, paths
from auginsert.config import AugmentConfig, DemosConfig, EvaluateConfig, TrainConfig
from auginsert.plan import STAGES, Plan, models, params, resolve, resources, targets
from auginsert.variations.catalog import Condition

ROOT = pathlib.Path(__file__).resolve().parents[2]
CONFIG = yaml.safe_load((ROOT / "config/config.yaml").read_text())


def _json(entry) -> str:
    return json.dumps(entry, sort_keys=True)


def _plan(scale="smoke", edit=None) -> Plan:
    config = {**copy.deepcopy(CONFIG), "scale": scale}
    if edit:
        edit(config)
    return resolve(config)


@pytest.mark.parametrize("scale", ["smoke", "laptop", "paper"])
def test_every_slice_builds_its_stage_config(scale):
    s = _plan(scale)
    DemosConfig.from_dict(params.demos(s))
    for train_set in s.train_sets:
        cfg = AugmentConfig.from_dict(params.augment(s, train_set))
        assert list(cfg.entries) == params.train_entries(s, train_set) == s.catalog.train_entries(train_set)
    for run in s.runs:
        cfg = TrainConfig.from_dict(
            params.train(s, run.modalities, str(run.k), str(run.seed), run.head)
        )  # wildcards: strings
        assert (cfg.k, cfg.seed, cfg.modalities) == (run.k, run.seed, run.modalities)
        assert cfg.model["type"] == (run.head or "perceiver_bc")
        assert params.model_id(run.train_set, str(run.k), run.modalities, str(run.seed))["k"] == run.k
    for condition in s.conditions:
        assert EvaluateConfig.from_dict(params.evaluate(s, condition)).condition == condition


def test_params_are_sorted_plain_data():
    s = _plan()
    run = params.train(s, "full", 0, 0)
    assert list(run) == sorted(run) and list(run["model"]) == sorted(run["model"])
    assert params.augment(s, "base")["max_attempts"] == -(
        -CONFIG["augment"]["max_attempts_factor"] * s.sizes.copies // 1
    )


def test_the_evaluation_slice_resolves_to_the_catalog_condition():
    s = _plan("paper")
    for condition in s.conditions:
        section = params.evaluate_variations(s, condition)
        assert section["train_sets"] == {}  # kept: the params of existing evaluations stay the same
        resolved = Condition.from_factors(section["factors"], condition)
        expected = s.catalog.condition(condition)
        assert sorted(map(_json, resolved.entries)) == sorted(map(_json, expected.entries))
        assert set(resolved.disjoint_train) <= set(expected.disjoint_train)
    with pytest.raises(KeyError, match="unknown evaluation condition"):
        Condition.from_factors(CONFIG["variations"]["factors"], "grasp")


def test_targets_cover_every_stage_and_derive_the_wildcards():
    s = _plan()
    made = targets.targets(s)
    assert set(made) == {*STAGES, "all", "benchmark"} and all(made[stage] for stage in STAGES)
    assert len(made["train"]) == len(s.runs) and len(made["evaluate"]) == len(set(made["evaluate"]))
    assert targets.wildcard_constraints(s)["modalities"].split("|") == list(modalities.NAMES)
    order = params.figure(s, "modality_ablation")["order"]
    assert [o for o in order if o in modalities.NAMES] == list(modalities.NAMES)
    members = params.aggregate_members(s, "augmentations")
    assert {m["k"] for m in members} == set(CONFIG["scales"]["smoke"]["experiments"]["augmentations"]["k"])


def test_errors_name_the_config_key():
    def clash(config):
        config["experiments"]["train"] = config["experiments"]["canonical"]

    with pytest.raises(ValueError, match=r"\['train'\] is the name of a stage target"):
        _plan(edit=clash)

    def bad_modality(config):
        config["experiments"]["modality_ablation"]["modalities"] = ["full", "no_sight"]

    with pytest.raises(
        ValueError, match=r"experiments.modality_ablation.modalities: unknown setting\(s\) \['no_sight'\]"
    ):
        _plan("paper", edit=bad_modality)

    def bad_model(config):
        config["train"]["model"]["dimm"] = 3

    with pytest.raises(ValueError, match=r"train.model \(with scales.smoke.model\)"):
        _plan(edit=bad_model)


def test_a_heads_optimizer_reaches_only_its_own_trainings_and_is_checked_by_name():
    def act_optimizer(config):
        config["train"]["heads"]["perceiver_act"]["optimizer"] = {"lr": 1e-5, "weight_decay": 1e-4}
        config["scales"]["laptop"].setdefault("heads", {})["perceiver_act"] = {"optimizer": {"lr": 8e-5}}

    plain, edited = _plan("laptop"), _plan("laptop", edit=act_optimizer)
    assert params.train(edited, "full", "0", "0", "perceiver_act")["optimizer"] == {"lr": 8e-5, "weight_decay": 1e-4}
    assert models.head_model(edited.config, edited.sizes, "perceiver_act") == models.head_model(
        plain.config, plain.sizes, "perceiver_act"
    )  # not a model field
    for head in ("", "perceiver_diffusion"):  # the others' params as before: no key, no rerun
        assert params.train(edited, "full", "0", "0", head) == params.train(plain, "full", "0", "0", head)
        assert "optimizer" not in params.train(plain, "full", "0", "0", head)

    def bad_optimizer(config):
        config["train"]["heads"]["perceiver_act"]["optimizer"] = {"lr": 1e-5, "decay": 1e-4}

    with pytest.raises(ValueError, match=r"train.heads.perceiver_act .*unknown key\(s\) \['decay'\]"):
        _plan(edit=bad_optimizer)


def test_a_heads_budget_sets_its_own_steps_and_rounds_at_that_scale_only():
    def diffusion_budget(config):
        config["scales"]["laptop"].setdefault("heads", {})["perceiver_diffusion"] = {
            "budget": {"train_steps": 3000},
            "max_pad": 7,
        }

    plain, edited = _plan("laptop"), _plan("laptop", edit=diffusion_budget)
    run = params.train(edited, "full", "0", "0", "perceiver_diffusion")
    assert run["steps"] == 3000 and run["eval_every"] == plain.sizes.eval_every
    assert (
        "budget" not in models.head_model(edited.config, edited.sizes, "perceiver_diffusion")
        and run["model"]["max_pad"] == 7
    )
    for head in ("", "perceiver_act"):  # the others' params as before: no rerun
        assert params.train(edited, "full", "0", "0", head) == params.train(plain, "full", "0", "0", head)
    assert models.budget(_plan("smoke", edit=diffusion_budget).sizes, "perceiver_diffusion") == {}  # the laptop's only


def test_the_authors_input_scaling_reaches_the_params_only_where_set():
    def authors(config):
        config["train"].update(input_scaling="authors", normalize=False)

    plain, edited = _plan("laptop"), _plan("laptop", edit=authors)
    assert "input_scaling" not in params.train(plain, "full", "0", "0")  # today's params: no key, no rerun
    assert params.train(edited, "full", "0", "0")["input_scaling"] == "authors"
    TrainConfig.from_dict(params.train(edited, "full", "0", "0"))  # a valid run

    def unknown(config):
        config["train"]["input_scaling"] = "robomimic"

    def with_statistics(config):
        config["train"]["input_scaling"] = "authors"  # normalize stays true

    with pytest.raises(ValueError, match="train.input_scaling"):
        TrainConfig.from_dict(params.train(_plan("laptop", edit=unknown), "full", "0", "0"))
    with pytest.raises(ValueError, match="normalize: false"):
        TrainConfig.from_dict(params.train(_plan("laptop", edit=with_statistics), "full", "0", "0"))


def test_a_head_trains_on_the_encoder_of_train_model_in_its_own_folders():
    laptop, smoke = _plan("laptop"), _plan("smoke")
    assert models.head_model(laptop.config, laptop.sizes, "perceiver_diffusion") == {
        "type": "perceiver_diffusion",
        "dim": 192,
        "latent_depth": 2,
        "max_pad": 7,
        "obs_horizon": 2,
    }  # the scale's encoder, the head's own fields
    assert params.train(laptop, "full", "0", "0", "perceiver_diffusion")["steps"] == 2000  # its laptop budget
    encoder = {
        k: v for k, v in models.model(smoke.config, smoke.sizes).items() if k not in ("type", "actor_hidden")
    }  # BC's own field stays
    act = models.head_model(smoke.config, smoke.sizes, "perceiver_act")
    assert act == {
        "type": "perceiver_act",
        **encoder,
        "loss": "l2",
        "horizon": 16,
        "action_steps": 16,
        "mask_pad": True,
    }
    bc = params.train(laptop, "full", "0", "0")
    assert bc == params.train(laptop, "full", "0", "0", "") and bc["model"] == models.model(laptop.config, laptop.sizes)
    assert params.train(laptop, "full", "0", "0", "perceiver_act") == {
        **bc,
        "model": models.head_model(laptop.config, laptop.sizes, "perceiver_act"),
    }
    assert params.model_id("none", "0", "full", "0") == {"train_set": "none", "k": 0, "modalities": "full", "seed": 0}
    assert params.model_id("none", "0", "full", "0", "perceiver_act")["head"] == "perceiver_act"
    assert targets.wildcard_constraints(laptop)["head"] == "perceiver_diffusion|perceiver_act"
    # laptop: policy_heads is its own target, not part of all or of the stage targets
    assert "policy_heads" not in laptop.in_all and not any(
        "heads/" in t for v in targets.targets(laptop).values() for t in v
    )
    target = targets.experiment_target(laptop, "policy_heads")
    assert "results/figures/policy_heads.png" in target and "results/aggregate/policy_heads/success.csv" in target
    assert "results/figures/learning_curves/heads/perceiver_act/base/k6/full/seed1.png" in target
    assert "results/figures/learning_curves/none/k0/full/seed1.png" in target  # BC-MLP's run, shared (laptop: seed 1)
    members = params.aggregate_members(laptop, "policy_heads")
    assert {m["head"] for m in members} == {"perceiver_bc", "perceiver_diffusion", "perceiver_act"}
    assert all(t.startswith(f"results/evaluate/{m['model']}/") for m in members for t in m["tables"])
    # smoke: every head through the whole DAG
    assert "policy_heads" in smoke.in_all and any(
        "heads/perceiver_diffusion/" in t for t in targets.targets(smoke)["all"]
    )


def test_head_errors_name_the_key():
    def bad_field(config):
        config["train"]["heads"]["perceiver_act"] = {"horizn": 10}

    with pytest.raises(ValueError, match=r"train.heads.perceiver_act \(with scales.smoke.model's .*horizn"):
        _plan(edit=bad_field)

    def unknown_scale_head(config):
        config["scales"]["smoke"]["heads"] = {"perceiver_dp": {}}

    with pytest.raises(ValueError, match=r"scales.smoke.heads: \['perceiver_dp'\] are not entries of train.heads"):
        _plan(edit=unknown_scale_head)

    def unregistered(config):
        config["train"]["heads"]["perceiver_dp"] = {}

    with pytest.raises(ValueError, match=r"train.heads.perceiver_dp .*unknown model type 'perceiver_dp'"):
        _plan(edit=unregistered)


def test_every_registered_model_type_runs_in_the_smoke_dag():
    """A new head is registered, given a train.heads entry and listed in policy_heads: the smoke DAG
    (tests/workflow/test_smoke_run.py) then trains and evaluates it."""
    from auginsert.models import model_names

    smoke = _plan("smoke")
    heads = {m.head for m in smoke.experiments["policy_heads"].members}
    assert heads == set(model_names()), "list every registered head in experiments.policy_heads.heads"


@pytest.mark.parametrize("scale", ["smoke", "laptop", "paper"])
def test_every_stage_with_jobs_on_a_cluster_has_its_resources(scale):
    res = resources.resources(_plan(scale), "train")
    assert res == {
        "mem_mb": 6000,
        "runtime": CONFIG["scales"][scale]["runtime_min"]["train"],
        "cpus_per_task": CONFIG["train"]["threads"] + 1 + CONFIG["train"]["rollout_workers"],
        "gpu": 1,
    }
    cpu = resources.resources(_plan(scale, lambda c: c["train"].update(device="cpu", rollout_workers=2)), "train")
    assert cpu["gpu"] == 0 and cpu["cpus_per_task"] == CONFIG["train"]["threads"] + 3
    ev = resources.resources(_plan(scale), "evaluate")
    assert ev["runtime"] == CONFIG["scales"][scale]["runtime_min"]["evaluate"] and ev["mem_mb"] == 7000
    assert (
        resources.resources(_plan(scale, lambda c: c["evaluate"].update(job="condition")), "evaluate")["mem_mb"] == 3000
    )
    with pytest.raises(ValueError, match="no job resources for stage 'augmnt'"):
        resources.resources(_plan(scale), "augmnt")


def test_a_benchmark_policy_with_a_trainer_trains_at_the_scales_budget_before_its_evaluation():
    laptop = _plan("laptop")
    assert params.benchmark_training(laptop, "robomimic_bc") == {
        "trainer": "auginsert.benchmark.robomimic:train", "train_set": "base",
        "kwargs": {"steps": laptop.sizes.train_steps, "batch_size": 64, "seed": 0, "threads": 1}}  # fmt: skip
    assert targets.benchmark_record(laptop, "robomimic_bc") == ["results/train/benchmark/robomimic_bc/trained.json"]
    assert targets.benchmark_record(laptop, "scripted_reference") == []  # nothing to train

    def own_steps(config):
        config["benchmark"]["policies"]["robomimic_bc"]["train"]["kwargs"] = {"steps": 7, "lr": 3e-4}

    kwargs = params.benchmark_training(_plan("laptop", own_steps), "robomimic_bc")["kwargs"]
    assert kwargs["steps"] == 7 and kwargs["lr"] == 3e-4 and kwargs["batch_size"] == 64  # the entry's win

    def unknown_set(config):
        config["benchmark"]["policies"]["robomimic_bc"]["train"]["train_set"] = "bass"

    with pytest.raises(ValueError, match=r"benchmark.policies.robomimic_bc.train.train_set: 'bass'"):
        _plan("laptop", unknown_set)


def test_the_benchmark_puts_each_policy_beside_the_named_models():
    laptop = _plan("laptop")
    members = params.benchmark_members(laptop)
    heads = {m["head"]: m for m in members}
    assert set(heads) == {
        "perceiver_bc none k0",
        "perceiver_bc base k6",
        "perceiver_bc none k0 no_vision",
        "perceiver_bc base k6 no_vision",
        "scripted_reference (privileged)",
        "robomimic_bc",
    }
    seeds = CONFIG["scales"]["laptop"]["experiments"]["modality_ablation"]["seeds"]  # the beside experiment's
    assert sum(m["head"] == "perceiver_bc base k6" for m in members) == len(seeds.get("base/k6/full", seeds["default"]))
    ref = heads["scripted_reference (privileged)"]
    assert (
        ref["tables"] == paths.benchmark_tables("scripted_reference", laptop.conditions)
        and ref["modalities"] == "no_vision"
    )
    assert ref["tables"][0] == "results/evaluate/benchmark/scripted_reference/canonical.csv"
    made = targets.targets(laptop)
    assert "results/figures/benchmark.png" in made["all"] and made["benchmark"] == targets.benchmark_target(laptop)
    assert set(paths.benchmark_tables("scripted_reference", laptop.conditions)) <= set(made["evaluate"])
    off = targets.targets(_plan("laptop", lambda c: c["benchmark"].update(in_all=False)))
    assert "results/figures/benchmark.png" not in off["all"] and off["benchmark"]
    job = params.benchmark_policy(laptop, "scripted_reference")
    assert job["policy"]["privileged"] is True and set(job["conditions"]) == set(laptop.conditions)


@pytest.mark.parametrize("edit, message", [
    (lambda c: c["benchmark"]["policies"]["scripted_reference"].update(modalities="touch"),
     "benchmark.policies.scripted_reference.modalities: unknown setting 'touch'"),
    (lambda c: c["benchmark"]["beside"].update(experiment="fig9"), "benchmark.beside.experiment: 'fig9' is not"),
    (lambda c: c["experiments"].update(benchmark=c["experiments"]["canonical"]), "'benchmark' is the benchmark's name"),
])  # fmt: skip
def test_benchmark_errors_name_the_key(edit, message):
    with pytest.raises(ValueError, match=message):
        _plan("laptop", edit)


def test_a_benchmark_policy_can_be_a_command_serving_it_from_its_own_process():
    command = "python policy_server.py --policy my_lab:make"
    s = _plan("laptop", lambda c: c["benchmark"]["policies"].update(mine={"command": command, "modalities": "full"}))
    assert params.benchmark_policy(s, "mine")["policy"]["command"] == command
    assert (
        "command" not in params.benchmark_policy(s, "scripted_reference")["policy"]
    )  # a factory entry's params unchanged
    with pytest.raises(ValueError, match="benchmark.policies.mine: a command-served policy cannot have train"):
        _plan("laptop", lambda c: c["benchmark"]["policies"].update(
            mine={"command": command, "train": {"trainer": "a.b:c", "train_set": "base"}}))  # fmt: skip


def test_a_stage_field_outside_the_finished_runs_params_reaches_them_only_where_set():
    """A field added to a stage config (schema + dataclass) reruns no finished job: its default
    leaves the params as they were; a value set in the config reaches them."""
    import dataclasses

    @dataclasses.dataclass(frozen=True)
    class Stage:
        a: int
        added: int = 3

    assert params.stage_fields(Stage, {"a": 1}, {}, {}) == {"a": 1}
    assert params.stage_fields(Stage, {"a": 1, "added": 3}, {}, {}) == {"a": 1}
    assert params.stage_fields(Stage, {"a": 1, "added": 4}, {}, {}) == {"a": 1, "added": 4}
    assert params.stage_fields(Stage, {}, {}, {"a": 2}) == {"a": 2}  # the job's values first
    with pytest.raises(ValueError, match=r"Stage.a: no value"):
        params.stage_fields(Stage, {}, {}, {})
    every = _plan(
        "laptop", lambda c: c["evaluate"].update(video_every=5)
    )  # EvaluateConfig's, not in the schema's defaults
    assert "video_every" not in params.evaluate(_plan("laptop"), "canonical")
    assert params.evaluate(every, "canonical")["video_every"] == 5
    assert "device" not in params.train(
        _plan("laptop"), "full", 0, 0
    )  # read by the job: moving to a GPU reruns nothing


def test_a_scale_is_typed_and_a_stray_key_is_named():
    laptop = _plan("laptop")
    assert laptop.sizes.train_seeds == tuple(CONFIG["scales"]["laptop"]["train_seeds"])
    assert isinstance(laptop.sizes.lr, float) and laptop.sizes.heads["perceiver_diffusion"]["budget"]

    def stray(config):
        config["scales"]["smoke"]["train_step"] = 5

    with pytest.raises(ValueError, match=r"scales.smoke: unknown key\(s\) \['train_step'\]"):
        _plan(edit=stray)

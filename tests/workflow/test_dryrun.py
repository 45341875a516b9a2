"""The workflow loads, plans the smoke scale, and rejects a config typo before running anything."""

import pathlib
import subprocess
import sys

import pytest
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _snakemake(*args: str, cwd: pathlib.Path = ROOT) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", str(ROOT / "Snakefile"), "-n", *args]
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=120)


def test_smoke_dry_run_plans_the_env_checks():
    out = _snakemake("--config", "scale=smoke", "--forceall")
    assert out.returncode == 0, out.stderr
    assert "env_demonstrator" in out.stdout and "env_gallery" in out.stdout


def test_config_typo_fails_with_the_key_named(tmp_path):
    cfg = yaml.safe_load((ROOT / "config/config.yaml").read_text())
    cfg["scales"]["smoke"]["demonstrator_episode"] = cfg["scales"]["smoke"].pop("demonstrator_episodes")
    bad = tmp_path / "config.yaml"
    bad.write_text(yaml.safe_dump(cfg))
    out = _snakemake("--configfile", str(bad), "--directory", str(tmp_path))
    assert out.returncode != 0
    assert "demonstrator_episode" in out.stderr + out.stdout


def test_unknown_scale_is_refused():
    out = _snakemake("--config", "scale=huge")
    assert out.returncode != 0 and "huge" in out.stderr + out.stdout


def test_overlapping_variation_instances_fail_the_dry_run(tmp_path):
    cfg = yaml.safe_load((ROOT / "config/config.yaml").read_text())
    cfg["variations"]["factors"]["body_shape"]["eval"][0]["peg"].append("cube")
    bad = tmp_path / "config.yaml"
    bad.write_text(yaml.safe_dump(cfg))
    out = _snakemake("--configfile", str(bad), "--directory", str(tmp_path))
    assert out.returncode != 0
    assert "body_shape: training and evaluation instances overlap" in out.stderr + out.stdout


def _broken(tmp_path, edit) -> str:
    """Dry-run a config changed by ``edit``; returns its output (the run must fail, nothing written)."""
    cfg = yaml.safe_load((ROOT / "config/config.yaml").read_text())
    edit(cfg)
    bad = tmp_path / "config.yaml"
    bad.write_text(yaml.safe_dump(cfg))
    out = _snakemake("--configfile", str(bad), "--directory", str(tmp_path))
    assert out.returncode != 0
    assert not (tmp_path / "results").exists()
    return out.stderr + out.stdout


def test_wrong_type_unknown_kind_and_too_large_k_are_named(tmp_path):
    def wrong_type(cfg):
        cfg["scales"]["laptop"]["train_steps"] = "many"

    def unknown_kind(cfg):
        cfg["variations"]["factors"]["camera_pose"]["eval"][0]["type"] = "camera_wobble"

    def large_k(cfg):
        cfg["experiments"]["augmentations"]["k"] = [0, 40]
        cfg["scales"]["laptop"]["experiments"]["augmentations"]["k"] = [0, 40]

    def unknown_set(cfg):
        cfg["experiments"]["canonical"]["train_sets"] = ["nothing"]

    assert "many" in _broken(tmp_path, wrong_type) and "train_steps" in _broken(tmp_path, wrong_type)
    assert "camera_pose.eval[0]" in _broken(tmp_path, unknown_kind)
    assert "experiments.augmentations.k: [40] exceed the 6" in _broken(tmp_path, large_k)
    assert "experiments.canonical.train_sets: unknown training set" in _broken(tmp_path, unknown_set)


def _cross_points_mm() -> list[list[float]]:
    import numpy as np

    from auginsert.env import objects

    coords = np.asarray(objects.shape_outline("cross").exterior.coords)[:-1] / objects.MM
    return [[round(float(x), 6), round(float(z), 6)] for x, z in coords]


def _point_eval_rotation(cfg):
    cfg["variations"]["factors"]["grasp_pose"]["train"][0]["y_rot_deg"] = [-10.0, 10.0]
    cfg["variations"]["factors"]["grasp_pose"]["eval"][0]["y_rot_deg"] = [0.0, 0.0]


def _renamed_cross(cfg):
    cfg["variations"]["factors"]["peg_hole_shape"]["eval"] = [
        {"type": "peg_hole_shape", "choices": ["plus"], "outlines": {"plus": _cross_points_mm()}}
    ]


def _foreign_training(cfg):
    entry = {"type": "peg_hole_shape", "choices": ["arrow"]}
    cfg["variations"]["factors"]["more_shapes"] = {"disjoint": False, "train": [entry], "eval": [entry]}
    cfg["variations"]["train_sets"]["more"] = ["more_shapes"]


def _no_eval(cfg):
    cfg["variations"]["factors"]["camera_pose"]["eval"] = []


def _repeated_seeds(cfg):
    cfg["scales"][cfg["scale"]]["train_seeds"] = [0, 0]


def _model_typo(cfg):
    cfg["train"]["model"]["dimm"] = 32


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (_point_eval_rotation, "variations.factors.grasp_pose: training and evaluation instances overlap"),
        (_renamed_cross, "variations.factors.peg_hole_shape: training and evaluation instances overlap"),
        (_foreign_training, "variations.train_sets.more: training entry 'more_shapes/peg_hole_shape'"),
        (_no_eval, "variations.factors.camera_pose.eval: no evaluation instance"),
        (_repeated_seeds, "train_seeds: [0, 0] repeats seed(s) [0]"),
        (_model_typo, "train.model (with scales.laptop.model): model 'perceiver_bc': unknown key(s) ['dimm']"),
    ],
    ids=lambda v: getattr(v, "__name__", ""),
)
def test_unsound_variation_sets_seeds_and_model_typos_fail_the_dry_run(tmp_path, edit, message):
    assert message in _broken(tmp_path, edit)


def test_each_experiment_is_a_target_that_plans_only_its_runs():
    out = _snakemake("canonical", "--config", "scale=smoke", "--forceall", "--quiet", "rules")
    assert out.returncode == 0, out.stderr
    jobs = dict(line.split()[:2] for line in out.stdout.splitlines() if len(line.split()) == 2)
    assert jobs["train_policy"] == "1" and jobs["evaluate_policy"] == "1" and jobs["figures_experiment"] == "1"
    # evaluate.job: condition, one evaluation job per (model, condition) instead of one per model
    out = _snakemake("canonical", "--config", "scale=smoke", "evaluate={job: condition}", "--forceall", "--quiet",
                     "rules")  # fmt: skip
    assert out.returncode == 0, out.stderr
    jobs = dict(line.split()[:2] for line in out.stdout.splitlines() if len(line.split()) == 2)
    assert jobs["evaluate_policy"] == "8"


def _readme_variation_recipe() -> dict:
    """The YAML block of the README's "Add a variation in YAML" recipe, as a user would paste it."""
    text = (ROOT / "README.md").read_text().split("**Add a variation in YAML.**", 1)[1]
    return yaml.safe_load(text.split("```yaml\n", 1)[1].split("```", 1)[0])


def test_the_readme_variation_recipe_trains_the_new_set_at_the_default_scale(tmp_path):
    cfg = yaml.safe_load((ROOT / "config/config.yaml").read_text())
    recipe = _readme_variation_recipe()["variations"]
    cfg["variations"]["factors"].update(recipe["factors"])
    cfg["variations"]["train_sets"].update(recipe["train_sets"])
    (new_set,) = recipe["train_sets"]
    cfg["experiments"]["train_sets"]["train_sets"].append(new_set)  # "add `friction` to an experiment's train_sets"
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(cfg))
    out = _snakemake("--configfile", str(path), "--directory", str(tmp_path))
    assert out.returncode == 0, out.stderr[-3000:]
    assert cfg["scale"] == "laptop" and "replaces experiments" not in out.stderr + out.stdout
    for seed in cfg["scales"]["laptop"]["train_seeds"]:
        assert f"results/train/{new_set}/k6/full/seed{seed}/checkpoint.pt" in out.stdout
    assert f"results/evaluate/none/k0/full/seed0/{next(iter(recipe['factors']))}.csv" in out.stdout


def test_a_scale_list_that_drops_listed_sets_is_named_in_the_dry_run(tmp_path):
    cfg = yaml.safe_load((ROOT / "config/config.yaml").read_text())
    cfg["scales"]["laptop"]["experiments"]["train_sets"]["train_sets"] = ["none", "base"]
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(cfg))
    out = _snakemake("--configfile", str(path), "--directory", str(tmp_path))
    assert out.returncode == 0, out.stderr[-3000:]
    assert "scales.*.experiments.train_sets.train_sets replaces experiments.train_sets.train_sets" in out.stderr


def _planned_jobs(stdout: str) -> list[dict]:
    """Each job of a dry run's printout: rule, outputs and resources."""
    jobs = []
    for block in stdout.split("\nrule ")[1:]:
        rule, _, body = block.partition(":\n")
        fields = dict(line.strip().split(": ", 1) for line in body.splitlines() if ": " in line and line[:4] == "    ")
        resources = dict(kv.split("=", 1) for kv in fields.get("resources", "").split(", ") if "=" in kv)
        jobs.append({"rule": rule.strip(), "output": fields.get("output", ""), "resources": resources})
    return jobs


@pytest.mark.parametrize("device, gpu", [("auto", "1"), ("cpu", "0")])
def test_every_training_and_evaluation_job_gets_its_slurm_resources(device, gpu):
    """Under the Slurm profile (paper scale, every head) each job that writes a checkpoint or an
    evaluation table asks for its stage's wall time, cores and memory, whatever its rule's name."""
    cfg = yaml.safe_load((ROOT / "config/config.yaml").read_text())
    out = _snakemake("--profile", str(ROOT / "profiles/slurm"), "--forceall", "--config", "scale=paper",
                     f"train={{device: {device}}}")  # fmt: skip
    assert out.returncode == 0, out.stderr[-3000:]
    jobs = _planned_jobs(out.stdout)
    runtime = cfg["scales"]["paper"]["runtime_min"]
    train = [j for j in jobs if "checkpoint.pt" in j["output"]]
    evaluate = [j for j in jobs if "results/evaluate/" in j["output"]]
    assert {j["rule"] for j in train} == {"train_policy", "train_policy_head"}
    assert {j["rule"] for j in evaluate} == {"evaluate_policy", "evaluate_policy_head", "evaluate_benchmark"}
    cpus = cfg["train"]["threads"] + 1 + cfg["train"]["rollout_workers"]
    for j in train:
        assert j["resources"] | {"runtime": str(runtime["train"]), "cpus_per_task": str(cpus), "gpu": gpu,
                                 "mem_mb": "6000"} == j["resources"], j  # fmt: skip
    for j in evaluate:
        assert j["resources"]["runtime"] == str(runtime["evaluate"]) and j["resources"]["mem_mb"] == "7000", j

"""The whole smoke-scale DAG for real, in a scratch directory: every stage, every figure, the report;
then a new variation factor and a new training set added only in the config reach the tables and
figures, and only the new work runs."""

import json
import pathlib
import subprocess
import sys

import h5py
import pandas as pd
import pytest
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[2]
CONFIG = yaml.safe_load((ROOT / "config/config.yaml").read_text())


def _snakemake(workdir: pathlib.Path, *args: str, config: pathlib.Path = ROOT / "config/config.yaml"):
    cmd = [
        sys.executable,
        "-m",
        "snakemake",
        *args,
        "--snakefile",
        str(ROOT / "Snakefile"),
        "--configfile",
        str(config),
    ]
    cmd += ["--directory", str(workdir), "--cores", "2", "--config", "scale=smoke"]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=1200)


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    workdir = tmp_path_factory.mktemp("smoke")
    out = _snakemake(workdir)
    assert out.returncode == 0, out.stderr[-4000:]
    return workdir


def test_one_dataset_and_one_policy_build_alone(tmp_path):
    target, policy = "results/augment/base/dataset.hdf5", "results/train/none/k0/full/seed0/checkpoint.pt"
    out = _snakemake(tmp_path, target, policy)
    assert out.returncode == 0, out.stderr[-3000:]
    assert not (tmp_path / "results/augment/visual").exists()  # only what the targets need
    assert not (tmp_path / "results/evaluate").exists()
    assert not list((tmp_path / "results/augment/base/shards").glob("*.hdf5"))  # shards are temporary
    summary = json.loads((tmp_path / "results/augment/base/summary.json").read_text())
    assert summary["demos"]["kept"] + sum(summary["demos"]["dropped"].values()) == 3
    with h5py.File(tmp_path / target, "r") as f:
        assert len(f["data"]) == 2 * summary["demos"]["kept"]  # canonical + 1 copy at smoke scale
    rounds = (tmp_path / "results/train/none/k0/full/seed0/metrics.jsonl").read_text().splitlines()
    assert len(rounds) == 2 and all("rollout_success" in json.loads(r) for r in rounds)  # smoke: 20 steps, every 10


def test_whole_dag_tables_and_figures(smoke):
    success = pd.read_csv(smoke / "results/aggregate/success.csv")
    conditions = ["canonical", *CONFIG["variations"]["factors"], "all_variations"]
    assert set(success.condition) == set(conditions)
    assert set(success.experiment) == set(CONFIG["experiments"])
    assert (success.n_episodes == CONFIG["scales"]["smoke"]["eval_episodes"]).all()
    assert ((success.successes / success.n_episodes) == success.success_rate).all()
    summary = pd.read_csv(smoke / "results/aggregate/summary.csv")
    assert {"pct_change_mean", "pct_change_std", "success_std"} <= set(summary.columns)
    findings = pd.read_csv(smoke / "results/aggregate/findings.csv", keep_default_na=False)
    assert len(findings) == 6
    assert all(
        h in ("yes", "no", "not run") or h.startswith(("no (", "tie (", "undefined (", "within noise ("))
        for h in findings.holds
    )
    assert findings.holds.iloc[0] != "not run"  # the canonical model is always there
    for name in CONFIG["experiments"]:
        assert (smoke / f"results/figures/{name}.png").stat().st_size > 5000
        assert (smoke / f"results/figures/{name}.pdf").read_bytes()[:4] == b"%PDF"
    table = pd.read_csv(smoke / "results/evaluate/none/k0/full/seed0/grasp_pose.csv")
    assert len(table) == CONFIG["scales"]["smoke"]["eval_episodes"] and table.variations.str.contains("grasp").all()
    curve = smoke / "results/figures/learning_curves/none/k0/full/seed0.png"  # one per training run
    assert curve.read_bytes()[:4] == b"\x89PNG"
    # every head of train.heads trained, evaluated under every condition and aggregated (policy_heads)
    heads = success[success.experiment == "policy_heads"]
    assert set(heads["head"]) == {"perceiver_bc", *CONFIG["train"]["heads"]}
    for head in CONFIG["train"]["heads"]:
        folder = smoke / f"results/evaluate/heads/{head}/none/k0/full/seed0"
        assert {p.stem for p in folder.glob("*.csv")} == set(conditions)
        assert json.loads((folder / "canonical.json").read_text())["model"]["head"] == head
        assert (smoke / f"results/figures/learning_curves/heads/{head}/none/k0/full/seed0.png").is_file()
    assert set(success.loc[success["head"] != "perceiver_bc", "experiment"]) == {"policy_heads"}
    assert not (smoke / "results/evaluate/none/k0/full/seed0/canonical.json").read_text().count('"head"')
    # the benchmark: the privileged reference and robomimic's BC (trained by robomimic's own code
    # on base) on every condition beside the canonical-data model
    gaps = pd.read_csv(smoke / "results/aggregate/benchmark/gaps.csv")
    assert set(gaps["head"]) == {"scripted_reference (privileged)", "robomimic_bc", "perceiver_bc none k0"}
    trained = json.loads((smoke / "results/train/benchmark/robomimic_bc/trained.json").read_text())
    assert trained["kwargs"]["steps"] == CONFIG["scales"]["smoke"]["train_steps"]
    assert (smoke / trained["checkpoint"]).is_file() and trained["dataset"] == "results/augment/base/dataset.hdf5"
    assert set(gaps.condition) == set(conditions) and gaps.loc[gaps.condition != "canonical", "margin"].notna().all()
    reference = pd.read_csv(smoke / "results/evaluate/benchmark/scripted_reference/grasp_pose.csv")
    assert reference[["variations", "initial"]].equals(table[["variations", "initial"]])  # the models' episodes
    assert (smoke / "results/figures/benchmark.png").stat().st_size > 5000
    report = _snakemake(smoke, "--report", str(smoke / "report.html"))
    assert report.returncode == 0, report.stderr[-3000:]
    html = (smoke / "report.html").read_text()
    assert "modality_ablation" in html and "Grasp Pose" in CONFIG["experiments"]["canonical"]["caption"]


def test_the_readme_results_come_from_a_finished_run(smoke, tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text(
        "# t\n\n<!-- run:begin -->\nSTALE-RUN\n<!-- run:end -->\n\n<!-- figures:begin -->\nSTALE-FIGURES\n"
        "<!-- figures:end -->\n\n<!-- findings:begin -->\nSTALE-TABLE\n<!-- findings:end -->\n\n"
        "<!-- scales:begin -->\nSTALE-SCALES\n<!-- scales:end -->\n\nrest\n"
    )
    cmd = [sys.executable, str(ROOT / "scripts/readme_results.py"), str(smoke / "results"),
           "--docs", str(tmp_path / "docs"), "--readme", str(readme), "--run", "the smoke run"]  # fmt: skip
    out = subprocess.run(cmd, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    for name in ("canonical", "train_sets", "augmentations", "modality_ablation"):
        assert (tmp_path / f"docs/{name}.png").read_bytes() == (smoke / f"results/figures/{name}.png").read_bytes()
    findings = pd.read_csv(smoke / "results/aggregate/findings.csv", keep_default_na=False)
    text = readme.read_text()
    assert not any(f"STALE-{b}" in text for b in ("RUN", "FIGURES", "TABLE", "SCALES")) and text.endswith("rest\n")
    # findings: header + rows; figures: header + 4 rows; scales: header + 8 rows
    assert text.count("\n| ") == len(findings) + 1 + 5 + 9
    run = json.loads((tmp_path / "docs/run.json").read_text())  # read from what the smoke run wrote
    assert run["trainings"] == len(list((smoke / "results/train").rglob("seed*/checkpoint.pt")))  # the heads' too
    assert run["wall_s"] > 0 and run["precision"] in ("bf16", "fp32") and run["cpu"]
    assert "(a model it needs is not in this run)" in text  # the smoke grid has no noise set, no no_vision
    assert all(f"**{h}**" in text for h in findings.holds) and "the smoke run" in (tmp_path / "docs/RUN.md").read_text()
    partial = tmp_path / "partial"
    (partial / "aggregate").mkdir(parents=True)
    out = subprocess.run([*cmd[:2], str(partial), *cmd[3:]], capture_output=True, text=True)
    assert out.returncode == 1 and "not a finished run, missing:" in out.stderr
    assert readme.read_text() == text  # nothing written
    # --heads: the policy_heads figure and tables to their own page (another run's; the README links it)
    out = subprocess.run([*cmd, "--heads"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    figure = (smoke / "results/figures/policy_heads.png").read_bytes()
    assert (tmp_path / "docs/policy_heads.png").read_bytes() == figure
    page = (tmp_path / "docs/RUN_policy_heads.md").read_text()
    assert "| None | ACT | success | 0." in page and "| None | Diffusion | F/T-limit" in page
    assert "| none | perceiver_diffusion | all_variations |" in page and readme.read_text() == text  # README as it was


def test_a_new_factor_and_training_set_from_config_alone(smoke, tmp_path):
    cfg = yaml.safe_load((ROOT / "config/config.yaml").read_text())
    entry = {"type": "model_attribute", "element": "geom", "names": ["peg_col*", "hole_col*"],
             "attribute": "friction", "component": 0}  # fmt: skip
    cfg["variations"]["factors"]["object_friction"] = {
        "disjoint": True,
        "train": [{**entry, "range": [0.005, 0.02]}],
        "eval": [{**entry, "range": [0.2, 0.4]}],
    }
    cfg["variations"]["train_sets"]["friction"] = ["object_friction"]
    cfg["experiments"]["train_sets"]["train_sets"].append("friction")  # the README's words, nothing at the scale
    path = tmp_path / "config.yaml"
    path.write_text(yaml.safe_dump(cfg))
    plan = _snakemake(smoke, "-n", "--quiet", "rules", config=path)
    assert plan.returncode == 0, plan.stderr[-3000:]
    # No demo, no existing dataset and no existing policy is rebuilt: the new set trains once.
    jobs = dict(line.split()[:2] for line in plan.stdout.splitlines() if len(line.split()) == 2)
    assert "demos_collect" not in jobs and jobs["train_policy"] == "1" and jobs["augment_merge"] == "1"
    out = _snakemake(smoke, config=path)
    assert out.returncode == 0, out.stderr[-4000:]
    success = pd.read_csv(smoke / "results/aggregate/success.csv")
    assert "object_friction" in set(success.condition)
    assert "friction" in set(success[success.experiment == "train_sets"].train_set)

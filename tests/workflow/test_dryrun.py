"""The workflow loads, plans the smoke scale, and rejects a config typo before running anything."""

import pathlib
import subprocess
import sys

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

"""The ``auginsert`` console command: every verb dispatches, bad input exits 2 naming it, and the
modules' ``python -m`` entry points still run the same verbs."""

import pathlib
import subprocess
import sys
import tomllib

import pytest

from auginsert import cli

ROOT = pathlib.Path(__file__).resolve().parents[2]
SUCCESS = ROOT / "docs/results/success.csv"
HEADS = ROOT / "docs/results/policy_heads_success.csv"


def test_the_console_script_is_the_cli():
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts == {"auginsert": "auginsert.cli:main"}


def test_help_lists_every_verb(capsys):
    assert cli.main(["--help"]) == 0
    out = capsys.readouterr().out
    assert all(verb in out for verb in cli.VERBS)


def test_an_unknown_verb_is_refused_naming_it(capsys):
    assert cli.main(["nope"]) == 2 and "unknown verb 'nope'" in capsys.readouterr().err
    assert cli.main([]) == 2


def test_findings_of_a_success_table(capsys):
    assert cli.main(["findings", str(SUCCESS)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("| finding | paper | ours | holds") and len(out) == 2 + 6


def test_heads_against_bc_mlp(capsys):
    assert cli.main(["heads", str(HEADS)]) == 0
    assert "| perceiver_act |" in capsys.readouterr().out


@pytest.mark.parametrize("verb", ["findings", "heads"])
def test_a_missing_table_exits_2_naming_it(verb, tmp_path, capsys):
    with pytest.raises(SystemExit) as stop:
        cli.main([verb, str(tmp_path / "none.csv")])
    assert stop.value.code == 2 and "none.csv" in capsys.readouterr().err


def test_progress_before_anything_is_evaluated_says_so(tmp_path, capsys):
    code = cli.main(["progress", "--config", str(ROOT / "config/config.yaml"), "--results", str(tmp_path),
                     "--scale", "smoke", "--out", str(tmp_path / "so_far")])  # fmt: skip
    assert code == 2 and "no experiment member has all its evaluation tables" in capsys.readouterr().err
    assert not (tmp_path / "so_far").exists()


def test_python_dash_m_runs_the_same_verb():
    out = subprocess.run([sys.executable, "-m", "auginsert.aggregate.findings", str(SUCCESS)],
                         capture_output=True, text=True, timeout=120)  # fmt: skip
    assert out.returncode == 0 and out.stdout.startswith("| finding | paper | ours | holds")


def test_the_galleries_render_to_the_path_given(tmp_path, capsys):
    """`auginsert gallery` and `variation-gallery` (the docs' pictures) render real PNGs."""
    assert cli.main(["variation-gallery", str(tmp_path / "v.png"), "--instances", "1"]) == 0
    assert (tmp_path / "v.png").read_bytes()[:4] == b"\x89PNG"

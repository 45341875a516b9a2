"""Hygiene the CI enforces: ruff (lint + format), snakefmt and `snakemake --lint` are clean."""

import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
BIN = pathlib.Path(sys.executable).parent
PY_DIRS = ["auginsert", "tests", "benchmarks", "scripts", "workflow"]


@pytest.mark.parametrize(
    "cmd",
    [
        [str(BIN / "ruff"), "check", *PY_DIRS],
        [str(BIN / "ruff"), "format", "--check", *PY_DIRS],
        [str(BIN / "snakefmt"), "--check", "Snakefile", "workflow/rules"],
        [sys.executable, "-m", "snakemake", "--lint"],
    ],
    ids=["ruff", "ruff-format", "snakefmt", "snakemake-lint"],
)
def test_clean(cmd):
    out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, (out.stdout + out.stderr)[-3000:]

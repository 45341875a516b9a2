"""Provenance written beside every result: package version, git commit, seeds."""

from __future__ import annotations

import pathlib
import subprocess

from auginsert import __version__


def git_commit() -> str:
    """The repository's HEAD commit (with ``-dirty`` when the tree has changes), or ``unknown``."""
    root = pathlib.Path(__file__).resolve().parents[2]
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10)
        dirty = subprocess.run(["git", "status", "--porcelain"], cwd=root, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    if sha.returncode != 0:
        return "unknown"
    return sha.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")


def provenance(**seeds: int) -> dict:
    """``{"version", "git_commit", **seeds}`` for a checkpoint or a results folder."""
    return {"version": __version__, "git_commit": git_commit(), **seeds}

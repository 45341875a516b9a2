"""Provenance written beside every result: package version, git commit, seeds."""

from __future__ import annotations

import json
import pathlib
import subprocess

from auginsert import __version__
from auginsert.utils.atomic import atomic_path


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


def write_job_meta(output: str | pathlib.Path, rule: str, wildcards: dict, params: dict, scale: str) -> pathlib.Path:
    """``<output>.meta.json`` beside a Snakemake job's first output: its rule, wildcards, resolved config
    slice (the params, seeds included), scale and provenance, so every results folder says how it was made."""
    path = pathlib.Path(output)
    meta = path.with_name(path.name + ".meta.json")
    record = {"rule": rule, "scale": scale, "wildcards": dict(wildcards), "config": params, **provenance()}
    with atomic_path(meta) as tmp:
        tmp.write_text(json.dumps(record, indent=1, sort_keys=True, default=str) + "\n")
    return meta


def record_snakemake_job(smk) -> pathlib.Path:
    """:func:`write_job_meta` for the ``snakemake`` object of a workflow script."""
    params = {k: v for k, v in smk.params.items()}
    return write_job_meta(smk.output[0], smk.rule, dict(smk.wildcards.items()), params, smk.config.get("scale", ""))

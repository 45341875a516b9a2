"""scripts/compare_findings.py: two runs' findings side by side, from findings.csv or success.csv."""

import importlib.util
import pathlib

import pandas as pd
import pytest

from auginsert import aggregate

ROOT = pathlib.Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("compare_findings", ROOT / "scripts/compare_findings.py")
compare_findings = importlib.util.module_from_spec(spec)
spec.loader.exec_module(compare_findings)


def _success(path, canonical_rate):
    """One experiment's success table: none/k0 full and no_touch, 2 seeds, canonical and Grasp Pose."""
    rows = []
    for modalities, scale in (("full", 1.0), ("no_touch", 0.5)):
        for seed in (0, 1):
            for condition, rate in (("canonical", canonical_rate * scale), ("grasp_pose", 0.25 * scale)):
                n = 20
                rows.append({"experiment": "modality_ablation", "train_set": "none", "k": 0,
                             "modalities": modalities, "head": "perceiver_bc", "seed": seed, "condition": condition,
                             "n_episodes": n, "successes": round(rate * n), "success_rate": round(rate * n) / n,
                             "strict_successes": round(rate * n), "strict_success_rate": round(rate * n) / n,
                             "limit_failures": 0, "limit_failure_rate": 0.0, "peak_force_n": 40.0,
                             "success_steps": 60.0, "model": f"none/k0/{modalities}/seed{seed}"})  # fmt: skip
    pd.DataFrame(rows, columns=aggregate.SUCCESS_COLUMNS).to_csv(path, index=False)
    return path


def test_a_success_table_is_judged_and_its_models_listed(tmp_path):
    a, b = _success(tmp_path / "a.csv", 0.9), _success(tmp_path / "b.csv", 0.6)
    (fa, sa), (fb, sb) = compare_findings.read(a), compare_findings.read(b)
    assert "No Touch the largest % drop of the single-modality removals in most conditions" in set(fa["finding"])
    rows = compare_findings.table({"ours": fa, "authors": fb}).splitlines()
    assert rows[0].startswith("| finding | ours: holds") and len(rows) == 2 + len(fa)
    lines = compare_findings.success_markdown({"ours": sa, "authors": sb}, "modality_ablation").splitlines()
    assert lines[0] == "| model | run | seeds | canonical | grasp_pose |"
    assert lines[2:] == ["| none/k0/full | ours | 2 | 0.90 | 0.25 |", "| none/k0/full | authors | 2 | 0.60 | 0.25 |",
                         "| none/k0/no_touch | ours | 2 | 0.45 | 0.10 |",
                         "| none/k0/no_touch | authors | 2 | 0.30 | 0.10 |"]  # fmt: skip


def test_a_findings_table_reads_as_it_is_and_other_files_are_refused(tmp_path):
    findings = pd.DataFrame([{"finding": "f", "paper": "p", "ours": "o", "holds": "yes", "effect": 1.0, "margin": 0.5}])
    findings.to_csv(tmp_path / "findings.csv", index=False)
    frame, success = compare_findings.read(tmp_path / "findings.csv")
    assert success is None and frame.loc[0, "holds"] == "yes"
    pd.DataFrame({"x": [1]}).to_csv(tmp_path / "other.csv", index=False)
    with pytest.raises(SystemExit, match="neither a findings.csv nor a success.csv"):
        compare_findings.read(tmp_path / "other.csv")
    with pytest.raises(SystemExit, match="no model of experiment 'canonical'"):
        s = compare_findings.read(_success(tmp_path / "s.csv", 0.9))[1]
        compare_findings.success_markdown({"a": s, "b": s}, "canonical")

"""scripts/compare_policies.py: one row per policy, the conditions as columns, separated gaps shown."""

import importlib.util
import pathlib

import pandas as pd
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("compare_policies", ROOT / "scripts/compare_policies.py")
compare_policies = importlib.util.module_from_spec(spec)
spec.loader.exec_module(compare_policies)


def _gaps():
    rows = []
    conditions = ("canonical", "grasp_pose", "body_shape")
    for head, seeds, values in (("bc", 6, (0.9, 0.3, 0.85)), ("act", 1, (0.5, 0.45, 0.5))):
        verdicts = ("", "drop" if head == "bc" else "within noise", "within noise")
        for condition, success, verdict in zip(conditions, values, verdicts, strict=True):
            rows.append({"head": head, "condition": condition, "n_seeds": seeds, "n_episodes": 20 * seeds,
                         "success": success, "gap": success - values[0], "margin": 0.14,
                         "verdict": verdict})  # fmt: skip
    return pd.DataFrame(rows)


def test_a_row_per_policy_with_its_separated_gaps():
    text = compare_policies.table(_gaps(), ["act", "bc"])
    lines = text.splitlines()
    assert lines[0] == "| policy | seeds x episodes | canonical | grasp_pose | body_shape |"
    assert lines[2] == "| act | 1 x 20 | 0.50 | 0.45 | 0.50 |"
    assert lines[3] == "| bc | 6 x 20 | 0.90 | 0.30 (-0.60, 95% +-0.14) | 0.85 |"


def test_an_unknown_policy_is_named():
    with pytest.raises(SystemExit, match=r"no head \['dp'\]"):
        compare_policies.table(_gaps(), ["dp"])

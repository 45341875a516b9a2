"""The paper-findings check on summary tables built the way the aggregate stage builds them."""

import pandas as pd
import pytest

from auginsert.aggregate import summary_table
from auginsert.aggregate.findings import findings_table, to_markdown

FACTORS = ("grasp_pose", "peg_hole_shape", "body_shape", "scene_appearance", "camera_pose", "sensor_noise")


def _rows(experiment, train_set, k, modalities, rates):
    return [
        {"experiment": experiment, "train_set": train_set, "k": k, "modalities": modalities, "seed": 0,
         "condition": cond, "n_episodes": 20, "successes": round(20 * r), "success_rate": r,
         "strict_successes": round(20 * r), "strict_success_rate": r, "model": "m"}
        for cond, r in rates.items()
    ]  # fmt: skip


def _rates(canonical, grasp, others=0.8, all_variations=0.1):
    return {"canonical": canonical, "grasp_pose": grasp, **{f: others for f in FACTORS[1:]},
            "all_variations": all_variations}  # fmt: skip


def _paper_like() -> pd.DataFrame:
    rows = _rows("canonical", "none", 0, "full", _rates(0.95, 0.1))
    for train_set, grasp in (
        ("none", 0.1),
        ("visual", 0.1),
        ("noise", 0.05),
        ("base", 0.7),
        ("base_visual_noise", 0.9),
    ):
        k = 0 if train_set == "none" else 6
        rows += _rows("train_sets", train_set, k, "full", _rates(0.95, grasp))
    for k, grasp in ((0, 0.1), (3, 0.5), (6, 0.7)):
        rows += _rows("augmentations", "none" if k == 0 else "base", k, "full", _rates(0.95, grasp))
    for train_set, k in (("none", 0), ("base", 6)):
        rows += _rows("modality_ablation", train_set, k, "full", _rates(0.95, 0.6))
        rows += _rows("modality_ablation", train_set, k, "no_vision", _rates(0.9, 0.6))
        rows += _rows("modality_ablation", train_set, k, "no_touch", _rates(0.9, 0.05, others=0.4, all_variations=0.02))
    return summary_table(pd.DataFrame(rows))


def test_paper_like_results_hold_every_finding():
    table = findings_table(_paper_like())
    assert list(table["holds"]) == ["yes"] * 6, to_markdown(table)
    assert table.loc[2, "ours"].startswith("base ")  # the smallest grasp drop comes first
    assert "base_visual_noise" not in table.loc[2, "ours"]  # it holds grasp variations too: not compared


def test_each_finding_fails_when_its_pattern_is_broken():
    summary = _paper_like()
    grid = summary.set_index(["experiment", "train_set", "k", "modalities", "condition"])

    def set_rate(key, rate):
        grid.loc[key, "success_mean"] = rate

    set_rate(("canonical", "none", 0, "full", "canonical"), 0.5)  # 1: canonical not high
    set_rate(("canonical", "none", 0, "full", "camera_pose"), 0.0)  # 2: camera breaks it more
    grid.loc[("train_sets", "visual", 6, "full", "grasp_pose"), "pct_change_mean"] = 0.0  # 3: visual helps most
    set_rate(("augmentations", "base", 6, "full", "grasp_pose"), 0.0)  # 4: falls from k=3 to k=6
    set_rate(("modality_ablation", "base", 6, "no_vision", "canonical"), 0.0)  # 6 (base panel)
    for cond in ("grasp_pose", *FACTORS[1:], "all_variations"):
        set_rate(("modality_ablation", "base", 6, "no_vision", cond), 0.0)
        grid.loc[("modality_ablation", "base", 6, "no_touch", cond), "pct_change_mean"] = 0.0  # 5: no drop
    table = findings_table(grid.reset_index())
    assert list(table["holds"]) == ["no"] * 6, to_markdown(table)


def test_a_tie_for_the_largest_drop_is_named():
    grid = _paper_like().set_index(["experiment", "condition"]).sort_index()
    grid.loc[("canonical", "camera_pose"), "success_mean"] = 0.1
    row = findings_table(grid.reset_index()).iloc[1]
    assert row["holds"] == "tie (camera_pose, grasp_pose)"


def test_a_change_without_canonical_success_is_undefined():
    grid = _paper_like().set_index(["experiment", "train_set", "condition"]).sort_index()
    grid.loc[("train_sets", "base", "grasp_pose"), "pct_change_mean"] = float("nan")
    row = findings_table(grid.reset_index()).loc[2]
    assert row["holds"] == "undefined (canonical success 0: base)" and row["ours"].endswith("base n/a")


@pytest.mark.parametrize("experiment", ["canonical", "train_sets", "augmentations", "modality_ablation"])
def test_missing_experiments_are_not_run_not_failed(experiment):
    summary = _paper_like()
    table = findings_table(summary[summary["experiment"] != experiment])
    expected = {"canonical": [0, 1], "train_sets": [2], "augmentations": [3], "modality_ablation": [4, 5]}[experiment]
    assert (table.loc[expected, "holds"] == "not run").all()
    assert (table.drop(index=expected)["holds"] == "yes").all()


def test_patterns_within_the_episode_noise_are_not_called_held():
    grid = _paper_like().set_index(["experiment", "train_set", "k", "modalities", "condition"]).sort_index()
    grid.loc[("canonical", "none", 0, "full", "canonical"), "success_mean"] = 0.85  # 17/20: could be < 0.8
    grid.loc[("canonical", "none", 0, "full", "camera_pose"), "success_mean"] = 0.15  # 0.05 above grasp_pose
    for cond in ("canonical", "grasp_pose", *FACTORS[1:], "all_variations"):  # all-zero panel: a tie
        for modalities in ("full", "no_vision", "no_touch"):
            grid.loc[("modality_ablation", "none", 0, modalities, cond), "success_mean"] = 0.0
            grid.loc[("modality_ablation", "none", 0, modalities, cond), "pct_change_mean"] = float("nan")
    table = findings_table(grid.reset_index())
    assert table.loc[0, "holds"].startswith("within noise (by 0.05, 2 SE 0.1")
    assert table.loc[1, "holds"].startswith("within noise (by 0.05")
    assert table.loc[4, "holds"] == "no"  # 0.00 is not below 0.00
    assert table.loc[5, "holds"] == "no"


def test_the_noise_of_a_rate_shrinks_with_its_episodes():
    from auginsert.aggregate.findings import standard_error

    assert standard_error(0.0, 20) > 0 and standard_error(1.0, 20) > 0  # 0/20 is not exact
    assert standard_error(0.5, 100) < standard_error(0.5, 20)


def test_a_modality_panel_with_a_model_missing_is_judged_on_the_others():
    summary = _paper_like()  # what a partial run (auginsert.aggregate.progress) gives: base has no no_touch
    partial = summary[~((summary["experiment"] == "modality_ablation") & (summary["train_set"] == "base")
                        & (summary["modalities"] == "no_touch"))]  # fmt: skip
    table = findings_table(partial)
    assert list(table.loc[[4, 5], "holds"]) == ["yes", "yes"], to_markdown(table)
    assert table.loc[4, "ours"].endswith("base: not run") and table.loc[5, "ours"].endswith("base: not run")

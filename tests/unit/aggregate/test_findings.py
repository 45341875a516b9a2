"""The paper-findings check on hand-made per-seed success tables (the rows of success.csv)."""

import math
import subprocess
import sys

import pandas as pd
import pytest

from auginsert.aggregate import summary_table
from auginsert.aggregate.findings import COLUMNS, findings_table, to_markdown
from auginsert.stats import binomial_variance, pct_change_values, quantile

FACTORS = ("grasp_pose", "peg_hole_shape", "body_shape", "scene_appearance", "camera_pose", "sensor_noise")
PANELS = (("none", 0), ("base", 6))
SEEDS = 6  # seeds of a model whose counts are the same on every seed (the laptop design's, power.md)


def _counts(canonical=19, grasp=2, others=16, all_variations=2, **override):
    """Successes of 20 per condition: an int is the same on every seed, a tuple is one per seed."""
    counts = {"canonical": canonical, "grasp_pose": grasp, **{f: others for f in FACTORS[1:]}}
    return {**counts, "all_variations": all_variations, **override}


def _table(models, n=20):
    """success.csv rows of ``models``: (experiment, train_set, k, modalities) -> condition -> successes."""
    rows = []
    for (experiment, train_set, k, modalities), counts in models.items():
        n_seeds = max((len(c) for c in counts.values() if isinstance(c, tuple)), default=SEEDS)
        for seed in range(n_seeds):
            for condition, c in counts.items():
                s = c[seed] if isinstance(c, tuple) else c
                rows.append({"experiment": experiment, "train_set": train_set, "k": k, "modalities": modalities,
                             "seed": seed, "condition": condition, "n_episodes": n, "successes": s,
                             "success_rate": s / n, "strict_successes": s, "strict_success_rate": s / n,
                             "head": "perceiver_bc", "limit_failures": 0, "limit_failure_rate": 0.0,
                             "peak_force_n": 30.0, "success_steps": 60.0,
                             "model": f"{train_set}/k{k}/{modalities}/seed{seed}"})  # fmt: skip
    return pd.DataFrame(rows)


def _paper_like():
    """Six seeds of every model, 20 episodes each, with every finding held by a wide margin."""
    models = {("canonical", "none", 0, "full"): _counts()}
    for train_set, k, grasp in (("none", 0, 2), ("visual", 6, 2), ("noise", 6, 1), ("visual_noise", 6, 3),
                                ("base", 6, 15), ("base_visual_noise", 6, 18)):  # fmt: skip
        models[("train_sets", train_set, k, "full")] = _counts(grasp=grasp)
    for k, grasp in ((0, 2), (3, 10), (6, 15)):
        models[("augmentations", "base", k, "full")] = _counts(grasp=grasp)
    for train_set, k in PANELS:
        models[("modality_ablation", train_set, k, "full")] = _counts(grasp=12, others=12, all_variations=12)
        models[("modality_ablation", train_set, k, "no_vision")] = _counts(18, grasp=12, others=12, all_variations=12)
        models[("modality_ablation", train_set, k, "no_touch")] = _counts(18, grasp=1, others=1, all_variations=1)
    return models


def _holds(models):
    return list(findings_table(_table(models))["holds"])


def test_paper_like_results_hold_every_finding():
    table = findings_table(_table(_paper_like()))
    assert list(table.columns) == list(COLUMNS)
    assert list(table["holds"]) == ["yes"] * 6, to_markdown(table)
    # canonical 19/20 on every seed: no seed spread, so the t-interval's variance is the binomial floor
    assert table.loc[0, "effect"] == pytest.approx(0.15)
    assert table.loc[0, "margin"] == pytest.approx(quantile(SEEDS) * math.sqrt(binomial_variance(19, 20) / SEEDS))
    assert table.loc[2, "effect"] == pytest.approx(100 * (15 - 2) / 19)  # base's gain on none, % points
    assert "base_visual_noise" not in table.loc[2, "ours"]  # it holds grasp variations too: not compared


@pytest.mark.parametrize(
    ("finding", "model", "counts"),
    [
        (0, ("canonical", "none", 0, "full"), _counts(canonical=15)),  # 0.75 < 0.8
        (1, ("canonical", "none", 0, "full"), _counts(camera_pose=0)),  # camera breaks it more
        (2, ("train_sets", "visual", 6, "full"), _counts(grasp=15)),  # visual augmentation helps too
        (3, ("augmentations", "base", 6, "full"), _counts(grasp=2)),  # falls from k=3 to k=6
        (4, ("modality_ablation", "base", 6, "no_touch"), _counts(18, grasp=12, others=12, all_variations=12)),
        (5, ("modality_ablation", "base", 6, "no_vision"), _counts(19, grasp=6, others=6, all_variations=6)),
    ],
)
def test_each_finding_fails_when_its_pattern_is_broken(finding, model, counts):
    models = {**_paper_like(), model: counts}
    holds = _holds(models)
    assert holds[finding].startswith("no") and holds[:finding] + holds[finding + 1 :] == ["yes"] * 5, holds


def test_two_seeds_cannot_hold_a_claim_that_twenty_can():
    # canonical 19/20 and 17/20 alternating: the same per-seed spread and the same mean (0.90) with
    # 2 or 20 seeds; t with 1 degree of freedom is 12.7, with 19 it is 2.09
    model = ("canonical", "none", 0, "full")
    two = findings_table(_table({**_paper_like(), model: _counts(canonical=(19, 17))}))
    twenty = findings_table(_table({**_paper_like(), model: _counts(canonical=(19, 17) * 10)}))
    assert two.loc[0, "effect"] == pytest.approx(0.1) == twenty.loc[0, "effect"]
    assert two.loc[0, "holds"].startswith("within noise (by 0.10") and two.loc[0, "margin"] > 0.5
    assert twenty.loc[0, "holds"] == "yes" and twenty.loc[0, "margin"] < 0.05


def test_seed_spread_that_swamps_a_difference_leaves_it_within_noise():
    # grasp 0/20 and 14/20 on two seeds, camera pose 16/20 on both: pooled as 40 episodes the 0.45
    # gap would be separated (2 SE ~0.20), but the seeds disagree by 0.70 about grasp
    models = {**_paper_like(), ("canonical", "none", 0, "full"): _counts(grasp=(0, 14), others=19, camera_pose=16)}
    row = findings_table(_table(models)).loc[1]
    pooled = 2 * math.sqrt(binomial_variance(14, 40) + binomial_variance(32, 40))
    assert pooled < 0.45
    assert row["holds"].startswith("within noise (by 0.45")
    assert row["effect"] == pytest.approx(0.45)
    # per seed camera - grasp is 0.80 and 0.10 (one model: paired): s^2 = 0.245 over the binomial floor
    assert row["margin"] == pytest.approx(quantile(2) * math.sqrt(0.245 / 2))


def test_a_percent_change_carries_the_noise_of_its_canonical_rate():
    rows = _table({("canonical", "none", 0, "full"): {"canonical": (10,), "grasp_pose": (8,)}})
    values = pct_change_values(rows, ["grasp_pose"])
    delta = 200 * math.sqrt(binomial_variance(8, 20) + 0.8**2 * binomial_variance(10, 20))  # (100 / c) = 200
    assert values.value == pytest.approx(-20.0) and math.sqrt(values.variances.iloc[0]) == pytest.approx(delta)
    assert delta == pytest.approx(28.3, abs=0.1)  # grasp's noise alone: 100 SE(g) / c = 22.0
    assert 200 * math.sqrt(binomial_variance(8, 20)) == pytest.approx(22.0, abs=0.1)
    assert values.interval().margin == pytest.approx(1.959964 * delta, rel=1e-5)  # one seed: the normal quantile


def test_a_seed_without_canonical_success_makes_the_percent_change_undefined():
    # visual: 20/20 on both conditions with seed 0 and 0/20 with seed 1; dropping seed 1 gives visual
    # a 0 % change, the best of the sets
    collapsed = _counts(canonical=(20, 0), grasp=(20, 0))
    models = {**_paper_like(), ("train_sets", "visual", 6, "full"): collapsed}
    values = pct_change_values(_table({("e", "visual", 6, "full"): collapsed}), ["grasp_pose"])
    assert math.isnan(values.value) and values.collapsed == (1,)
    row = findings_table(_table(models)).loc[2]
    assert row["holds"] == "undefined (canonical success 0: visual seed 1)" and "visual n/a" in row["ours"]


def test_a_collapsed_modality_model_leaves_its_percent_change_undefined_and_no_touch_judged_on_success():
    collapsed = _counts(canonical=(18, 0), grasp=12, others=12, all_variations=12)
    models = {**_paper_like(), ("modality_ablation", "base", 6, "no_vision"): collapsed}
    table = findings_table(_table(models))
    # No Vision judged on success rates too: over the non-canonical conditions 0.60 against full's 0.60
    assert table.loc[5, "holds"] == "yes" and table.loc[5, "effect"] == pytest.approx(0.0)
    assert (
        "base: on success rates (canonical success 0: no_vision seed 1), full 0.60, no_vision 0.60"
        in (table.loc[5, "ours"])
    )
    assert table.loc[4, "holds"].startswith("within noise (lowest in 7 of 7")  # No Touch's 1 of 20 the lowest
    assert "base: on success rates (canonical success 0: no_vision seed 1), lowest of" in table.loc[4, "ours"]
    assert "in 7 of 7 (all_variations by 0.55" in table.loc[4, "ours"]


def test_a_no_touch_model_that_fails_everywhere_is_judged_on_success_rates():
    """The default run's base panel (298f6fd): No Touch at the force limit, one seed 0 canonical."""
    failing = _counts(canonical=(4, 0), grasp=(2, 2), others=(2, 1), all_variations=(3, 3))
    table = findings_table(_table({**_paper_like(), ("modality_ablation", "base", 6, "no_touch"): failing}))
    assert (
        "base: on success rates (canonical success 0: no_touch seed 1), lowest of no_touch, no_vision in 7 of 7"
        in (table.loc[4, "ours"])
    )
    assert table.loc[4, "holds"] == "yes"


def test_a_panel_where_nothing_succeeds_canonically_is_undefined_not_judged():
    """The authors' scaling's base panel (issue 50): every seed of every model 0 canonically."""
    models = _paper_like()
    for modalities in ("full", "no_vision", "no_touch"):
        models[("modality_ablation", "base", 6, modalities)] = _counts(canonical=0, grasp=(1, 0), others=0)
    table = findings_table(_table(models))
    assert table.loc[4, "holds"] == "undefined (base: no seed of no_touch, no_vision succeeds canonically)"
    assert table.loc[5, "holds"] == "undefined (base: no seed of full, no_vision succeeds canonically)"
    assert "none: lowest of no_touch, no_vision in 7 of 7" in table.loc[4, "ours"]  # the other panel still shown


def test_grasp_alone_cannot_be_the_largest_drop_nor_rise_the_most():
    models = _paper_like()
    only_grasp = {"canonical": 19, "grasp_pose": 2, "all_variations": 2}
    models[("canonical", "none", 0, "full")] = only_grasp
    for k in (0, 3, 6):
        models[("augmentations", "base", k, "full")] = {**only_grasp, "grasp_pose": 2 + 2 * k}
    table = findings_table(_table(models))
    assert table.loc[1, "holds"] == "not run" and "no other single factor" in table.loc[1, "ours"]
    assert table.loc[3, "holds"] == "not run"


def test_base_must_beat_no_augmentation_by_more_than_the_noise():
    models = {**_paper_like(), ("train_sets", "base", 6, "full"): _counts(grasp=4)}
    row = findings_table(_table(models)).loc[2]
    assert row["holds"].startswith("within noise") and row["effect"] == pytest.approx(100 * 2 / 19)


def test_grasp_must_rise_more_than_every_other_single_factor():
    models = _paper_like()
    models[("augmentations", "base", 0, "full")] = _counts(body_shape=4)
    models[("augmentations", "base", 6, "full")] = _counts(grasp=15, body_shape=19)  # body rises 0.75, grasp 0.65
    assert _holds(models)[3] == "no"
    models = _paper_like()
    models[("augmentations", "base", 0, "full")] = _counts(all_variations=0)
    models[("augmentations", "base", 6, "full")] = _counts(grasp=15, all_variations=20)  # set aside by the paper
    assert _holds(models)[3] == "yes"


def test_vision_only_is_not_an_individual_modality_but_no_prop_is():
    worse = _counts(18, grasp=0, others=0, all_variations=0)  # a larger % drop than No Touch everywhere
    vision_only = {**_paper_like(), **{("modality_ablation", *p, "vision_only"): worse for p in PANELS}}
    assert _holds(vision_only)[4] == "yes"
    no_prop = {**_paper_like(), **{("modality_ablation", *p, "no_prop"): worse for p in PANELS}}
    row = findings_table(_table(no_prop)).loc[4]
    assert row["holds"] == "no" and "lowest of no_prop, no_touch, no_vision in 0 of 7" in row["ours"]


def test_no_vision_is_judged_on_its_percent_change_not_its_success():
    # half the full model's success everywhere, canonical included: the same % change (-40 vs -37)
    halved = _counts(10, grasp=6, others=6, all_variations=6)
    row = findings_table(_table({**_paper_like(), **{("modality_ablation", *p, "no_vision"): halved
                                                     for p in PANELS}})).loc[5]  # fmt: skip
    assert row["holds"] == "yes" and "no_vision -40%" in row["ours"]
    # canonical as high as the full model's but a far larger drop (-63 vs -37): not comparable
    drop = _counts(19, grasp=7, others=7, all_variations=7)
    assert _holds({**_paper_like(), ("modality_ablation", "none", 0, "no_vision"): drop})[5] == "no"


def test_a_tie_for_the_largest_drop_is_named():
    models = {**_paper_like(), ("canonical", "none", 0, "full"): _counts(camera_pose=2)}
    assert _holds(models)[1] == "tie (camera_pose, grasp_pose)"


@pytest.mark.parametrize("experiment", ["canonical", "train_sets", "augmentations", "modality_ablation"])
def test_missing_experiments_are_not_run_not_failed(experiment):
    table = findings_table(_table({key: c for key, c in _paper_like().items() if key[0] != experiment}))
    expected = {"canonical": [0, 1], "train_sets": [2], "augmentations": [3], "modality_ablation": [4, 5]}[experiment]
    assert (table.loc[expected, "holds"] == "not run").all()
    assert (table.drop(index=expected)["holds"] == "yes").all()


def test_a_modality_panel_with_a_model_missing_is_judged_on_the_others():
    partial = {key: c for key, c in _paper_like().items() if key != ("modality_ablation", "base", 6, "no_touch")}
    table = findings_table(_table(partial))  # what a partial run (auginsert.aggregate.progress) gives
    assert list(table.loc[[4, 5], "holds"]) == ["yes", "yes"], to_markdown(table)
    assert table.loc[4, "ours"].endswith("base: not run") and table.loc[4, "ours"].startswith("none: ")


def test_a_summary_table_is_refused():
    with pytest.raises(ValueError, match="judged on success.csv"):
        findings_table(summary_table(_table(_paper_like())))


def test_the_command_line_prints_the_findings_of_a_success_csv(tmp_path):
    _table(_paper_like()).to_csv(tmp_path / "success.csv", index=False)
    cmd = [sys.executable, "-m", "auginsert.aggregate.findings", str(tmp_path / "success.csv")]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    assert out.startswith("| finding | paper | ours | holds | effect | margin |")
    assert "| canonical success high without augmentation (>= 0.8) | 0.987 |" in out

"""aggregate.heads: each policy head against BC-MLP per condition, with the findings' margins."""

import pandas as pd
import pytest

from auginsert.aggregate import heads
from auginsert.stats import binomial_variance, quantile


def _rows(head, condition, successes, limits, n=20):
    return [{"experiment": "policy_heads", "train_set": "none", "k": 0, "modalities": "full", "head": head,
             "seed": seed, "condition": condition, "n_episodes": n, "successes": s, "limit_failures": f}
            for seed, (s, f) in enumerate(zip(successes, limits, strict=True))]  # fmt: skip


def _four(*pair):
    """Four seeds: the pair twice."""
    return pair * 2


def test_a_head_is_better_worse_or_within_noise_of_the_baseline():
    success = pd.DataFrame([
        *_rows("perceiver_bc", "canonical", _four(19, 20), _four(1, 0)),
        *_rows("perceiver_bc", "grasp_pose", _four(6, 8), _four(2, 2)),
        *_rows("perceiver_act", "canonical", _four(18, 20), _four(0, 0)),
        *_rows("perceiver_act", "grasp_pose", _four(16, 18), _four(0, 1)),
        *_rows("perceiver_diffusion", "canonical", _four(4, 6), _four(15, 14)),
        *_rows("perceiver_diffusion", "grasp_pose", _four(7, 9), _four(3, 2)),
        {**_rows("perceiver_bc", "canonical", (0,), (0,))[0], "experiment": "canonical"},  # another experiment's
    ])  # fmt: skip
    table = heads.compare(success).set_index(["head", "condition"])
    assert len(table) == 4 and set(table.index.get_level_values("head")) == {"perceiver_act", "perceiver_diffusion"}
    act = table.loc[("perceiver_act", "grasp_pose")]
    assert act.success == pytest.approx(0.85) and act.baseline_success == pytest.approx(0.35)
    assert act.verdict == "better" and act.gap == pytest.approx(0.5)
    # paired seed by seed, the differences (+0.5 on every seed) do not spread: the t-interval's
    # variance is floored at the binomial variance of both heads' 20 episodes per seed
    floor = (binomial_variance(16, 20) + binomial_variance(18, 20) + binomial_variance(6, 20)
             + binomial_variance(8, 20)) / 2  # fmt: skip
    assert act.margin == pytest.approx(quantile(4) * (floor / 4) ** 0.5)
    diffusion = table.loc[("perceiver_diffusion", "canonical")]
    assert diffusion.verdict == "worse" and diffusion.limit_verdict == "more"
    assert table.loc[("perceiver_diffusion", "grasp_pose"), "verdict"] == "within noise"
    assert table.loc[("perceiver_act", "canonical"), "limit_verdict"] == "within noise"
    assert "| none | perceiver_act | grasp_pose | 0.85 (0.35) | +0.50," in heads.to_markdown(heads.compare(success))


def test_a_table_without_heads_or_baseline_is_refused():
    success = pd.DataFrame(_rows("perceiver_act", "canonical", (18, 20), (0, 0)))
    with pytest.raises(ValueError, match="no rows of the baseline head 'perceiver_bc'"):
        heads.compare(success)
    with pytest.raises(ValueError, match="no head column"):
        heads.compare(success.drop(columns="head"))
    with pytest.raises(ValueError, match="no rows of experiment 'policy_heads'"):
        heads.compare(success.assign(experiment="canonical"))

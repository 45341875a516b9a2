"""auginsert.stats: t-intervals over seeds, the binomial floor, pairing, Welch and the power prediction."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats as scipy_stats

from auginsert import stats
from auginsert.stats import SeedValues, binomial_variance, difference, mean_of, pct_change, predict, quantile, rates


def _values(xs, v=0.0):
    return SeedValues(pd.Series(xs, dtype=float), pd.Series([v] * len(xs), dtype=float))


def test_the_quantile_is_students_t_with_seeds_less_one_degrees_of_freedom():
    assert quantile(2) == pytest.approx(12.706, abs=1e-3)
    assert quantile(6) == pytest.approx(2.571, abs=1e-3)
    assert quantile(1) == pytest.approx(1.960, abs=1e-3)  # one seed: the episodes the units
    assert quantile(1000) == pytest.approx(1.962, abs=1e-3)


def test_the_interval_is_the_t_interval_when_the_seeds_spread_more_than_their_episodes():
    xs = [0.5, 0.7, 0.6, 0.9]
    interval = _values(xs, v=0.001).interval()
    expected = scipy_stats.t.interval(0.95, 3, loc=np.mean(xs), scale=scipy_stats.sem(xs))
    assert (interval.low, interval.high) == pytest.approx(expected)
    assert interval.df == 3 and interval.n_seeds == 4


def test_seeds_that_tie_keep_the_binomial_margin_of_their_episodes():
    tied = rates(pd.Series([20.0, 20.0]), pd.Series([20.0, 20.0])).interval()
    assert tied.value == 1.0 and tied.margin == pytest.approx(quantile(2) * math.sqrt(binomial_variance(20, 20) / 2))
    assert tied.margin > 0 and binomial_variance(0, 20) > 0


def test_a_difference_between_conditions_of_one_model_is_paired_by_seed():
    # a seed effect shared by both conditions cancels seed by seed: an unpaired view would not see it
    a, b = _values([0.3, 0.9, 0.5, 0.7], 0.0001), _values([0.2, 0.8, 0.4, 0.6], 0.0001)
    paired = (a - b).interval()
    assert paired.value == pytest.approx(0.1) and paired.above(0)
    welch = difference(a, SeedValues(b.values.set_axis([10, 11, 12, 13]), b.variances.set_axis([10, 11, 12, 13])))
    assert welch.value == pytest.approx(0.1) and not welch.above(0)  # other seeds: Welch, unpaired


def test_welch_uses_satterthwaites_degrees_of_freedom():
    a = _values([0.1, 0.5, 0.3, 0.7, 0.2, 0.6])
    b = SeedValues(pd.Series([0.4, 0.45, 0.35], index=[10, 11, 12]), pd.Series([0.0] * 3, index=[10, 11, 12]))
    interval = difference(a, b)
    ref = scipy_stats.ttest_ind(a.values, b.values, equal_var=False)
    assert interval.df == pytest.approx(ref.df)
    assert interval.value / interval.se == pytest.approx(ref.statistic)


def test_a_rate_averaged_over_conditions_sums_their_variances_over_count_squared():
    a, b = _values([0.5, 0.7], 0.01), _values([0.9, 0.3], 0.03)
    mean = mean_of({"a": a, "b": b})
    assert list(mean.values) == pytest.approx([0.7, 0.5]) and list(mean.variances) == pytest.approx([0.01, 0.01])


def test_a_seed_with_canonical_success_zero_makes_the_percent_change_undefined():
    values = pct_change(_values([0.5, 0.2], 0.01), _values([0.8, 0.0], 0.01))
    assert values.collapsed == (1,) and math.isnan(values.value) and math.isnan(values.interval().margin)


def test_predict_holds_a_null_difference_at_its_level_and_a_real_effect_more_often_with_more_seeds():
    rng = np.random.default_rng(0)
    _, above = predict(0.0, 0.1, 1e-6, 6, test="above", draws=20000, rng=rng)
    _, not_above = predict(0.0, 0.1, 1e-6, 6, test="not_above", draws=20000, rng=rng)
    assert above == pytest.approx(0.025, abs=0.005) and not_above == pytest.approx(0.975, abs=0.005)
    _, floored = predict(0.0, 0.1, 0.005, 6, test="above", draws=20000, rng=rng)
    assert floored < above  # the binomial floor binds on the draws whose seeds happen to agree: conservative
    low = predict(0.1, 0.1, 0.005, 3, rng=rng)[1]
    high = predict(0.1, 0.1, 0.005, 10, rng=rng)[1]
    assert low < 0.3 < 0.7 < high
    wide, _ = predict(0.1, 0.1, 0.01, 6, episode_ratio=1.0, rng=rng)
    narrow, _ = predict(0.1, 0.1, 0.01, 6, episode_ratio=4.0, rng=rng)  # episodes' part shrinks, the rest stays
    assert narrow < wide
    assert predict(0.1, 0.1, 0.005, 6, other_seeds=3, rng=rng)[1] < predict(0.1, 0.1, 0.005, 6, rng=rng)[1]


def test_one_verdict_reads_every_gap_findings_heads_and_the_benchmark_quote():
    assert stats.verdict(stats.Interval(0.3, 0.1, 0.05, 5, 6), "rise", "drop") == "rise"
    assert stats.verdict(stats.Interval(-0.3, 0.1, 0.05, 5, 6), "better", "worse") == "worse"
    assert stats.verdict(stats.Interval(0.05, 0.1, 0.05, 5, 6), "rise", "drop") == "within noise"
    assert (
        stats.verdict(stats.Interval(0.3, float("nan"), float("nan"), 0, 1), "rise", "drop") == "within noise"
    )  # no margin


def test_a_models_estimates_come_from_its_success_table_rows():
    import pandas as pd

    rows = pd.DataFrame({"seed": [0, 1, 0, 1], "condition": ["canonical", "canonical", "grasp_pose", "grasp_pose"],
                         "successes": [20, 18, 10, 9], "n_episodes": [20] * 4})  # fmt: skip
    grasp = stats.success_values(rows, ["grasp_pose"])
    assert list(grasp.values) == [0.5, 0.45] and grasp.n_episodes == 40
    assert list(stats.pct_change_values(rows, ["grasp_pose"]).values) == [-50.0, -50.0]

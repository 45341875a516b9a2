"""numbers.fmt: one rounding for every printed table (half away from zero on the decimal value)."""

import math

from auginsert.utils.numbers import fmt


def test_halves_round_away_from_zero_whatever_their_binary_value():
    assert 0.875 - 0.95 == -0.07499999999999996  # what f"{x:.2f}" rounds to -0.07
    assert fmt(0.875) == "0.88" and fmt(0.875 - 0.95) == "-0.08" and fmt(0.075) == "0.08"
    assert fmt(0.275, sign=True) == "+0.28" and fmt(-0.275) == "-0.28"
    assert fmt(12.5, 0, sign=True) == "+13" and fmt(-4.51128, 0, sign=True) == "-5"


def test_zero_has_no_minus_and_nan_prints_nan():
    assert fmt(-0.001) == "0.00" and fmt(-0.001, sign=True) == "+0.00"
    assert fmt(math.nan) == "nan" and fmt(float("nan"), sign=True) == "nan"
    assert fmt(1) == "1.00" and fmt(0.4, 1) == "0.4"

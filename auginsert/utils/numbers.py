"""Numbers as the tables and the README print them: one rounding everywhere.

``f"{x:.2f}"`` rounds the binary value, so a rate of 0.875 prints 0.88 while a gap of
0.875 - 0.95 = -0.07499999999999996 prints -0.07, not -0.08. :func:`fmt` rounds the decimal
value (to 9 places first, which removes such float residue) half away from zero.
"""

from __future__ import annotations

import decimal
import math


def fmt(x: float, digits: int = 2, sign: bool = False) -> str:
    """``x`` with ``digits`` decimals, half away from zero; ``sign``: a leading + on non-negatives;
    NaN prints ``nan``."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "nan"
    value = decimal.Decimal(f"{float(x):.9f}").quantize(decimal.Decimal(1).scaleb(-digits), decimal.ROUND_HALF_UP)
    if value == 0:
        value = abs(value)  # no "-0.00"
    return f"{value:+}" if sign else f"{value}"

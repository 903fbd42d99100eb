"""soilbag.analysis.statistics against hand-computed values on fixed inputs:
means, standard deviations, Student's t intervals and the verdict logic."""
from __future__ import annotations

import math

import pytest

from soilbag.analysis.statistics import (NOT_DECIDED, NOT_REPRODUCED, REPRODUCED, Interval, interval, stats,
                                         t975, verdict)


def test_interval_of_five_values():
    iv = interval([1, 2, 3, 4, 5])
    # by hand: mean 3, sum of squares 10, sd = sqrt(10/4), t(4) = 2.776, half-width t sd / sqrt(5)
    assert iv.n == 5 and iv.mean == 3.0
    assert iv.sd == pytest.approx(math.sqrt(2.5), rel=1e-12)
    assert iv.ci95 == pytest.approx(2.776 * math.sqrt(2.5) / math.sqrt(5), rel=1e-12)
    assert (iv.low, iv.high) == pytest.approx((3 - 1.962929, 3 + 1.962929), abs=1e-6)


def test_two_values_and_the_non_finite_left_out():
    iv = interval([10.0, float("nan"), 12.0, None, float("inf")])
    assert iv.n == 2 and iv.mean == 11.0
    assert iv.sd == pytest.approx(math.sqrt(2.0))
    assert iv.ci95 == pytest.approx(12.706)          # t(1) sqrt(2) / sqrt(2)
    assert stats([7.0]) == {"n": 1, "mean": 7.0, "sd": pytest.approx(float("nan"), nan_ok=True),
                            "ci95": pytest.approx(float("nan"), nan_ok=True)}
    assert interval([]).n == 0


def test_t_quantiles():
    assert t975(1) == 12.706 and t975(8) == 2.306 and t975(26) == 2.060 and t975(500) == 1.96
    assert math.isnan(t975(0))


@pytest.mark.parametrize("values,threshold,claim,expect", [
    ([1, 2, 3, 4, 5], 0.0, "above", REPRODUCED),        # 3 +- 1.963: all above 0
    ([1, 2, 3, 4, 5], 5.0, "above", NOT_REPRODUCED),    # all below 5
    ([1, 2, 3, 4, 5], 2.0, "above", NOT_DECIDED),       # 2 inside the interval
    ([1, 2, 3, 4, 5], 5.0, "below", REPRODUCED),
    ([1, 2, 3, 4, 5], 0.0, "below", NOT_REPRODUCED),
    ([4.0], 0.0, "above", NOT_DECIDED),                 # one run decides nothing
    ([-1.08, -1.18, -1.02, -1.11], 0.0, "below", REPRODUCED),
])
def test_verdicts(values, threshold, claim, expect):
    assert verdict(interval(values), threshold, claim) == expect


def test_verdict_refuses_an_unknown_claim():
    with pytest.raises(ValueError, match="above"):
        verdict(Interval(3, 1.0, 0.1, 0.2), 0.0, "greater")

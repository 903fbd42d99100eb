"""Statistics of repeated DEM runs (one run is one draw of a chaotic system):
the mean, the sample standard deviation and the 95 % interval of the mean
(Student's t), and the verdict on a claim judged against that interval.

A claim is "the quantity is above (or below) a threshold" (e.g. "cycle 3's peak
stress is below cycle 2's": the difference below 0).  Its verdict over an
ensemble is

* ``reproduced``      the whole 95 % interval of the mean lies on the claimed side,
* ``not reproduced``  the whole interval lies on the other side,
* ``not decided``     the interval contains the threshold (or fewer than 2 runs).

Used by the failure study (soilbag.studies.failure); the ensemble of issue 13
builds on it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# Student's t, 97.5 % quantile, by degrees of freedom (two-sided 95 % interval)
T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262, 10: 2.228,
        11: 2.201, 12: 2.179, 13: 2.160, 14: 2.145, 15: 2.131, 16: 2.120, 17: 2.110, 18: 2.101, 19: 2.093,
        20: 2.086, 25: 2.060, 30: 2.042, 40: 2.021, 60: 2.000, 120: 1.980}


def running_mean(x, n: int) -> np.ndarray:
    """Centred running mean over n samples (n odd; shortened windows at the ends)."""
    x = np.asarray(x, dtype=float)
    if n <= 1 or len(x) == 0:
        return x.copy()
    h = n // 2
    c = np.concatenate([[0.0], np.cumsum(x)])
    i = np.arange(len(x))
    lo, hi = np.maximum(i - h, 0), np.minimum(i + h + 1, len(x))
    return (c[hi] - c[lo]) / (hi - lo)


def t975(dof: int) -> float:
    """The 97.5 % quantile of Student's t with `dof` degrees of freedom (the
    tabulated value of the largest tabulated dof <= dof: conservative between
    entries; 1.96 beyond 120); nan for dof < 1."""
    if dof < 1:
        return float("nan")
    if dof > 120:
        return 1.96
    return T975[max(k for k in T975 if k <= dof)]


@dataclass(frozen=True)
class Interval:
    n: int
    mean: float
    sd: float          # sample standard deviation (ddof 1); nan for n < 2
    ci95: float        # half-width of the 95 % interval of the mean; nan for n < 2

    @property
    def low(self) -> float:
        return self.mean - self.ci95

    @property
    def high(self) -> float:
        return self.mean + self.ci95

    def as_dict(self) -> dict:
        return {"n": self.n, "mean": self.mean, "sd": self.sd, "ci95": self.ci95}


def interval(values) -> Interval:
    """Mean, standard deviation and 95 % interval of the mean of the finite values."""
    v = np.asarray([x for x in values if x is not None and np.isfinite(x)], dtype=float)
    n = len(v)
    if n == 0:
        return Interval(0, float("nan"), float("nan"), float("nan"))
    if n == 1:
        return Interval(1, float(v[0]), float("nan"), float("nan"))
    sd = float(v.std(ddof=1))
    return Interval(n, float(v.mean()), sd, t975(n - 1) * sd / math.sqrt(n))


def prediction_halfwidth(iv: Interval) -> float:
    """Half-width of the 95 % prediction interval of ONE more run drawn from the
    ensemble's population: t(n-1) sd sqrt(1 + 1/n) (wider than the interval of the
    mean: a single run scatters by sd, not by sd / sqrt(n)); nan for n < 2."""
    if iv.n < 2 or not np.isfinite(iv.sd):
        return float("nan")
    return t975(iv.n - 1) * iv.sd * math.sqrt(1.0 + 1.0 / iv.n)


def stats(values) -> dict:
    """interval(values) as a dict (n, mean, sd, ci95) for JSON tables."""
    return interval(values).as_dict()


REPRODUCED, NOT_REPRODUCED, NOT_DECIDED = "reproduced", "not reproduced", "not decided"


def verdict(iv: Interval, threshold: float = 0.0, claim: str = "above") -> str:
    """The verdict on the claim "the quantity is `claim` (above | below) `threshold`"
    from the 95 % interval of its mean (module docstring)."""
    if claim not in ("above", "below"):
        raise ValueError(f"claim must be 'above' or 'below', got {claim!r}")
    if iv.n < 2 or not np.isfinite(iv.ci95):
        return NOT_DECIDED
    above, below = iv.low > threshold, iv.high < threshold
    if claim == "below":
        above, below = below, above
    return REPRODUCED if above else NOT_REPRODUCED if below else NOT_DECIDED


def combined_verdict(verdicts) -> str:
    """One verdict from the verdicts of the criteria a claim needs all of: reproduced
    when every criterion is, not reproduced when any is not, else not decided
    (also for no criteria)."""
    verdicts = list(verdicts)
    if verdicts and all(v == REPRODUCED for v in verdicts):
        return REPRODUCED
    if any(v == NOT_REPRODUCED for v in verdicts):
        return NOT_REPRODUCED
    return NOT_DECIDED

"""Independent answers and measurements for the fix wall/servo tests."""
from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from typing import Callable, Iterable

import numpy as np


# Phase codes of the built-in load program (docs/fix_wall_servo.md)
PRELOAD, LOADING, HOLD_PEAK, UNLOADING, HOLD_TROUGH, DONE = 1, 2, 3, 4, 5, 6


def tracking_errors(table: dict[str, np.ndarray]) -> dict[str, float]:
    """Tracking errors of a servo table (columns F[N], target[N], phase[-]):
    at the plateaus (holds) relative to the target, mean and maximum; during
    the ramps relative to F_max, maximum."""
    f, target, phase = table["F[N]"], table["target[N]"], table["phase[-]"]
    fmax = target.max()
    plateau = (phase == HOLD_PEAK) | (phase == HOLD_TROUGH)
    ramp = (phase == LOADING) | (phase == UNLOADING)
    rel = np.abs(f[plateau] - target[plateau]) / target[plateau]
    return {
        "plateau_mean": float(rel.mean()),
        "plateau_max": float(rel.max()),
        "ramp_max": float(np.abs(f[ramp] - target[ramp]).max() / fmax),
        "plateau_samples": int(plateau.sum()),
        "ramp_samples": int(ramp.sum()),
    }


def equilibrium_gap(radii: np.ndarray, k_series: np.ndarray, force: float) -> float:
    """Plate gap g of a rigid plate pressing disks (diameter 2 r_i, each two
    springs in series k_i) with total force F:  sum_i k_i max(0, 2 r_i - g) = F,
    solved exactly over the piecewise-linear pieces."""
    order = np.argsort(-radii)
    d, k = 2 * radii[order], k_series[order]
    for n in range(1, len(d) + 1):
        # the n largest disks touch: sum k (d - g) = F
        g = (np.sum(k[:n] * d[:n]) - force) / np.sum(k[:n])
        if n == len(d) or g >= d[n]:
            return float(g)
    raise AssertionError("unreachable")


def restitution_no_tension(mass: float, kn: float, beta: float) -> float:
    """Rebound-to-impact speed ratio of a linear spring-dashpot contact whose
    force may not pull (F = max(0, k d + c d')): the contact ends when k d + c d'
    reaches zero, with d(t) = v0/wd exp(-beta w t) sin(wd t)."""
    w = math.sqrt(kn / mass)
    wd = w * math.sqrt(1 - beta * beta)
    c = 2 * beta * math.sqrt(mass * kn)

    def delta(t):
        return math.exp(-beta * w * t) * math.sin(wd * t) / wd

    def rate(t):
        return math.exp(-beta * w * t) * (math.cos(wd * t) - beta * w / wd * math.sin(wd * t))

    def force(t):
        return kn * delta(t) + c * rate(t)

    # the force starts at c v0 > 0 and first crosses zero before d returns to zero
    lo, hi = 0.0, math.pi / wd
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if force(mid) > 0:
            lo = mid
        else:
            hi = mid
    return -rate(0.5 * (lo + hi))


def failures_of(cases: Iterable, check: Callable[..., str | None], workers: int = 4) -> list[str]:
    """Runs check(*case) for every case, `workers` at a time (each engine run
    mostly waits for MPI start-up and shut-down), and returns the non-empty
    answers: one line per failing case."""
    cases = list(cases)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        answers = list(pool.map(lambda c: check(*c), cases))
    return [a for a in answers if a]

"""Per-cycle metrics of a cyclic compression test (paper Fig. 9, 12).

Inputs are time series of the vertical strain eps (compression positive), the
vertical stress sigma (Pa, compression positive) and the cycle number of the
load program (0 = preload, 1..N the cycles; a cycle = one loading from F_min
to F_max and the unloading back to F_min).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class CycleMetrics:
    cycle: int
    strain_start: float        # eps at the start of the cycle's loading [-]
    strain_peak: float         # eps at the cycle's largest stress [-]
    strain_residual: float     # eps at the end of the cycle's unloading [-]
    stress_min: float          # smallest stress in the cycle [Pa]
    stress_peak: float         # largest stress [Pa]
    secant_stiffness: float    # (stress_peak - stress_start) / (strain_peak - strain_start) [Pa]
    unloading_stiffness: float # (stress_peak - stress_end) / (strain_peak - strain_residual) [Pa]
    work: float                # integral of sigma d eps over the cycle [J/m^3]: the loop area
                               # when the loop closes; plate work per volume otherwise

    @property
    def plastic_strain(self) -> float:
        """Strain left by the cycle: residual minus start [-]."""
        return self.strain_residual - self.strain_start


def loop_work(eps: np.ndarray, sigma: np.ndarray) -> float:
    """Trapezoidal integral of sigma d eps along the path (J/m^3)."""
    eps, sigma = np.asarray(eps, float), np.asarray(sigma, float)
    return float(np.sum(0.5 * (sigma[1:] + sigma[:-1]) * np.diff(eps)))


HOLD_PEAK = 3     # fix wall/servo's phase code of the hold at the peak (f_ID[8])


def peak_row(sigma, phase, idx) -> int:
    """Position within the rows `idx` of a cycle's peak: the last row of the hold at
    the peak when the cycle has one (the state the hold settled to: with equilibrium
    control the sample's equilibrium at the peak load, with a fixed hold its state
    after it; the strain creeps during the hold while the stress stays at its
    target), else the row of the largest stress."""
    if phase is not None:
        held = np.nonzero(np.asarray(phase)[idx] == HOLD_PEAK)[0]
        if len(held):
            return int(held[-1])
    return int(np.argmax(np.asarray(sigma)[idx]))


def per_cycle(eps, sigma, cycle, phase=None) -> list[CycleMetrics]:
    """Metrics of every cycle > 0; with `phase` (fix wall/servo's phase codes) the peak
    of a cycle with a hold at the peak is the hold's end (peak_row)."""
    eps, sigma, cycle = np.asarray(eps, float), np.asarray(sigma, float), np.asarray(cycle)
    out = []
    for c in np.unique(cycle[cycle > 0]).astype(int):
        idx = np.nonzero(cycle == c)[0]
        if len(idx) < 3:
            continue
        # start at the last sample of the previous phase, so loops chain without gaps
        if idx[0] > 0:
            idx = np.r_[idx[0] - 1, idx]
        e, s = eps[idx], sigma[idx]
        k = peak_row(sigma, phase, idx)
        de_load = e[k] - e[0]
        de_unload = e[k] - e[-1]
        out.append(CycleMetrics(
            cycle=c, strain_start=e[0], strain_peak=e[k], strain_residual=e[-1],
            stress_min=float(s.min()), stress_peak=float(s[k]),
            secant_stiffness=(s[k] - s[0]) / de_load if de_load != 0 else float("nan"),
            unloading_stiffness=(s[k] - s[-1]) / de_unload if de_unload != 0 else float("nan"),
            work=loop_work(e, s)))
    return out


def table(metrics: list[CycleMetrics], volume: float | None = None) -> str:
    """Markdown table; with `volume` (B H0 x 1 m, m^3/m) the work also in J/m."""
    head = ("| cycle | eps start | eps peak | eps residual | plastic eps | secant E [MPa] | unloading E [MPa] "
            "| loop work [kJ/m^3] |" + (" plate work [J/m] |" if volume else ""))
    sep = "|---" * (8 + (1 if volume else 0)) + "|"
    rows = [head, sep]
    for m in metrics:
        row = (f"| {m.cycle} | {m.strain_start:.4f} | {m.strain_peak:.4f} | {m.strain_residual:.4f} "
               f"| {m.plastic_strain:.4f} | {m.secant_stiffness / 1e6:.3f} | {m.unloading_stiffness / 1e6:.3f} "
               f"| {m.work / 1e3:.3f} |")
        if volume:
            row += f" {m.work * volume:.2f} |"
        rows.append(row)
    return "\n".join(rows) + "\n"

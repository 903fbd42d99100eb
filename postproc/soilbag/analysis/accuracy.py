"""Error against run time of the cyclic soilbag test: the analysis (issue 7).

Pure functions on plain numbers and arrays; the runs are made by
``soilbag.studies.accuracy``.  What is measured:

* the outputs a user reads (``outputs``): per cycle c the peak strain
  ``eps_peak_c``, the residual strain ``eps_res_c`` (at the end of the
  unloading), the bag tension at the load peak ``T_peak_c``, the work per cycle
  ``W_c`` (the loop area when the loop closes), and the Eq. 4 differences at the
  peak ``dyy_c``, ``dxx_c`` (measured domain stress / Eq. 4 - 1);
* their error against a reference (``errors``): relative |x - x_ref| / |x_ref|
  for strains, tensions and works; for the Eq. 4 differences, which are already
  relative, the absolute difference |d - d_ref| (so 0.02 means 2 percentage
  points);
* the noise floor (``noise_floor``): the same errors between runs that differ
  only by round-off (DEM of a dense packing is chaotic), as the rms difference
  of two members of such an ensemble, sqrt(2) times the standard deviation;
* the Pareto front of (cost, error) points (``pareto_front``);
* quasi-static indicators: the inertial number of the soil (``inertial_number``),
  the force ratio, kinetic over strain energy;
* the energy balance per cycle (``energy_balance``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

RELATIVE = ("eps_peak", "eps_res", "T_peak", "W")   # error relative to the reference value
ABSOLUTE = ("dyy", "dxx")                            # already relative: absolute difference
KINDS = RELATIVE + ABSOLUTE
LABELS = {"eps_peak": "peak strain", "eps_res": "residual strain", "T_peak": "tension at the peak",
          "W": "work per cycle (loop area)", "dyy": "Eq. 4 difference, yy", "dxx": "Eq. 4 difference, xx"}


def kind_of(key: str) -> str:
    """'eps_peak_2' -> 'eps_peak'."""
    return key.rsplit("_", 1)[0]


def outputs_from(cycles, tensions, stresses) -> dict[str, float]:
    """The outputs a user reads, from analysis.cycles, analysis.tension_at_peaks and
    analysis.stresses_at_peaks of one run (lists with one entry per cycle)."""
    out: dict[str, float] = {}
    for m in cycles:
        out[f"eps_peak_{m.cycle}"] = float(m.strain_peak)
        out[f"eps_res_{m.cycle}"] = float(m.strain_residual)
        out[f"W_{m.cycle}"] = float(m.work)
    for t in tensions:
        out[f"T_peak_{t.cycle}"] = float(t.T_dem)
    for s in stresses:
        out[f"dyy_{s.cycle}"] = float(s.dyy)
        out[f"dxx_{s.cycle}"] = float(s.dxx)
    return out


def error(key: str, value: float, ref: float) -> float:
    """Error of one output against the reference value (see the module doc)."""
    if kind_of(key) in ABSOLUTE:
        return abs(value - ref)
    return abs(value - ref) / abs(ref) if ref != 0 else math.inf


def errors(values: dict[str, float], ref: dict[str, float]) -> dict[str, float]:
    """Errors of every output the reference has; an output the run lacks
    (e.g. a cycle it did not finish) counts as infinite."""
    return {k: (error(k, values[k], r) if k in values and np.isfinite(values[k]) else math.inf)
            for k, r in ref.items()}


def max_error(errs: dict[str, float], kinds=KINDS) -> float:
    vals = [e for k, e in errs.items() if kind_of(k) in kinds]
    return max(vals) if vals else math.nan


def by_kind(errs: dict[str, float]) -> dict[str, float]:
    """The largest error of each kind of output over the cycles."""
    out: dict[str, float] = {}
    for k, e in errs.items():
        out[kind_of(k)] = max(out.get(kind_of(k), 0.0), e)
    return out


def ensemble_mean(members: list[dict[str, float]]) -> dict[str, float]:
    keys = set.intersection(*(set(m) for m in members))
    return {k: float(np.mean([m[k] for m in members])) for k in sorted(keys)}


def noise_floor(members: list[dict[str, float]]) -> dict[str, float]:
    """Per output, the rms error between two runs of the ensemble: sqrt(2) times
    the sample standard deviation, in the error measure of ``error`` (relative to
    the ensemble mean for the relative kinds)."""
    if len(members) < 2:
        raise ValueError("a noise floor needs at least two runs")
    mean = ensemble_mean(members)
    out = {}
    for k, mu in mean.items():
        s = float(np.std([m[k] for m in members], ddof=1)) * math.sqrt(2.0)
        out[k] = s if kind_of(k) in ABSOLUTE else s / abs(mu)
    return out


def pareto_front(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the points (cost, error) not dominated by another point (one
    with cost <= and error <= and one of them <), ordered by cost."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], math.inf
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


# --- quasi-static indicators ----------------------------------------------------------

def inertial_number(strain_rate, d_mean: float, density: float, pressure):
    """I = |strain rate| d sqrt(rho / p) (GDR MiDi 2004): the ratio of the time a
    grain needs to rearrange under the confining pressure p, d sqrt(rho/p), to
    the time of the imposed deformation, 1 / strain rate.  I < 1e-3 is the usual
    quasi-static bound.  For the cyclic test the strain rate is the plate speed
    over the current gap, p the mean stress of the soil."""
    p = np.asarray(pressure, float)
    return np.abs(np.asarray(strain_rate, float)) * d_mean * np.sqrt(density / np.where(p > 0, p, np.nan))


def strain_rate(t, gap) -> np.ndarray:
    """Rate of the vertical strain from the plate gap: -(d gap / dt) / gap, by
    central differences (one-sided at the ends)."""
    t, gap = np.asarray(t, float), np.asarray(gap, float)
    return -np.gradient(gap, t) / gap


# --- energy balance -----------------------------------------------------------------

STORED = ("KE_t[J]", "KE_r[J]", "E_pair[J]", "E_wall[J]", "E_bond[J]")
DISSIPATED = ("D_damp[J]", "D_visc[J]", "D_tang[J]")


@dataclass
class CycleEnergy:
    cycle: int
    work: float                  # plate work on the particles over the cycle (J per m)
    d_kinetic: float             # change of kinetic energy
    d_elastic: float             # change of elastic energy: contacts, plates, bonds
    damping: float               # removed by the local damping
    viscous: float               # removed by the contact dashpots
    friction: float              # removed by sliding at the contacts
    parts: dict = field(default_factory=dict)

    @property
    def imbalance(self) -> float:
        """Plate work minus what it went into: the energy the bookkeeping misses."""
        return self.work - (self.d_kinetic + self.d_elastic + self.damping + self.viscous + self.friction)

    @property
    def relative_imbalance(self) -> float:
        return self.imbalance / self.work if self.work else math.nan


def energy_balance(energy: dict[str, np.ndarray], cycle: np.ndarray) -> list[CycleEnergy]:
    """Balance of every cycle of the load program: the change of each column of
    energy.txt (decks/lib/energy_outputs.in) from the last row before the cycle
    (the end of the previous one) to its last row.  `cycle` is the cycle column
    of the same rows (0 preload, 1..N)."""
    cycle = np.asarray(cycle)
    out = []
    for c in np.unique(cycle[cycle > 0]).astype(int):
        idx = np.nonzero(cycle == c)[0]
        a, b = (idx[0] - 1 if idx[0] > 0 else idx[0]), idx[-1]
        d = {k: float(energy[k][b] - energy[k][a]) for k in ("W_plate[J]",) + STORED + DISSIPATED}
        out.append(CycleEnergy(int(c), d["W_plate[J]"], d["KE_t[J]"] + d["KE_r[J]"],
                               d["E_pair[J]"] + d["E_wall[J]"] + d["E_bond[J]"], d["D_damp[J]"], d["D_visc[J]"],
                               d["D_tang[J]"], parts=d))
    return out


def kinetic_over_strain(energy: dict[str, np.ndarray]) -> np.ndarray:
    """Kinetic energy over the elastic (strain) energy of contacts, plates and bonds."""
    ke = energy["KE_t[J]"] + energy["KE_r[J]"]
    es = energy["E_pair[J]"] + energy["E_wall[J]"] + energy["E_bond[J]"]
    return ke / np.where(es > 0, es, np.nan)


def force_ratio(energy: dict[str, np.ndarray]) -> np.ndarray:
    """Mean unbalanced force of a particle over the mean normal force of the
    contacts (the preparation deck's measure, over all contacts)."""
    fn = energy["Fn_mean[N]"]
    return energy["F_unbal[N]"] / np.where(fn > 0, fn, np.nan)

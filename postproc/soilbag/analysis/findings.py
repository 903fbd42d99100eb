"""The paper's eight findings as numbers that decide them (issue 13, item 4).

Each finding is one or more *criteria*: a quantity of a run and a claim about it
("above 1.3", "below 0"). The report (soilbag.presentation.report.findings)
judges one run by them; the ensemble (soilbag.studies.ensemble) judges the
finding over its samples from the 95 % interval of each criterion's mean
(soilbag.analysis.statistics.verdict: reproduced / not reproduced / not decided),
a finding reproduced only when all its criteria are.  ``criteria(runs, strength)``
computes every quantity from the runs of one main job (the smooth-plate case
first, the plate-friction case for finding 7), as summary.json's "findings".
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import cyclic as an


@dataclass(frozen=True)
class Criterion:
    finding: int
    key: str            # summary.json key, name[unit]
    meaning: str
    claim: str          # "above" | "below"
    threshold: float

    def holds(self, value: float | None) -> bool | None:
        """This criterion on one run's value (None: not measured)."""
        if value is None or not math.isfinite(value):
            return None
        return value > self.threshold if self.claim == "above" else value < self.threshold


FINDINGS = {
    1: "T grows almost linearly with eps at small strain and clearly nonlinearly at large strain (Fig. 7)",
    2: "Eq. 14-15 predict more tension than the DEM (Fig. 7)",
    3: "Eq. 4 agrees with the measured stresses: sigma_yy slightly below, sigma_xx slightly above (Fig. 8)",
    4: "strong force chains mostly vertical at the peak and more isotropic on unloading; the central domain more "
       "loaded than the sides (Fig. 5)",
    5: "tension larger on the top and bottom of the bag than on its ends (Fig. 5b)",
    6: "large plastic strain after the first loading, closed loops after it (Fig. 9)",
    7: "with plate-bag friction the loading stiffness grows with the number of cycles (Figs. 11-12)",
    8: "the strength formula (Eq. 16) predicts at least the applied peak stress (the bag does not fail)",
}

# the thresholds of the report's single-run verdicts (soilbag.presentation.report.findings)
SLOPE_RATIO = 1.3          # finding 1: large-strain over small-strain slope of T(eps)
EQ4_CLOSE = 0.10           # finding 3: |dyy| within 10 %
STRONG_VERTICAL = 0.5      # finding 4: fraction of strong contacts within 45 deg of the vertical
PLASTIC_FIRST = 0.02       # finding 6: plastic strain of cycle 1
LATER_OVER_FIRST = 0.25    # finding 6: later cycles' plastic strain over the first's

CRITERIA = [
    Criterion(1, "slope_ratio[-]", "dT/deps at large over small strain, first loading", "above", SLOPE_RATIO),
    Criterion(2, "eq15_over_dem_min[-]", "smallest Eq. 15 / T_DEM over the peaks", "above", 1.0),
    Criterion(3, "dyy_max[-]", "largest Eq. 4 difference of sigma_yy over the peaks (mean of the domains)",
              "below", 0.0),
    Criterion(3, "dxx_min[-]", "smallest Eq. 4 difference of sigma_xx over the peaks", "above", 0.0),
    Criterion(3, "abs_dyy_max[-]", "largest absolute Eq. 4 difference of sigma_yy over the peaks", "below", EQ4_CLOSE),
    Criterion(4, "strong_vertical[-]", "strong contacts within 45 deg of the vertical at the peak of cycle 1",
              "above", STRONG_VERTICAL),
    Criterion(4, "anisotropy_drop[-]", "force-weighted fabric anisotropy at the peak minus on unloading (cycle 1)",
              "above", 0.0),
    Criterion(4, "centre_excess_min[-]", "smallest (middle domain's mean stress / the sides' - 1) over the peaks",
              "above", 0.0),
    Criterion(5, "tension_top_over_ends[-]", "mean tension on the top and bottom / on the ends - 1, peak of cycle 1",
              "above", 0.0),
    Criterion(6, "plastic_first[-]", "plastic strain of cycle 1", "above", PLASTIC_FIRST),
    Criterion(6, "plastic_later_over_first_max[-]", "largest absolute plastic strain of a later cycle over cycle 1's",
              "below", LATER_OVER_FIRST),
    Criterion(7, "stiffness_growth_min[-]", "smallest growth of the loading secant modulus from one cycle to the "
              "next, plate friction", "above", 0.0),
    Criterion(8, "strength_margin_min[-]", "smallest sigma_1f (Eq. 16) / applied peak stress - 1 over the peaks",
              "above", 0.0),
]


def _finite(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def criteria(runs: dict[str, "an.Run"], strength: dict | None = None) -> dict[str, float | None]:
    """Every criterion's quantity (None where the runs cannot give it: no
    snapshots, one cycle, no friction case, no calibrated strength)."""
    run = next(iter(runs.values()))
    out: dict[str, float | None] = {c.key: None for c in CRITERIA}
    if not run.peaks() or int(np.sum(run.loading(1))) < 8:
        return out
    out["slope_ratio[-]"] = _finite(an.tension_nonlinearity(run).slope_ratio)
    tc = an.tension_at_peaks(run)
    if tc:
        out["eq15_over_dem_min[-]"] = _finite(min(t.ratio for t in tc))
    sc = an.stresses_at_peaks(run)
    if sc:
        out["dyy_max[-]"] = _finite(max(s.dyy for s in sc))
        out["dxx_min[-]"] = _finite(min(s.dxx for s in sc))
        out["abs_dyy_max[-]"] = _finite(max(abs(s.dyy) for s in sc))
    dl = an.domain_loading(run)
    if dl:
        out["centre_excess_min[-]"] = _finite(min(pm / ps - 1 for _, pm, ps in dl))
    if 2 in run.snapshots and 3 in run.snapshots:
        c2, _, b2 = run.snapshot(2)
        c3, _, _ = run.snapshot(3)
        o2, o3 = an.strong_chain_orientation(c2), an.strong_chain_orientation(c3)
        out["strong_vertical[-]"] = _finite(o2["strong_vertical"])
        out["anisotropy_drop[-]"] = _finite(o2["weighted_anisotropy"] - o3["weighted_anisotropy"])
        td = an.tension_distribution(b2)
        out["tension_top_over_ends[-]"] = _finite(td["T_top_bottom"] / td["T_ends"] - 1)
    cm = an.cycles(run)
    if cm:
        out["plastic_first[-]"] = _finite(cm[0].plastic_strain)
    if len(cm) >= 2 and cm[0].plastic_strain != 0:
        out["plastic_later_over_first_max[-]"] = _finite(
            max(abs(m.plastic_strain) for m in cm[1:]) / cm[0].plastic_strain)
    fr = friction_run(runs)
    if fr is not None:
        kf = [m.secant_stiffness for m in an.cycles(fr[1])]
        if len(kf) >= 2:
            out["stiffness_growth_min[-]"] = _finite(min(b / a - 1 for a, b in zip(kf, kf[1:])))
    if strength is not None:
        sp = an.strength_at_peaks(run, strength["phi_deg"], strength["c_Pa"])
        if sp:
            out["strength_margin_min[-]"] = _finite(min(s.sigma1f / s.sigma_applied - 1 for s in sp))
    return out


def friction_run(runs: dict[str, "an.Run"]) -> tuple[str, "an.Run"] | None:
    """The first run after the primary one with plate-bag friction (its recorded mu_bw > 0)."""
    for label, r in list(runs.items())[1:]:
        if float(r.variables.get("mu_bw", 0) or 0) > 0:
            return label, r
    return None

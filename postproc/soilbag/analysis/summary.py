"""The machine-readable summary of run folders (``summary.json``, written by
``python3 -m soilbag post``): the same numbers as the report's tables, so that
scripts compare runs without parsing the report.  Every key carries its unit
as ``name[unit]`` ([-] dimensionless); forces per metre of thickness [N/m],
stresses [Pa] (compression positive).  The keys are listed in
docs/your_own_bag.md ("The summary file").
"""
from __future__ import annotations

import json
import math

from . import cyclic as an
from ..model.calibration import ACCURACY_FILE
from .prep import PrepSummary

FORMAT = "soilbag summary 1"

PHASE_NAMES = {0: "-", 1: "preload", 2: "loading", 3: "hold at peak", 4: "unloading", 5: "hold at trough", 6: "done"}


def to_json(d: dict) -> str:
    """JSON text of a summary (numpy numbers as plain ones)."""
    def plain(o):
        if hasattr(o, "item"):
            return o.item()
        return str(o)
    return json.dumps(d, indent=1, default=plain) + "\n"


def _f(x) -> float | None:
    """JSON has no NaN: None for a missing number."""
    x = float(x)
    return x if math.isfinite(x) else None


def scene_summary(scene) -> dict:
    return {"B[m]": scene.B, "H[m]": scene.H, "r0[m]": scene.r0, "l0[m]": scene.l0,
            "perimeter_L0[m]": scene.perimeter, "area_S0[m^2]": scene.area, "d_bag[m]": scene.d_bag,
            "n_bag[-]": scene.n_bag, "n_bonds[-]": scene.n_bonds, "nbags[-]": scene.nbags,
            "soil_count[-]": scene.soil_count, "soil_d_min[m]": scene.d_min, "soil_d_max[m]": scene.d_max,
            "porosity_target[-]": scene.porosity, "seed[-]": scene.seed, "materials": scene.materials,
            "source": str(scene.source) if scene.source else None}


def cycle_rows(run: an.Run) -> list[dict]:
    g = run.geometry
    vol = g.B * g.H * g.nbags
    return [{"cycle[-]": m.cycle, "strain_start[-]": _f(m.strain_start), "strain_peak[-]": _f(m.strain_peak),
             "strain_residual[-]": _f(m.strain_residual), "plastic_strain[-]": _f(m.plastic_strain),
             "stress_min[Pa]": _f(m.stress_min), "stress_peak[Pa]": _f(m.stress_peak),
             "secant_modulus[Pa]": _f(m.secant_stiffness), "unloading_modulus[Pa]": _f(m.unloading_stiffness),
             "loop_work[J/m^3]": _f(m.work), "plate_work[J/m]": _f(m.work * vol)} for m in an.cycles(run)]


def tension_rows(run: an.Run) -> list[dict]:
    return [{"cycle[-]": t.cycle, "strain[-]": _f(t.strain), "T_dem[N/m]": _f(t.T_dem),
             "T_start[N/m]": _f(t.T_start), "T_eq15_constant_area[N/m]": _f(t.T_eq15),
             "ratio_eq15_to_dem[-]": _f(t.ratio), "ratio_eq15_to_gained[-]": _f(t.ratio_gained),
             "T_eq15_measured_area[N/m]": _f(t.T_eq15_area), "ratio_measured_area[-]": _f(t.ratio_area),
             "area_change[-]": _f(t.area_change)} for t in an.tension_at_peaks(run)]


def stress_rows(run: an.Run) -> list[dict]:
    return [{"cycle[-]": s.cycle, "sigma_plate[Pa]": _f(s.sigma_plate), "syy_eq4[Pa]": _f(s.syy_calc),
             "syy_measured[Pa]": _f(s.syy_meas), "dyy[-]": _f(s.dyy), "sxx_eq4[Pa]": _f(s.sxx_calc),
             "sxx_measured[Pa]": _f(s.sxx_meas), "dxx[-]": _f(s.dxx), "syy_middle[Pa]": _f(s.syy_mid),
             "sxx_middle[Pa]": _f(s.sxx_mid)} for s in an.stresses_at_peaks(run)]


def soil_stress_rows(run: an.Run) -> dict:
    """Eq. 4 at each peak against every measure of the wrapped soil (an.soil_stresses_at_peaks)
    and the verdict (an.eq4_verdict; the small domains' scatter from the accuracy study)."""
    rows = an.soil_stresses_at_peaks(run)
    noise = json.loads(ACCURACY_FILE.read_text()).get("noise_floor", {}) if ACCURACY_FILE.exists() else {}
    nd = (float(noise.get("dxx", math.nan)), float(noise.get("dyy", math.nan)))
    v = an.eq4_verdict(rows, an.SOIL_NOISE, nd)
    chk = an.soil_boundary_check(run)
    check = None if chk is None else {
        "snapshot[-]": chk["snapshot"], "step[-]": chk["step"], "contacts[-]": chk["contacts"],
        "sxx_boundary[Pa]": _f(chk["sxx_boundary"]), "syy_boundary[Pa]": _f(chk["syy_boundary"]),
        "sxx_soil[Pa]": _f(chk["sxx_soil"]), "syy_soil[Pa]": _f(chk["syy_soil"])}
    return {"verdict": v.kind, "sentence": v.sentence, "noise_soil[-]": an.SOIL_NOISE, "boundary_check": check,
            "peaks": [{"cycle[-]": r.cycle, "sigma_plate[Pa]": _f(r.sigma_plate), "sxx_eq4[Pa]": _f(r.sxx_eq4),
                       "syy_eq4[Pa]": _f(r.syy_eq4),
                       "measures": [{"name": m.name, "size[m]": _f(m.size), "sxx[Pa]": _f(m.sxx), "syy[Pa]": _f(m.syy),
                                     "dxx[-]": _f(r.diff(m)[0]), "dyy[-]": _f(r.diff(m)[1])} for m in r.measures]}
                      for r in rows]}


def leak_summary(leaks: an.Leaks | None) -> dict:
    if leaks is None:
        return {"recorded": False}
    return {"recorded": leaks.recorded, "outside_max[-]": leaks.outside_max, "outside_end[-]": leaks.outside_end,
            "stretched_max[-]": leaks.stretched_max, "strain_max[-]": _f(leaks.strain_max),
            "events": [{"step[-]": e["step"], "kind": "particle" if e["kind"] == 1 else "bond", "id[-]": e["id"],
                        "id1[-]": e["id1"], "id2[-]": e["id2"], "x[m]": _f(e["x"]), "y[m]": _f(e["y"]),
                        "strain[-]": _f(e["strain"]), "limit[-]": _f(e["limit"]), "t[s]": _f(e.get("t", math.nan)),
                        "cycle[-]": e.get("cycle"), "phase": PHASE_NAMES.get(e.get("phase"), e.get("phase"))}
                       for e in leaks.events]}


def run_summary(run: an.Run) -> dict:
    g = run.geometry
    return {"folder": str(run.folder), "k_bag[N/m]": g.k_bag, "pb_kn[N/m^3]": g.pb_kn, "pb_kn_source": g.pb_kn_source,
            "peak_target[N/m]": run.peak_target, "variables": run.variables,
            "variables_recorded": run.record is not None,
            "cycles": cycle_rows(run), "tension_at_peaks": tension_rows(run), "eq4_at_peaks": stress_rows(run),
            "eq4_soil_at_peaks": soil_stress_rows(run),
            "leaks": leak_summary(run.leaks)}


def prep_summary(prep: PrepSummary) -> dict:
    out = {key: (_f(value) if isinstance(value, float) else value) for key, _, _, value in prep.rows()}
    out["folder"] = str(prep.folder) if prep.folder else None
    out["leak_events"] = leak_summary(an.Leaks(max(prep.leak_outside, 0), max(prep.leak_outside, 0),
                                               max(prep.leak_stretched, 0), prep.strain_max, prep.leak_events,
                                               prep.leak_outside >= 0))["events"]
    return out


def summary(scene, runs: dict[str, an.Run], prep: PrepSummary | None, extra: dict | None = None) -> dict:
    return {"format": FORMAT,
            "units": "name[unit]: SI, per metre of thickness (2D); [-] dimensionless; stresses compression positive",
            "scene": scene_summary(scene) if scene is not None else None,
            "preparation": prep_summary(prep) if prep is not None else None,
            "runs": {label: run_summary(r) for label, r in runs.items()},
            **(extra or {})}


# --- what an ensemble of main jobs aggregates (soilbag.studies.ensemble) and what a run must share
# with it to be set beside it (soilbag.presentation.report.ensemble_section)

# per-cycle outputs of a summary's runs: (block, key, label, unit, scale)
ENSEMBLE_OUTPUTS = [("cycles", "strain_peak[-]", "peak strain", "-", 1.0),
                    ("cycles", "strain_residual[-]", "residual strain", "-", 1.0),
                    ("cycles", "stress_peak[Pa]", "peak plate stress", "kPa", 1e3),
                    ("cycles", "loop_work[J/m^3]", "work per cycle (loop area)", "kJ/m^3", 1e3),
                    ("tension_at_peaks", "T_dem[N/m]", "bag tension at the peak", "N/m", 1.0),
                    ("eq4_at_peaks", "dyy[-]", "Eq. 4 difference, yy", "-", 1.0),
                    ("eq4_at_peaks", "dxx[-]", "Eq. 4 difference, xx", "-", 1.0)]

# the load program and the numerical knobs of a case, and the scene without its seed
COMPARED_VARIABLES = ("cycles", "preload", "fmin", "fmax", "rate", "smooth", "hold_peak", "hold_trough", "eq_ratio",
                      "eq_rate", "eq_every", "eq_max", "eq_stages", "alpha", "servo_alpha", "dt", "dt_fraction",
                      "mu_bw", "kt_bw", "segments")
COMPARED_SCENE = ("B[m]", "H[m]", "n_bag[-]", "n_bonds[-]", "nbags[-]", "soil_count[-]", "soil_d_min[m]",
                  "soil_d_max[m]", "porosity_target[-]", "materials")


def comparable_settings(scene: dict | None, variables_by_case: dict[str, dict]) -> dict:
    """What a main job ran, as far as an ensemble's samples must share it: the scene's
    geometry and materials (not its seed) and each case's load program and numerical
    variables (as strings, as the run records keep them)."""
    return {"scene": {k: (scene or {}).get(k) for k in COMPARED_SCENE},
            "cases": {case: {k: (None if v.get(k) is None else str(v.get(k))) for k in COMPARED_VARIABLES}
                      for case, v in variables_by_case.items()}}


def settings_differences(a: dict, b: dict) -> list[str]:
    """What differs between two comparable_settings (a this run, b the ensemble), as
    'name: a vs b' lines; cases of b that a lacks are not differences."""
    out = []
    for k in COMPARED_SCENE:
        x, y = a["scene"].get(k), b["scene"].get(k)
        same = (x == y) or (isinstance(x, (int, float)) and isinstance(y, (int, float)) and
                            math.isclose(float(x), float(y), rel_tol=1e-9))
        if not same:
            out.append(f"scene {k}: {x} vs {y}")
    for case, va in a["cases"].items():
        vb = b["cases"].get(case)
        if vb is None:
            out.append(f"case {case}: not in the ensemble")
            continue
        for k in COMPARED_VARIABLES:
            x, y = va.get(k), vb.get(k)
            try:
                same = x == y or (x is not None and y is not None and math.isclose(float(x), float(y), rel_tol=1e-9))
            except ValueError:
                same = False
            if not same:
                out.append(f"{case} {k}: {x} vs {y}")
    return out

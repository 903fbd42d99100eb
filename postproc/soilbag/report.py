"""Markdown report of the paper's test: parameters, tables of DEM against the
formulas, each qualitative finding of the paper tested with numbers, figures."""
from __future__ import annotations

import json

import time
from pathlib import Path

import numpy as np

from . import analysis as an
from .biaxial import provenance_text
from .metrics import table as cycle_table


# the engine that ran the decks (soilbag.runner.ENGINES), as the report names it
ENGINE_NAMES = {"liggghts": "LIGGGHTS 3.8 (build/liggghts-soilbag)",
                "lammps": "LAMMPS 29 Sep 2021 (build/lmp-soilbag)"}


def _verdict(ok: bool | None) -> str:
    return {True: "**reproduced**", False: "**not reproduced**", None: "**partly reproduced**"}[ok]


def _pct(x: float) -> str:
    return f"{100 * x:+.1f} %"


def findings(runs: dict[str, an.Run], strength: dict | None) -> list[str]:
    run = runs["smooth"]
    out = []

    # Fig. 7: T nonlinear in eps
    nl = an.tension_nonlinearity(run)
    ok = nl.slope_ratio > 1.3
    out.append(f"1. *T grows almost linearly with eps at small strain and clearly nonlinearly at large strain "
               f"(Fig. 7).* {_verdict(ok)}: on the first loading the slope dT/deps is {nl.slope_small:.0f} N/m "
               f"below eps = {nl.eps_split:.3f} and {nl.slope_large:.0f} N/m in the last 40 % of the strain range "
               f"(ratio {nl.slope_ratio:.2f}); one straight line over the whole loading has R^2 = {nl.r2_linear:.4f}.")

    # Fig. 7: Eq. 14-15 above the DEM
    tc = an.tension_at_peaks(run)
    above = all(t.ratio > 1 for t in tc)
    above_gained = all(t.ratio_gained > 1 for t in tc)
    rows = "; ".join(f"cycle {t.cycle}: eps {t.strain:.3f}, T_DEM {t.T_dem:.0f}, Eq. 15 {t.T_eq15:.0f} "
                     f"(x{t.ratio:.3f} of T_DEM, x{t.ratio_gained:.3f} of the tension gained since the start), "
                     f"with measured area {t.T_eq15_area:.0f} (x{t.ratio_area:.3f}), area change "
                     f"{_pct(t.area_change)}" for t in tc)
    t0 = run.tension[0]
    expl = ("the enclosed area is not constant: it changes by "
            f"{_pct(min(t.area_change for t in tc))} to {_pct(max(t.area_change for t in tc))} at the peaks "
            f"(relative to S0 of Eq. 9), and the bag starts the test already stretched by the soil's "
            f"preparation pressure (T = {t0:.0f} N/m at the preload); Eq. 15 on the measured area takes both in "
            "(it uses the measured S in Eqs. 10-11)")
    verdict = True if above else (None if above_gained else False)
    out.append(f"2. *Eq. 14-15 predict more tension than the DEM (Fig. 7).* {_verdict(verdict)}: {rows}. "
               f"Against the whole DEM tension the formula is {'above' if above else 'below'}; against the "
               f"tension gained since the start it is {'above' if above_gained else 'below'}. Why: {expl}.")

    # Fig. 8: Eq. 4 against measured stresses
    sc = an.stresses_at_peaks(run)
    pattern = all(s.dyy < 0 for s in sc) and all(s.dxx > 0 for s in sc)
    close = all(abs(s.dyy) < 0.10 for s in sc)
    first_close = bool(sc) and abs(sc[0].dyy) < 0.10
    rows = "; ".join(f"cycle {s.cycle} ({s.sigma_plate / 1e3:.1f} kPa): syy {s.syy_meas / 1e3:.1f} vs "
                     f"{s.syy_calc / 1e3:.1f} kPa ({_pct(s.dyy)}), sxx {s.sxx_meas / 1e3:.1f} vs "
                     f"{s.sxx_calc / 1e3:.1f} kPa ({_pct(s.dxx)})" for s in sc)
    out.append(f"3. *Eq. 4 with the plate stress and the DEM tension agrees with the measured stresses; measured "
               f"sigma_yy slightly below, sigma_xx slightly above (Fig. 8).* "
               f"{_verdict(True if (pattern and close) else (None if (pattern or first_close) else False))}: "
               f"mean of the three "
               f"domains against Eq. 4 at the peaks: {rows}. sigma_yy agrees within "
               f"{100 * max(abs(s.dyy) for s in sc):.0f} %; the sign pattern of the paper "
               f"({'found' if pattern else 'not found'}) depends on the domains: the middle domain alone gives "
               + "; ".join(f"syy {_pct(s.syy_mid / s.syy_calc - 1)}, sxx {_pct(s.sxx_mid / s.sxx_calc - 1)}"
                           for s in sc) + ".")

    # Fig. 5: force chains, central domain, tension distribution
    if 2 in run.snapshots and 3 in run.snapshots:
        c2, _, b2 = run.snapshot(2)
        c3, _, _ = run.snapshot(3)
        o2, o3 = an.strong_chain_orientation(c2), an.strong_chain_orientation(c3)
        dl = an.domain_loading(run)
        td = an.tension_distribution(b2)
        chains_ok = o2["strong_vertical"] > 0.5 and o2["weighted_anisotropy"] > o3["weighted_anisotropy"]
        centre_ok = all(pm > ps for _, pm, ps in dl)
        v4 = True if (chains_ok and centre_ok) else (None if (chains_ok or centre_ok) else False)
        out.append(f"4. *Strong force chains mostly vertical while loading, the central domain more loaded than the "
                   f"sides; more isotropic on unloading (Fig. 5).* {_verdict(v4)} (force chains: "
                   f"{'yes' if chains_ok else 'no'}; central domain: {'yes' if centre_ok else 'no'}): at 60 kPa "
                   f"{100 * o2['strong_vertical']:.0f} % of the strong contacts (force above the mean) are within 45 "
                   f"deg of the vertical, force-weighted fabric anisotropy (F_yy - F_xx)/(F_yy + F_xx) = "
                   f"{o2['weighted_anisotropy']:+.3f}; unloading at 10 kPa: {100 * o3['strong_vertical']:.0f} % and "
                   f"{o3['weighted_anisotropy']:+.3f}. Mean stress of the middle domain against the sides at the "
                   "peaks: " + "; ".join(f"cycle {c}: {pm / 1e3:.1f} vs {ps / 1e3:.1f} kPa" for c, pm, ps in dl) + ".")
        out.append(f"5. *Tension larger on the top and bottom of the bag than on its sides (Fig. 5b, the reason "
                   f"given for finding 3).* {_verdict(td['T_top_bottom'] > td['T_ends'])}: at 60 kPa the bonds "
                   f"on the top and bottom carry {td['T_top_bottom']:.0f} N/m on average, those on the rounded "
                   f"ends {td['T_ends']:.0f} N/m.")

    # Fig. 9: loops and plastic strain
    cm = an.cycles(run)
    if len(cm) >= 2:
        first = cm[0].plastic_strain
        later = [m.plastic_strain for m in cm[1:]]
        ok = first > 0.02 and all(abs(x) < 0.25 * first for x in later)
        out.append(f"6. *Strongly nonlinear loading and unloading, a closed hysteresis loop per cycle, large "
                   f"plastic strain after the first loading (Fig. 9).* {_verdict(ok)}: residual strain left by "
                   f"cycle 1: {first:.4f}; by the later cycles: " + ", ".join(f"{x:.4f}" for x in later) +
                   " (loops close to within " + f"{100 * max(abs(x) for x in later) / first:.0f} % of the first "
                   "cycle's plastic strain); loop work per cycle " +
                   ", ".join(f"{m.work / 1e3:.2f}" for m in cm) + " kJ/m^3.")

    # Fig. 12: friction
    if "friction" in runs:
        cf = an.cycles(runs["friction"])
        ks = [m.secant_stiffness for m in cm]
        kf = [m.secant_stiffness for m in cf]
        grows = all(b > a for a, b in zip(kf, kf[1:]))
        out.append(f"7. *With plate-bag friction 0.2 the loops resemble the experiment, whose stiffness grows with "
                   f"the number of cycles (Figs. 11-12).* {_verdict(grows)}: loading secant stiffness per cycle, "
                   f"friction: " + ", ".join(f"{k / 1e6:.3f}" for k in kf) + " MPa; smooth plates: " +
                   ", ".join(f"{k / 1e6:.3f}" for k in ks) + " MPa. Peak strain of cycle 1: friction "
                   f"{cf[0].strain_peak:.4f}, smooth {cm[0].strain_peak:.4f}.")

    # strength
    if strength is not None:
        sp = an.strength_at_peaks(run, strength["phi_deg"], strength["c_Pa"])
        ok = all(s.sigma1f >= s.sigma_applied for s in sp)
        out.append(f"8. *The strength formula with c_T at the maximum strain predicts the strength (Eq. 16 and "
                   f"sigma_1f = 2 (c_s + c_T) sqrt(Kp), uniaxial).* With phi_s = {strength['phi_deg']:.1f} deg and "
                   f"c_s = {strength['c_Pa']:.0f} Pa from our biaxial tests: " +
                   "; ".join(f"cycle {s.cycle}: eps {s.strain:.3f}, c_T {s.c_T / 1e3:.1f} kPa (with the DEM "
                             f"tension and measured B, H: {s.c_T_dem / 1e3:.1f} kPa), sigma_1f "
                             f"{s.sigma1f / 1e3:.1f} kPa against {s.sigma_applied / 1e3:.1f} kPa applied"
                             for s in sp) +
                   f". The bag carried the applied peak without failing, {'consistent' if ok else 'inconsistent'} "
                   "with a predicted strength at or above it; the test does not reach failure, so the formula's "
                   "strength itself is not verified by it.")
    else:
        out.append("8. *Strength formula:* not evaluated: no calibrated phi_s, c_s "
                   "(postproc/soilbag/data/soil_strength.json, made by `make biaxial`).")
    return out


ACCURACY_FILE = Path(__file__).resolve().parent / "data" / "accuracy.json"


def accuracy_section(variables: dict, path: Path = ACCURACY_FILE) -> list[str]:
    """What the accuracy study (docs/accuracy.md) measured for this run's
    numerical settings: the study's run with the same time-step fraction, rate,
    damping and servo gain, its errors against the converged reference."""
    lines = ["## Accuracy of these settings", ""]
    if not path.exists():
        return lines + ["Not known: no accuracy study (postproc/soilbag/data/accuracy.json, made by `make study`).", ""]
    study = json.loads(path.read_text())
    want = {"fraction": float(variables.get("dt_fraction", 0.5)), "rate": float(variables.get("rate", 2.4e4)),
            "alpha": float(variables.get("alpha", 0.3)), "servo_alpha": float(variables.get("servo_alpha", 0.5))}
    if float(variables.get("dt", 0)) > 0:
        want["fraction"] = float(variables["dt"]) / study["dt_crit"]

    def same_program(r):
        st = r["settings"]
        return (abs(st["rate"] / want["rate"] - 1) < 1e-6 and abs(st["alpha"] - want["alpha"]) < 1e-9
                and abs(st["servo_alpha"] - want["servo_alpha"]) < 1e-9
                and float(st.get("hold_trough", 0)) == float(variables.get("hold_trough", 0)) and r["np"] == 1)
    cands = sorted(((n, r) for n, r in study["runs"].items() if same_program(r)), key=lambda x: x[1]["fraction"])
    below = [c for c in cands if c[1]["fraction"] <= want["fraction"] * 1.03]
    above = [c for c in cands if c[1]["fraction"] >= want["fraction"] * 0.97]
    if not below or not above:
        return lines + [f"The study has no runs around these settings (time step {want['fraction']:.2f} of the "
                        f"critical one, rate {want['rate']:g} N/s per m, damping {want['alpha']:g}, servo gain "
                        f"{want['servo_alpha']:g}); see docs/accuracy.md for the settings it measured.", ""]
    used = {below[-1][0]: below[-1][1], above[0][0]: above[0][1]}
    kinds = ("eps_peak", "eps_res", "T_peak", "W", "dyy", "dxx")
    e = {k: max(r["errors_by_kind"].get(k, float("nan")) for r in used.values()) for k in kinds}
    labels = {"eps_peak": "peak strain", "eps_res": "residual strain", "T_peak": "tension at the peaks",
              "W": "work per cycle", "dyy": "Eq. 4 difference yy (points)", "dxx": "Eq. 4 difference xx (points)"}
    noise = study.get("noise_floor", {})
    ref = study["reference"]["settings"]
    names = " and ".join(f"`{n}` ({r['fraction']:.2f})" for n, r in used.items())
    lines += [f"These numerical settings (time step {want['fraction']:.2f} of the critical one, rate {want['rate']:g} "
              f"N/s per m, damping {want['alpha']:g}, servo gain {want['servo_alpha']:g}) lie within the accuracy "
              f"study's runs {names} (docs/accuracy.md; time-step fractions in brackets). The larger of their errors "
              f"against the study's reference (time step {ref['dt'] / study['dt_crit']:.2f} of the critical one, rate "
              f"{ref['rate']:g}) over the three cycles, by output, beside the round-off noise floor between twin runs:",
              "", "| output | error [%] | noise floor [%] | within 2 % or the noise floor |", "|---|---|---|---|"]
    for k in kinds:
        ok = e[k] <= max(study["goal"], noise.get(k, 0.0))
        lines.append(f"| {labels[k]} | {100 * e[k]:.2f} | {100 * noise.get(k, float('nan')):.2f} | "
                     f"{'yes' if ok else 'no'} |")
    lines += ["", "The peak strain and the tension at the peaks are as accurate as a single run can be; the residual "
              "strain and the loop work depend on the loading rate (the bag is still rebounding when the load turns at "
              "the trough), and the Eq. 4 differences scatter by tens of points between twin runs: read them as "
              "such. The study ran its own sample of the same generator (prepared at 1 rank), so these are the "
              "errors of the settings, not of this run's numbers.", ""]
    return lines


def write_report(path: Path, prep, runs: dict[str, an.Run], walls: dict[str, float], figs: dict[str, Path],
                 strength: dict | None, np_ranks: int, wall_total: float, machine: str, variables: dict,
                 engine: str = "liggghts") -> Path:
    run = runs["smooth"]
    g = run.geometry
    lines = [f"# Soilbag under cyclic compression: DEM against the paper's formulas",
             "",
             f"Made by `make run` (`python3 -m soilbag.paper`) on {time.strftime('%Y-%m-%d %H:%M')}, {machine}, "
             f"{np_ranks} MPI rank(s), engine {ENGINE_NAMES.get(engine, engine)}. Total wall time {wall_total / 60:.1f} min (sample preparation "
             f"{prep.wall_time:.0f} s; cyclic tests: " + ", ".join(f"{k} {v:.0f} s" for k, v in walls.items()) + ").",
             "",
             "## The model",
             "",
             f"* Bag: {prep.summary.n_bag} disks of {1e3 * g.d_bag:.0f} mm on the stadium B = {g.B} m, H = {g.H} m "
             f"(r0 = {g.r0:g} m, l0 = {g.l0:g} m), parallel bonds pb_kn = {g.pb_kn:.0e} N/m^3, pb_ks = 1e7, tension "
             f"only; Eq. 15's stiffness k = kbar_n Abar / n = {g.k_bag:.1f} N/m.",
             f"* Soil: {prep.summary.n_soil} disks of {1e3 * prep.summary.d_min:.1f}-{1e3 * prep.summary.d_max:.1f} "
             "mm (uniform diameters with d_max/d_min = 4, scaled to porosity 0.18 in the bag: "
             "docs/sample_preparation.md); contacts of Table 1 as pairs (decks/lib/materials_paper.in); local "
             "damping 0.3; no gravity.",
             "* Plates: bottom fixed, top servo-controlled (fix wall/servo): preload 0.8 kN/m, "
             f"{variables.get('cycles', 3)} cycles 0.8 -> 24 -> 0.8 kN/m (2 -> 60 kPa on B), rate "
             f"{variables.get('rate', 2.4e4):g} N/s per metre; bag-plate kn = 9.9e6 N/m; friction case mu = 0.2 "
             "with kt = 9.9e5 N/m.",
             "* Vertical strain eps = 1 - (plate gap - d_bag)/H: the strain of the bag's centreline from the "
             "generated shape (so Eqs. 13-15 apply with r0, l0 as generated).",
             "* Measured stresses: three circular domains of radius 25 mm at x = -0.15, 0, +0.15 m on the bag's "
             "mid-height, moving with it (fix stress/region, contact-point rule); Eq. 4 uses the plate stress as "
             "sigma1, sigma3 = 0, the mean bond tension and the bag's current width and height.",
             "* Deck variables given: " + (", ".join(f"{k} = {v}" for k, v in variables.items()) or "none") + ".",
             "",
             "## The prepared sample",
             "",
             f"Seed {prep.seed}" + (" (rejected before it: " + ", ".join(f"seed {s}: anisotropy {a:+.1%}"
                                                                         for s, a in prep.rejected) + ")"
                                    if prep.rejected else "") + ".",
             "",
             prep.summary.table(),
             "## Per-cycle metrics",
             ""]
    vol = g.B * g.H
    for name, r in runs.items():
        lines += [f"**{name} plates** (work per metre: the loop work times B H = {vol:.3f} m^2)", "",
                  cycle_table(an.cycles(r), volume=vol)]
    lines += ["## Tension at the load peaks (Fig. 7)", "",
              "| cycle | strain | T DEM [N/m] | T DEM - T start [N/m] | Eq. 15, constant area [N/m] | ratio to T "
              "| ratio to T - T start | Eq. 15, measured area [N/m] | ratio to T | area change |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for t in an.tension_at_peaks(run):
        lines.append(f"| {t.cycle} | {t.strain:.4f} | {t.T_dem:.1f} | {t.T_dem - t.T_start:.1f} | {t.T_eq15:.1f} "
                     f"| {t.ratio:.3f} | {t.ratio_gained:.3f} | {t.T_eq15_area:.1f} | {t.ratio_area:.3f} "
                     f"| {_pct(t.area_change)} |")
    lines += ["", "## Stresses of the wrapped soil at the load peaks (Fig. 8)", "",
              "| cycle | plate [kPa] | syy Eq. 4 | syy measured (mean) | diff | sxx Eq. 4 | sxx measured | diff |",
              "|---|---|---|---|---|---|---|---|"]
    for s in an.stresses_at_peaks(run):
        lines.append(f"| {s.cycle} | {s.sigma_plate / 1e3:.1f} | {s.syy_calc / 1e3:.1f} | {s.syy_meas / 1e3:.1f} "
                     f"| {_pct(s.dyy)} | {s.sxx_calc / 1e3:.1f} | {s.sxx_meas / 1e3:.1f} | {_pct(s.dxx)} |")
    if strength is not None:
        lines += ["", "## Predicted strength at the load peaks", "",
                  f"phi_s = {strength['phi_deg']:.2f} deg, c_s = {strength['c_Pa']:.0f} Pa "
                  f"({provenance_text(strength)}).", "",
                  "| cycle | strain | c_T Eq. 16 [kPa] | c_T Eq. 7 with DEM T [kPa] | sigma_1f [kPa] | applied [kPa] |",
                  "|---|---|---|---|---|---|"]
        for s in an.strength_at_peaks(run, strength["phi_deg"], strength["c_Pa"]):
            lines.append(f"| {s.cycle} | {s.strain:.4f} | {s.c_T / 1e3:.2f} | {s.c_T_dem / 1e3:.2f} "
                         f"| {s.sigma1f / 1e3:.1f} | {s.sigma_applied / 1e3:.1f} |")
    lines += [""] + accuracy_section(variables)
    lines += ["", "## The paper's findings, tested", ""] + findings(runs, strength) + ["", "## Figures", ""]
    captions = {"fig5_force_chains": "Fig. 5: contact forces and bag tension, cycle 1",
                "fig6_displacements": "Fig. 6: displacement of the soil since the start of loading",
                "fig7_tension_strain": "Fig. 7: bag tension against vertical strain",
                "fig8_soil_stress": "Fig. 8: stresses of the wrapped soil, measured and Eq. 4",
                "fig9_12_hysteresis": "Figs. 9 and 12: stress-strain loops, smooth plates and plate friction",
                "area_strain": "The constant-area assumption (Eq. 12) and Eq. 14 against the DEM"}
    for key, p in figs.items():
        lines += [f"### {captions.get(key, key)}", "", f"![{key}]({p.name})", ""]
    lines += ["## Choices the paper leaves open", "",
              "Soil size distribution and porosity, preparation protocol, fabric acceptance "
              "(docs/sample_preparation.md); loading rate and ramp smoothing (docs/fix_wall_servo.md); the "
              "plate-friction case's tangential stiffness; positions and size of the measurement domains; "
              "the strain definition; the bond's tension-only behaviour (a woven bag carries no compression). "
              "No parameter was tuned towards the paper's results.", ""]
    path.write_text("\n".join(lines))
    return path

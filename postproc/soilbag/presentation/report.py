"""Markdown report of cyclic soilbag runs (the paper's test or any generated
bag): a leak banner, the model as run (from the scene and the run records),
tables of DEM against the formulas, each qualitative finding of the paper
tested with numbers, figures."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..analysis import cyclic as an
from ..analysis import findings as fd
from ..analysis.findings import friction_run
from ..analysis.statistics import Interval, prediction_halfwidth
from ..analysis.summary import (ENSEMBLE_OUTPUTS, PHASE_NAMES, comparable_settings, run_summary, scene_summary,
                                settings_differences)
from ..analysis.metrics import table as cycle_table
from ..model.calibration import ACCURACY_FILE, ENSEMBLE_FILE, QUASISTATIC_FILE, provenance_text


def _verdict(ok: bool | None) -> str:
    return {True: "**reproduced**", False: "**not reproduced**", None: "**partly reproduced**"}[ok]


def _pct(x: float) -> str:
    return f"{100 * x:+.1f} %"


def _mu_bw(run: an.Run) -> str:
    return run.variables.get("mu_bw", "?")


def findings(runs: dict[str, an.Run], strength: dict | None, strength_note: str = "") -> list[str]:
    """The paper's qualitative findings tested on the first run (the smooth-plate
    case), the friction finding on a run with plate friction."""
    run = next(iter(runs.values()))
    out = []
    if not run.peaks() or int(np.sum(run.loading(1))) < 8:
        return [f"Not evaluated: `{run.label}` has no complete first loading (its load program did not reach a "
                "peak), so there is nothing to test the paper's findings on."]

    # Fig. 7: T nonlinear in eps
    nl = an.tension_nonlinearity(run)
    ok = nl.slope_ratio > fd.SLOPE_RATIO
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
    close = all(abs(s.dyy) < fd.EQ4_CLOSE for s in sc)
    first_close = bool(sc) and abs(sc[0].dyy) < fd.EQ4_CLOSE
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
        chains_ok = o2["strong_vertical"] > fd.STRONG_VERTICAL and o2["weighted_anisotropy"] > o3["weighted_anisotropy"]
        centre_ok = all(pm > ps for _, pm, ps in dl)
        v4 = True if (chains_ok and centre_ok) else (None if (chains_ok or centre_ok) else False)
        s2, s3 = run.snapshots[2]["sigma"] / 1e3, run.snapshots[3]["sigma"] / 1e3
        out.append(f"4. *Strong force chains mostly vertical while loading, the central domain more loaded than the "
                   f"sides; more isotropic on unloading (Fig. 5).* {_verdict(v4)} (force chains: "
                   f"{'yes' if chains_ok else 'no'}; central domain: {'yes' if centre_ok else 'no'}): at the peak "
                   f"({s2:.0f} kPa) {100 * o2['strong_vertical']:.0f} % of the strong contacts (force above the mean) "
                   f"are within 45 deg of the vertical, force-weighted fabric anisotropy (F_yy - F_xx)/(F_yy + F_xx) = "
                   f"{o2['weighted_anisotropy']:+.3f}; unloading at {s3:.0f} kPa: {100 * o3['strong_vertical']:.0f} % and "
                   f"{o3['weighted_anisotropy']:+.3f}. Mean stress of the middle domain against the sides at the "
                   "peaks: " + "; ".join(f"cycle {c}: {pm / 1e3:.1f} vs {ps / 1e3:.1f} kPa" for c, pm, ps in dl) + ".")
        out.append(f"5. *Tension larger on the top and bottom of the bag than on its sides (Fig. 5b, the reason "
                   f"given for finding 3).* {_verdict(td['T_top_bottom'] > td['T_ends'])}: at the peak the bonds "
                   f"on the top and bottom carry {td['T_top_bottom']:.0f} N/m on average, those on the rounded "
                   f"ends {td['T_ends']:.0f} N/m.")

    # Fig. 9: loops and plastic strain
    cm = an.cycles(run)
    if len(cm) >= 2:
        first = cm[0].plastic_strain
        later = [m.plastic_strain for m in cm[1:]]
        ok = first > fd.PLASTIC_FIRST and all(abs(x) < fd.LATER_OVER_FIRST * first for x in later)
        out.append(f"6. *Strongly nonlinear loading and unloading, a closed hysteresis loop per cycle, large "
                   f"plastic strain after the first loading (Fig. 9).* {_verdict(ok)}: residual strain left by "
                   f"cycle 1: {first:.4f}; by the later cycles: " + ", ".join(f"{x:.4f}" for x in later) +
                   " (loops close to within " + f"{100 * max(abs(x) for x in later) / first:.0f} % of the first "
                   "cycle's plastic strain); loop work per cycle " +
                   ", ".join(f"{m.work / 1e3:.2f}" for m in cm) + " kJ/m^3.")

    # Fig. 12: friction
    fr = friction_run(runs)
    if fr is not None:
        cf = an.cycles(fr[1])
        ks = [m.secant_stiffness for m in cm]
        kf = [m.secant_stiffness for m in cf]
        grows = all(b > a for a, b in zip(kf, kf[1:]))
        out.append(f"7. *With plate-bag friction the loops resemble the experiment, whose stiffness grows with "
                   f"the number of cycles (Figs. 11-12; the paper's friction 0.2).* {_verdict(grows)}: loading secant "
                   f"stiffness per cycle, friction {_mu_bw(fr[1])} (`{fr[0]}`): " +
                   ", ".join(f"{k / 1e6:.3f}" for k in kf) + " MPa; smooth plates: " +
                   ", ".join(f"{k / 1e6:.3f}" for k in ks) + " MPa. Peak strain of cycle 1: friction "
                   f"{cf[0].strain_peak:.4f}, smooth {cm[0].strain_peak:.4f}.")

    # strength
    if strength is not None:
        sp = an.strength_at_peaks(run, strength["phi_deg"], strength["c_Pa"])
        ok = all(s.sigma1f >= s.sigma_applied for s in sp)
        out.append(f"8. *The strength formula with c_T at the maximum strain predicts the strength (Eq. 16 and "
                   f"sigma_1f = 2 (c_s + c_T) sqrt(Kp), uniaxial).* With phi_s = {strength['phi_deg']:.1f} deg and "
                   f"c_s = {strength['c_Pa']:.0f} Pa from our biaxial tests{strength_note}: " +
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


def accuracy_section(variables: dict, path: Path = ACCURACY_FILE, scene=None) -> list[str]:
    """What the accuracy study (docs/accuracy.md) measured for this run's
    numerical settings: the study's run with the same time-step fraction, rate,
    damping and servo gain, its errors against the converged reference."""
    lines = ["## Accuracy of these settings", ""]
    if float(variables.get("eq_ratio", 0) or 0) > 0 or float(variables.get("eq_rate", 0) or 0) > 0:
        return lines + quasistatic_accuracy(variables, scene=scene)
    if scene is not None and not scene.is_paper_bag:
        lines += ["The accuracy study ran on the paper's bag (B = 0.4 m, H = 0.1 m, 180 bag disks, 479 soil disks); "
                  f"this run's bag is another ({scene.describe()}), so the study's errors are a guide for these "
                  "settings, not a measurement of this bag.", ""]
    if not path.exists():
        return lines + ["Not known: no accuracy study (postproc/soilbag/data/accuracy.json, made by `make study`).", ""]
    needed = ("dt", "dt_fraction", "rate", "alpha", "servo_alpha")
    if not all(k in variables for k in needed):
        return lines + ["Not known: the run has no record of its numerical settings (time step, rate, damping, servo "
                        "gain); run the deck through `python3 -m soilbag deck` to record them.", ""]
    study = json.loads(path.read_text())
    want = {"fraction": float(variables["dt_fraction"]), "rate": float(variables["rate"]),
            "alpha": float(variables["alpha"]), "servo_alpha": float(variables["servo_alpha"])}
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


# the equilibrium control's knobs (decks/soilbag_cyclic) a run must share with a run of the quasi-static study
EQ_KNOBS = ("eq_ratio", "eq_stages", "eq_rate", "eq_max", "rate", "alpha", "servo_alpha")
EQ_DEFAULTS = {"eq_stages": 1, "eq_rate": 0}


def quasistatic_accuracy(variables: dict, path: Path | None = None, scene=None) -> list[str]:
    """What the quasi-static study (docs/quasistatic.md) measured for a run under
    equilibrium control: its run with the same tolerance, increments, maximum hold,
    rate and damping, its errors against the study's reference beside the noise
    floor at those settings."""
    path = QUASISTATIC_FILE if path is None else path
    lines = []
    if scene is not None and not scene.is_paper_bag:
        lines += ["The quasi-static study ran on the paper's bag; this run's bag is another "
                  f"({scene.describe()}), so its errors are a guide for these settings, not a measurement of this bag.",
                  ""]
    if not path.exists():
        return lines + ["Not known: no quasi-static study (postproc/soilbag/data/quasistatic.json, made by "
                        "`make study`).", ""]
    study = json.loads(path.read_text())

    def knob(src: dict, k: str) -> float:
        return float(src.get(k, EQ_DEFAULTS.get(k, 0)) or 0)

    want = {k: knob(variables, k) for k in EQ_KNOBS}
    match = [(n, r) for n, r in study["runs"].items() if r["np"] == 1 and r["group"] not in ("today", "reference")
             and all(math.isclose(knob(r["settings"], k), want[k], rel_tol=1e-9, abs_tol=1e-300) for k in EQ_KNOBS)]
    settings = (f"force ratio {want['eq_ratio']:g}, {int(want['eq_stages'])} load increments per ramp, at most "
                f"{want['eq_max']:g} s per hold, rate {want['rate']:g} N/s per m between the holds"
                + (f", strain-rate tolerance {want['eq_rate']:g} 1/s" if want["eq_rate"] else "")
                + f", damping {want['alpha']:g}, servo gain {want['servo_alpha']:g}")
    if not match:
        return lines + [f"The quasi-static study has no run at these settings ({settings}); see docs/quasistatic.md "
                        "for the settings it measured.", ""]
    # a setting with twins: the mean of its twins (group "setting") rather than one draw of it
    name, r = sorted(match, key=lambda m: m[1]["group"] != "setting")[0]
    noise = study.get("limit_floor", study.get("noise_floor", {}))
    goal = study.get("goal", 0.02)
    labels = {"eps_peak": "peak strain", "eps_res": "residual strain", "T_peak": "tension at the peaks",
              "W": "work per cycle", "dyy": "Eq. 4 difference yy (points)", "dxx": "Eq. 4 difference xx (points)"}
    ref = study["reference"]["settings"]
    lines += [f"These settings ({settings}) are the quasi-static study's run `{name}` (docs/quasistatic.md). Its errors "
              f"against the study's converged value (the mean of its finest runs, down to a force ratio of "
              f"{ref.get('eq_ratio'):g} and {ref.get('eq_stages')} increments) "
              "over the three cycles, by output, beside the study's noise floor (the larger of its round-off twins' and "
              "the scatter of all its equilibrium-controlled runs):",
              "", "| output | error [%] | noise floor [%] | within 2 % or the noise floor |", "|---|---|---|---|"]
    for k, label in labels.items():
        e = r["errors_by_kind"].get(k, float("nan"))
        ok = e <= max(goal, noise.get(k, 0.0))
        lines.append(f"| {label} | {100 * e:.2f} | {100 * noise.get(k, float('nan')):.2f} | {'yes' if ok else 'no'} |")
    lines += ["", "The study ran its own sample of the same generator at a time step of 0.5 of the critical one as its "
              "tool estimates it (the time step does not change the outputs beyond their noise floor between 0.33 and "
              "0.65 of the critical one: docs/accuracy.md), so these are the errors of the settings, not of this run's "
              "numbers.", ""]
    return lines


def findings_table(judged: list[dict], this_run: dict | None = None) -> list[str]:
    """The paper's findings judged over an ensemble (soilbag.studies.ensemble.judge) as
    a table: each finding's verdict and each criterion's interval and verdict; with
    `this_run` (criterion key -> value) a column with one run's own values."""
    lines = ["| finding | verdict | criterion | claim | n | mean ± 95 % | sd | criterion's verdict |"
             + (" this run |" if this_run is not None else ""),
             "|---|---|---|---|---|---|---|---|" + ("---|" if this_run is not None else "")]
    for f in judged:
        for k, c in enumerate(f["criteria"]):
            head = f"| {f['finding']}. {f['text']} | **{f['verdict']}** |" if k == 0 else "| | |"
            row = (f"{head} {c['meaning']} (`{c['key']}`) | {c['claim']} {c['threshold']:g} | {c['n']} | "
                   f"{c['mean']:.4g} ± {c['ci95']:.3g} | {c['sd']:.3g} | {c['verdict']} |")
            if this_run is not None:
                x = this_run.get(c["key"])
                row += f" {'—' if x is None else f'{x:.4g}'} |"
            lines.append(row)
    return lines


def ensemble_section(runs: dict[str, an.Run], strength: dict | None, path: Path | None = None) -> list[str]:
    """This run beside the ensemble (make ensemble: postproc/soilbag/data/ensemble.json)
    when it ran the ensemble's scene and settings: each per-cycle output against
    the ensemble's mean, the 95 % interval of that mean and the 95 % prediction
    interval of one run (a single run scatters by the ensemble's sd, so it is judged
    against the latter and flagged when outside); each finding's verdict over the
    ensemble beside this run's own value of its criteria."""
    path = ENSEMBLE_FILE if path is None else path
    lines = ["## This run beside the ensemble", ""]
    if not path.exists():
        return lines + ["Not known: no ensemble (postproc/soilbag/data/ensemble.json, made by `make ensemble`).", ""]
    ens = json.loads(path.read_text())
    run = next(iter(runs.values()))
    mine = comparable_settings(scene_summary(run.scene) if run.scene is not None else None,
                               {label: r.variables for label, r in runs.items()})
    differ = settings_differences(mine, ens.get("settings", {"scene": {}, "cases": {}}))
    prov = ens.get("provenance", {})
    what = (f"the ensemble of {prov.get('seeds', '?')} independently generated and prepared samples "
            f"(`{prov.get('command', 'make ensemble')}`, {prov.get('date', '?')}; docs/ensemble.md)")
    if differ:
        return lines + [f"This run's scene or settings differ from {what}, so it is not set beside it: "
                        + "; ".join(differ[:8]) + ("; ..." if len(differ) > 8 else "") + ".", ""]
    summ = {label: run_summary(r) for label, r in runs.items()}
    labels = {key: (label, unit, scale) for _, key, label, unit, scale in ENSEMBLE_OUTPUTS}
    lines += [f"This run has the scene and settings of {what}. Each output of this run beside the ensemble's mean, "
              "the 95 % interval of that mean, and the 95 % prediction interval of one run drawn like the samples "
              "(mean ± t sd sqrt(1 + 1/n)): a single run is judged against the latter; **outside** marks a value "
              "beyond it.", "",
              "| case | cycle | output | this run | ensemble mean ± 95 % | one run's 95 % range | n | |",
              "|---|---|---|---|---|---|---|---|"]
    outside = []
    for row in ens.get("rows", []):
        if row["case"] not in summ or row["output"] not in labels or not row.get("n"):
            continue
        block = next(b for b, k, *_ in ENSEMBLE_OUTPUTS if k == row["output"])
        value = next((x.get(row["output"]) for x in summ[row["case"]].get(block, [])
                      if int(x["cycle[-]"]) == int(row["cycle"])), None)
        if value is None:
            continue
        label, unit, scale = labels[row["output"]]
        iv = Interval(row["n"], row["mean"], row["sd"], row["ci95"])
        half = prediction_halfwidth(iv)
        out = math.isfinite(half) and abs(value - iv.mean) > half
        if out:
            outside.append(f"{row['case']} cycle {row['cycle']} {label}")
        lines.append(f"| {row['case']} | {row['cycle']} | {label} [{unit}] | {value / scale:.4g} | "
                     f"{iv.mean / scale:.4g} ± {iv.ci95 / scale:.3g} | {(iv.mean - half) / scale:.4g} to "
                     f"{(iv.mean + half) / scale:.4g} | {iv.n} | {'**outside**' if out else ''} |")
    lines += ["", ("This run falls outside the range of one run for: " + "; ".join(outside) + ". Read those numbers "
                   "as an unusual draw (or a difference this run's sample has), not as the material's response.")
              if outside else "Every output of this run lies within the range of one run of the ensemble.", ""]
    judged = ens.get("findings", [])
    if judged:
        lines += ["The paper's findings over the ensemble (each decided by the 95 % interval of its criteria's means; "
                  "reproduced when all its criteria are), with this run's own values:", ""]
        lines += findings_table(judged, fd.criteria(runs, strength))
        lines.append("")
    return lines


def equilibrium_banner(runs: dict) -> list[str]:
    """The report's words on holds that ended at fix wall/servo's eq_max without
    equilibrium (the columns unsettled[-], settled[-] of runs with equilibrium
    control, decks/soilbag_cyclic eq_ratio / eq_rate); nothing for runs without
    the control or whose holds all settled."""
    lines = []
    for label, r in runs.items():
        d = r.data
        if "unsettled[-]" not in d or not len(d["unsettled[-]"]):
            continue
        bad, good = int(d["unsettled[-]"][-1]), int(d["settled[-]"][-1])
        if bad > 0:
            first = int(np.argmax(d["unsettled[-]"] > 0))
            lines += [f"> **{bad} of the {bad + good} equilibrium holds of `{label}` ended at the maximum hold time "
                      f"without equilibrium** (the first by t = {float(d['t[s]'][first]):.3f} s, cycle "
                      f"{int(d['cycle[-]'][first])}; the run's warnings name each): the states at their ends are not "
                      "in equilibrium by the run's own criteria; read the numbers taken there with that in mind.", ""]
    return lines


def leak_banner(runs: dict[str, an.Run], prep=None) -> list[str]:
    """The report's first words when soil left a bag or a bond opened beyond the
    leak limit (how many, when, where); otherwise one line saying it did not."""
    lines = []
    for label, r in runs.items():
        lk = r.leaks
        if lk is None or not lk.recorded:
            lines.append(f"> **Leak check not in the outputs of `{label}`** (a table without the leak columns): whether "
                         "soil left the bag is not known for it.")
            continue
        if not lk.any:
            continue
        parts = []
        if lk.particles:
            where = "; ".join(f"atom {e['id']} at t = {e['t']:.3f} s (cycle {e['cycle']}, "
                              f"{PHASE_NAMES.get(e['phase'], e['phase'])}), at x = {e['x']:+.4f} m, y = {e['y']:+.4f} m"
                              for e in lk.particles[:5])
            more = f" and {len(lk.particles) - 5} more" if len(lk.particles) > 5 else ""
            parts.append(f"{len(lk.particles)} soil disk(s) left the bag: {where}{more}; at most {lk.outside_max} "
                         f"outside at one output, {lk.outside_end} at the end")
        if lk.bonds:
            e = lk.bonds[0]
            parts.append(f"{len(lk.bonds)} bond(s) opened beyond the leak limit (a gap that admits the smallest soil "
                         f"disk), the first at t = {e['t']:.3f} s (cycle {e['cycle']}): bond {e['id']} (atoms "
                         f"{e['id1']}-{e['id2']}) at strain {e['strain']:.3f} against the limit {e['limit']:.3f}")
        lines.append(f"> **Soil left the bag in `{label}`.** " + "; ".join(parts) + f". Largest bond strain "
                     f"{lk.strain_max:.3f}. The numbers of this run below are those of a bag that lost soil from then "
                     "on; read them, and the findings, with that in mind (events: leaks.txt in the run folder).")
    if prep is not None and prep.leaked:
        lines.append(f"> **Soil left the bag during the preparation**: {len(prep.leak_events)} leak event(s) "
                     f"(prep_leaks.txt), {prep.outside} soil disk(s) outside the bag polygons at the end.")
    if lines:
        return [l for x in lines for l in (x, "")]
    strains = ", ".join(f"{label} {r.leaks.strain_max:.3f}" for label, r in runs.items())
    return [f"No soil left the bag and no bond opened beyond the leak limit in any run (fix bag/chain's leak check at "
            f"every output; largest bond strain: {strains}).", ""]


def load_program(run: an.Run) -> dict:
    """preload, fmin, fmax [N/m], cycles, rate [N/s per m] of a run: its recorded
    variables, else what the table shows (rate unknown)."""
    v = run.variables
    if v:
        return {k: v.get(k) for k in ("preload", "fmin", "fmax", "cycles", "rate")} | {"source": "the run record"}
    tgt = run["target[N/m]"]
    return {"preload": float(tgt[run.cycle == 0].max()) if np.any(run.cycle == 0) else None,
            "fmin": float(tgt[run.cycle > 0].min()) if np.any(run.cycle > 0) else None, "fmax": float(tgt.max()),
            "cycles": int(run.cycle.max()), "rate": None, "source": "the table (no run record)"}


def _kn(x) -> str:
    try:
        return f"{float(x) / 1e3:g}"
    except (TypeError, ValueError):
        return "?"


SOIL_VARIABLES = ("kn_ss", "kt_ss", "mu_ss", "beta_ss", "d_rep", "rho_soil")


def strength_applies(runs: dict[str, an.Run], scene) -> str:
    """'' when the calibrated phi_s, c_s are for this run's soil (the materials of
    decks/lib/materials_paper.in at their defaults), else a note saying why not."""
    from ..io.decks import DECKS, deck_variables
    paper = deck_variables(DECKS / "lib" / "materials_paper.in")
    notes = []
    if scene is not None and Path(scene.materials).resolve() != (DECKS / "lib" / "materials_paper.in").resolve():
        notes.append(f"materials {scene.materials}")
    for label, r in runs.items():
        for k in SOIL_VARIABLES:
            if k in r.variables and float(r.variables[k]) != paper.get(k):
                notes.append(f"{k} = {r.variables[k]} in `{label}` (calibrated: {paper.get(k):g})")
    return (" (calibrated for the paper's soil, and this run's soil differs: " + "; ".join(notes) +
            ", so the strength is a guide only)") if notes else ""


def write_report(path: Path, runs: dict[str, an.Run], figs: dict[str, Path], strength: dict | None, *,
                 prep=None, prep_info: dict | None = None, title: str | None = None, made_by: str = "",
                 walls: dict[str, float] | None = None) -> Path:
    """The report of one or more cyclic runs of one scene (the first run: the
    smooth-plate case the paper's findings are tested on), with the prepared
    sample when known.  Geometry, loads and domains come from the runs' scene
    and records, never from the paper."""
    run = next(iter(runs.values()))
    g = run.geometry
    scene = run.scene
    v = run.variables
    lp = load_program(run)
    B = g.B
    prep_info = prep_info or {}
    lines = [f"# {title or 'Soilbag under cyclic compression: DEM against the paper formulas'}", ""]
    if made_by:
        lines += [made_by, ""]
    lines += leak_banner(runs, prep)
    lines += equilibrium_banner(runs)
    stack = f"a stack of {g.nbags} bags, each " if g.nbags > 1 else ""
    n_bag = scene.n_bag if scene else g.n_bonds
    dom = (f"three circular domains of radius {1e3 * float(v['r_dom']):.1f} mm at x = -{float(v['x_side']):g}, 0, "
           f"+{float(v['x_side']):g} m on the {'lowest ' if g.nbags > 1 else ''}bag's mid-height"
           if "r_dom" in v and "x_side" in v else "three circular domains (positions not recorded: no run record)")
    fr = friction_run(runs)
    plates = (f"bag-plate kn = {v.get('kn_bw', '?')} N/m" +
              (f"; friction case `{fr[0]}`: mu = {_mu_bw(fr[1])} with kt = {fr[1].variables.get('kt_bw', '?')} N/m"
               if fr else ""))
    lines += ["## The model", "",
              f"* Bag ({scene.source if scene else 'no scene description'}): {stack}{n_bag} disks of "
              f"{1e3 * g.d_bag:g} mm on the stadium B = {g.B:g} m, H = {g.H:g} m (r0 = {g.r0:g} m, l0 = {g.l0:g} m, "
              f"L0 = {2 * math.pi * g.r0 + 2 * g.l0:.4f} m, S0 = {g.area0:.5f} m^2), {g.n_bonds} parallel bonds per bag, "
              f"pb_kn = {g.pb_kn:.3g} N/m^3 ({g.pb_kn_source}), tension only; Eq. 15's stiffness "
              f"k = kbar_n Abar / n = {g.k_bag:.1f} N/m.",
              (f"* Soil: {prep.n_soil} disks of {1e3 * prep.d_min:.1f}-{1e3 * prep.d_max:.1f} mm" if prep is not None
               else f"* Soil: {scene.soil_count * scene.nbags if scene else '?'} disks") +
              (f" (uniform diameters in [{1e3 * scene.d_min:g}, {1e3 * scene.d_max:g}] mm scaled to porosity "
               f"{scene.porosity:g} in the bag: docs/sample_preparation.md; seed {scene.seed}); contacts of "
               f"{Path(scene.materials).name}" if scene else "") +
              f"; local damping {v.get('alpha', '?')}; no gravity.",
              f"* Plates: bottom fixed, top servo-controlled (fix wall/servo): preload {_kn(lp['preload'])} kN/m, "
              f"{lp['cycles']} cycle(s) {_kn(lp['fmin'])} -> {_kn(lp['fmax'])} -> {_kn(lp['fmin'])} kN/m "
              f"({float(lp['fmin']) / B / 1e3:.3g} -> {float(lp['fmax']) / B / 1e3:.3g} kPa on B), rate "
              f"{lp['rate'] if lp['rate'] is not None else '?'} N/s per metre ({lp['source']}); {plates}.",
              f"* Vertical strain eps = 1 - (plate gap - {g.nbags} d_bag)/({g.nbags} H): the strain of the bag's "
              "centreline from the generated shape (so Eqs. 13-15 apply with r0, l0 as generated).",
              f"* Measured stresses: {dom}, moving with it (fix stress/region, contact-point rule); Eq. 4 uses the "
              "plate stress as sigma1, sigma3 = 0, the mean bond tension and the bag's current width and height.",
              "* Deck variables given: " + "; ".join(
                  f"`{label}`: " + (", ".join(f"{k} = {val}" for k, val in r.record["given"].items()
                                               if k not in ("libdir", "out", "scenedir", "restart")) or "none")
                  if r.record else f"`{label}`: not recorded" for label, r in runs.items()) + ".",
              ""]
    if prep is not None:
        rejected = prep_info.get("rejected") or []
        lines += ["## The prepared sample", "",
                  (f"Seed {prep_info['seed']}" if "seed" in prep_info else f"Folder `{prep.folder}`") +
                  (" (rejected before it: " + ", ".join(f"seed {s}: anisotropy {a:+.1%}" for s, a in rejected) + ")"
                   if rejected else "") + ".", "", prep.table()]
    lines += ["## Per-cycle metrics", ""]
    vol = g.B * g.H * g.nbags
    for label, r in runs.items():
        lines += [f"**`{label}`** (mu_bw = {_mu_bw(r)}; work per metre: the loop work times B H"
                  f"{' nbags' if g.nbags > 1 else ''} = {vol:.4f} m^2)", "", cycle_table(an.cycles(r), volume=vol)]
    lines += ["## Leak check per cycle", "",
              "Soil disks outside every bag and bonds beyond the leak limit (the largest count at one output of the "
              "cycle), the largest bond strain (r - r0)/r0 (fix bag/chain, every output).", "",
              "| run | cycle | soil outside | bonds beyond the limit | largest bond strain |", "|---|---|---|---|---|"]
    for label, r in runs.items():
        if r.leaks is None or not r.leaks.recorded:
            lines.append(f"| `{label}` | - | not in the outputs | not in the outputs | - |")
            continue
        for c in sorted(set(r.cycle)):
            m = r.cycle == c
            lines.append(f"| `{label}` | {c if c > 0 else 'preload'} | {int(r['outside[-]'][m].max())} | "
                         f"{int(r['stretched[-]'][m].max())} | {r['strain_max[-]'][m].max():.4f} |")
    if not run.peaks():
        lines += ["", f"No load peak in `{run.label}`: the load program did not reach a cycle, so there are no peak "
                  "tables (tension against Eq. 15, Eq. 4, strength)."]
    lines += ["", "## Tension at the load peaks (Fig. 7)", "",
              "| cycle | strain | T DEM [N/m] | T DEM - T start [N/m] | Eq. 15, constant area [N/m] | ratio to T "
              "| ratio to T - T start | Eq. 15, measured area [N/m] | ratio to T | area change |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for t in an.tension_at_peaks(run):
        lines.append(f"| {t.cycle} | {t.strain:.4f} | {t.T_dem:.1f} | {t.T_dem - t.T_start:.1f} | {t.T_eq15:.1f} "
                     f"| {t.ratio:.3f} | {t.ratio_gained:.3f} | {t.T_eq15_area:.1f} | {t.ratio_area:.3f} "
                     f"| {_pct(t.area_change)} |")
    lines += ["", "## Stresses of the wrapped soil at the load peaks (Fig. 8)", "",
              "| cycle | plate [kPa] | syy Eq. 4 [kPa] | syy measured (mean) [kPa] | diff | sxx Eq. 4 [kPa] | "
              "sxx measured [kPa] | diff |", "|---|---|---|---|---|---|---|---|"]
    for s in an.stresses_at_peaks(run):
        lines.append(f"| {s.cycle} | {s.sigma_plate / 1e3:.1f} | {s.syy_calc / 1e3:.1f} | {s.syy_meas / 1e3:.1f} "
                     f"| {_pct(s.dyy)} | {s.sxx_calc / 1e3:.1f} | {s.sxx_meas / 1e3:.1f} | {_pct(s.dxx)} |")
    lines += soil_stress_section(run)
    note = strength_applies(runs, scene)
    if strength is not None:
        lines += ["", "## Predicted strength at the load peaks", "",
                  f"phi_s = {strength['phi_deg']:.2f} deg, c_s = {strength['c_Pa']:.0f} Pa "
                  f"({provenance_text(strength)}){note}.", "",
                  "| cycle | strain | c_T Eq. 16 [kPa] | c_T Eq. 7 with DEM T [kPa] | sigma_1f [kPa] | applied [kPa] |",
                  "|---|---|---|---|---|---|"]
        for s in an.strength_at_peaks(run, strength["phi_deg"], strength["c_Pa"]):
            lines.append(f"| {s.cycle} | {s.strain:.4f} | {s.c_T / 1e3:.2f} | {s.c_T_dem / 1e3:.2f} "
                         f"| {s.sigma1f / 1e3:.1f} | {s.sigma_applied / 1e3:.1f} |")
    lines += [""] + accuracy_section(v, scene=scene)
    lines += ensemble_section(runs, strength)
    lines += ["", "## The paper's findings, tested", ""]
    leaked = [label for label, r in runs.items() if r.leaks is not None and r.leaks.any]
    if leaked:
        lines += [f"Judged with the leak stated above: soil left the bag in {', '.join(f'`{x}`' for x in leaked)}, "
                  "so the verdicts for those runs come from a bag that lost soil (the cycles before the first event "
                  "are unaffected).", ""]
    lines += findings(runs, strength, note) + ["", "## Figures", ""]
    for key, fig in figs.items():
        lines += [f"### {CAPTIONS.get(key, key)}", "", f"![{key}]({fig.name})", ""]
    if walls:
        lines += ["## Wall times", "", ", ".join(f"{k}: {w:.0f} s" for k, w in walls.items()) + ".", ""]
    lines += ["## Choices the paper leaves open", "",
              "Soil size distribution and porosity, preparation protocol, fabric acceptance "
              "(docs/sample_preparation.md); loading rate and ramp smoothing (docs/fix_wall_servo.md); the "
              "plate-friction case's tangential stiffness; positions and size of the measurement domains; "
              "the strain definition; the bond's tension-only behaviour (a woven bag carries no compression). "
              "No parameter was tuned towards the paper's results.", ""]
    path.write_text("\n".join(lines))
    return path


CAPTIONS = {"fig5_force_chains": "Fig. 5: contact forces and bag tension, cycle 1",
            "fig6_displacements": "Fig. 6: displacement of the soil since the start of loading",
            "fig7_tension_strain": "Fig. 7: bag tension against vertical strain",
            "fig8_soil_stress": "Fig. 8: stresses of the wrapped soil, measured and Eq. 4",
            "fig9_12_hysteresis": "Figs. 9 and 12: stress-strain loops",
            "area_strain": "The constant-area assumption (Eq. 12) and Eq. 14 against the DEM"}


def prep_report(path: Path, prep, scene, made_by: str = "") -> Path:
    """The report of a preparation folder alone (decks/sample_prep)."""
    lines = [f"# Prepared soilbag sample `{prep.folder.name if prep.folder else ''}`", ""]
    if made_by:
        lines += [made_by, ""]
    if prep.leaked:
        lines += [f"> **Soil left the bag during the preparation**: {len(prep.leak_events)} leak event(s) "
                  f"(prep_leaks.txt), {prep.outside} soil disk(s) outside the bag polygons at the end.", ""]
    else:
        lines += [f"No soil left the bag during the preparation (largest bond strain at the end "
                  f"{prep.strain_max:.4f}).", ""]
    lines += ["## The scene", "", f"{scene.describe()} ({scene.source}).", "", "## The prepared sample", "",
              prep.table()]
    path.write_text("\n".join(lines))
    return path


def soil_stress_section(run: an.Run, path: Path = ACCURACY_FILE) -> list[str]:
    """Eq. 4 at each peak against the three domains, the middle one, the central strips and
    the whole wrapped soil (issue 13, item 5), with the verdict: the small domains' sampling
    or physics.  The small domains' round-off scatter from the accuracy study (docs/accuracy.md),
    the whole soil's from an.SOIL_NOISE."""
    rows = an.soil_stresses_at_peaks(run)
    if not rows:
        return []
    lines = ["", "## Eq. 4 against the whole wrapped soil and larger domains", ""]
    if rows[0].get("soil") is None:
        return lines + ["Not measured: this run's cyclic.txt has no whole-soil average (sxx_S, syy_S: "
                        "decks/soilbag_cyclic since issue 13)."]
    noise = json.loads(path.read_text()).get("noise_floor", {}) if path.exists() else {}
    nd = (float(noise.get("dxx", math.nan)), float(noise.get("dyy", math.nan)))
    verdict = an.eq4_verdict(rows, an.SOIL_NOISE, nd)
    lines += ["Measured / Eq. 4 - 1 at each peak (window means of 5 outputs, as above). The whole soil is the exact "
              "Love-Weber average over every soil disk (fix stress/region rule particles: the half-branches to the "
              "bag included) over the soil's area A_S (the polygon through the bag particle centres less half a bag "
              "particle's band); the strips are centred on x = 0 and span the soil's height (their area: width x "
              "(gap - 2 d_bag)). The small domains' round-off scatter is "
              f"{100 * nd[0]:.0f} points (sxx) and {100 * nd[1]:.0f} (syy) (docs/accuracy.md), the whole soil's "
              f"{100 * an.SOIL_NOISE:.0f} % ({an.SOIL_NOISE_SOURCE}).", "",
              "| cycle | plate [kPa] | measure | size [mm] | syy [kPa] | syy Eq. 4 [kPa] | diff | sxx [kPa] | "
              "sxx Eq. 4 [kPa] | diff |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        for m in r.measures:
            dxx, dyy = r.diff(m)
            size = "-" if math.isnan(m.size) else (f"r = {1e3 * m.size:.0f}" if m.name in ("domains", "middle")
                                                   else f"w = {1e3 * m.size:.0f}")
            lines.append(f"| {r.cycle} | {r.sigma_plate / 1e3:.1f} | {m.label} | {size} | {m.syy / 1e3:.2f} | "
                         f"{r.syy_eq4 / 1e3:.2f} | {_pct(dyy)} | {m.sxx / 1e3:.2f} | {r.sxx_eq4 / 1e3:.2f} | "
                         f"{_pct(dxx)} |")
    statics = an.soil_statics_at_peaks(run)
    if statics:
        lines += ["", "The statics of the soil's own shape (an.soil_statics_at_peaks: sxx = 2T/h across the flat part, "
                  "syy = (F + 2T) h / A_S, h = gap - 2 d_bag the soil's height; Eq. 4 is the same with the bag's B and "
                  "H): " + "; ".join(
                      f"cycle {c}: syy {sy / 1e3:.2f} kPa ({_pct(sy / r.get('soil').syy - 1)} of the whole soil's), "
                      f"sxx {sx / 1e3:.2f} kPa ({_pct(sx / r.get('soil').sxx - 1)})" for (c, sx, sy), r in zip(statics, rows))
                  + "."]
    chk = an.soil_boundary_check(run)
    if chk is not None:
        lines += ["", f"Check of the whole-soil average at the peak snapshot (step {chk['step']}): the statics of the "
                  f"soil's boundary from the snapshot's contacts, -(1/A_S) sum x_c (x) f_c over the "
                  f"{chk['contacts']} contacts of the bag on the soil, gives sxx {chk['sxx_boundary'] / 1e3:.2f}, "
                  f"syy {chk['syy_boundary'] / 1e3:.2f} kPa; fix stress/region's whole-soil average over that output "
                  f"interval sxx {chk['sxx_soil'] / 1e3:.2f}, syy {chk['syy_soil'] / 1e3:.2f} kPa (they differ by "
                  "the soil's unbalanced forces and the sampling over the interval only)."]
    return lines + ["", f"**Verdict.** {verdict.sentence} One run is one draw: the verdict holds for this run's "
                        "sample; judge it over an ensemble (docs/ensemble.md).", ""]

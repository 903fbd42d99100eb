"""The biaxial test of the paper's soil alone: phi_s and c_s for the strength
formula (docs/biaxial.md).

Readers for what decks/biaxial/in.biaxial writes, the peak and critical-state
stresses of one test, the Mohr-Coulomb fit over several confining stresses
(t = (s1 - s3)/2 against s = (s1 + s3)/2: slope sin(phi), intercept c cos(phi),
with standard errors), a figure, and the study itself::

    python3 -m soilbag biaxial --np 2 --out runs/biaxial

generates one sample (soilbag.io.generator, the bag soil's sizes), runs the deck at
each confining stress, and writes ``results.json``, ``biaxial.png`` and
``soil_strength.json`` into the run folder (``make biaxial`` writes the last one
to the package's ``data/soil_strength.json``, the calibrated constants that
:func:`soilbag.model.calibration.load_strength` reads).  Stresses in Pa, compression positive.
"""
from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import platform
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..analysis.statistics import running_mean  # noqa: F401 (also biaxial.running_mean, tested)
from ..io.readers import read_table

DECK = Path("decks") / "biaxial" / "in.biaxial"
RHO_SOIL = 2650.0          # kg/m^3, decks/lib/materials_paper.in (rho_soil)


# --- readers ---------------------------------------------------------------------

def read_shear(folder: str | os.PathLike) -> dict[str, np.ndarray]:
    """The shear table ``biaxial.txt`` (columns keyed ``name[unit]``)."""
    return read_table(Path(folder) / "biaxial.txt", one_row_per_step=True)


def read_prep(folder: str | os.PathLike) -> dict[str, np.ndarray]:
    """The preparation table ``biaxial_prep.txt`` (growth and consolidation)."""
    return read_table(Path(folder) / "biaxial_prep.txt", one_row_per_step=True)


def read_state(folder: str | os.PathLike) -> dict[str, float]:
    """The consolidated sample ``biaxial_state.txt`` (one row) as name -> value."""
    return {k: float(v[-1]) for k, v in read_table(Path(folder) / "biaxial_state.txt").items()}


# --- one test ----------------------------------------------------------------------

@dataclass
class StressPoint:
    """A state of one test: principal stresses (walls and Love-Weber) at an axial strain."""
    eps_a: float
    eps_v: float
    sigma1: float            # walls, Pa
    sigma3: float
    sigma1_LW: float         # Love-Weber over the sample, Pa
    sigma3_LW: float

    @property
    def s(self) -> float:
        return 0.5 * (self.sigma1 + self.sigma3)

    @property
    def t(self) -> float:
        return 0.5 * (self.sigma1 - self.sigma3)

    @property
    def phi_mobilised(self) -> float:
        """Mobilised friction angle asin(t/s), degrees (cohesionless reading)."""
        return math.degrees(math.asin(self.t / self.s))


def _smoothed(table: dict[str, np.ndarray], window: float) -> dict[str, np.ndarray]:
    eps = table["eps_a[-]"]
    step = np.median(np.diff(eps)) if len(eps) > 1 else 1.0
    n = max(1, int(round(window / step)) | 1)
    return {"eps_a": eps, "eps_v": running_mean(table["eps_v[-]"], n),
            "s1": running_mean(table["sigma1[Pa]"], n), "s3": running_mean(table["sigma3[Pa]"], n),
            "s1_LW": running_mean(table["s1_LW[Pa]"], n), "s3_LW": running_mean(table["s3_LW[Pa]"], n)}


def peak(table: dict[str, np.ndarray], window: float = 0.01) -> StressPoint:
    """The peak of t = (sigma1 - sigma3)/2 (walls), after a running mean over an
    axial-strain window (the stresses of a small sample fluctuate as force
    chains buckle: the maximum of the raw signal would be biased upward)."""
    m = _smoothed(table, window)
    k = int(np.argmax(m["s1"] - m["s3"]))
    return StressPoint(float(m["eps_a"][k]), float(m["eps_v"][k]), float(m["s1"][k]), float(m["s3"][k]),
                       float(m["s1_LW"][k]), float(m["s3_LW"][k]))


def critical_state(table: dict[str, np.ndarray], start: float = 2.0 / 3.0) -> tuple[StressPoint, float]:
    """Mean state over the last third of the shear (axial strain >= start x the
    largest), and the dilatancy rate d eps_v / d eps_a there (about zero at the
    critical state; negative: still dilating)."""
    eps = table["eps_a[-]"]
    m = eps >= start * eps.max()
    if m.sum() < 3:
        raise ValueError("too few rows for the critical state")
    rate = float(np.polyfit(eps[m], table["eps_v[-]"][m], 1)[0])
    point = StressPoint(float(eps[m].mean()), float(table["eps_v[-]"][m].mean()),
                        float(table["sigma1[Pa]"][m].mean()), float(table["sigma3[Pa]"][m].mean()),
                        float(table["s1_LW[Pa]"][m].mean()), float(table["s3_LW[Pa]"][m].mean()))
    return point, rate


def servo_error(table: dict[str, np.ndarray], sigma3: float) -> float:
    """Largest relative deviation of either side wall's stress from sigma3 during the shear."""
    return float(max(np.abs(table["sigma3_left[Pa]"] / sigma3 - 1).max(),
                     np.abs(table["sigma3_right[Pa]"] / sigma3 - 1).max()))


def inertial_number(rate: float, d_mean: float, pressure: float, rho: float = RHO_SOIL) -> float:
    """I = rate d sqrt(rho / p) (GDR MiDi 2004; quasi-static below about 1e-3)."""
    return rate * d_mean * math.sqrt(rho / pressure)


def rate_for(inertial: float, d_mean: float, pressure: float, rho: float = RHO_SOIL) -> float:
    """The axial strain rate [1/s] at which I = inertial for mean diameter d_mean and pressure p."""
    return inertial / (d_mean * math.sqrt(rho / pressure))


# --- Mohr-Coulomb fit --------------------------------------------------------------

@dataclass
class MohrCoulombFit:
    """Least-squares line t = a s + b: a = sin(phi), b = c cos(phi)."""
    phi_deg: float
    c: float                  # Pa
    phi_se_deg: float         # standard errors (from the residuals, n - 2 degrees of freedom)
    c_se: float
    slope: float
    intercept: float
    slope_se: float
    intercept_se: float
    covariance: list          # 2 x 2 of (slope, intercept)
    r2: float
    n: int

    def envelope(self, sigma: np.ndarray) -> np.ndarray:
        """Shear strength tau = c + sigma tan(phi) (the Mohr circles' tangent)."""
        return self.c + np.asarray(sigma) * math.tan(math.radians(self.phi_deg))


def mohr_coulomb_fit(s, t) -> MohrCoulombFit:
    """Fits t = s sin(phi) + c cos(phi) to the peak (or critical) states.

    Standard errors of the line from the residual variance; phi and c by
    propagating the covariance of (slope a, intercept b): phi = asin(a),
    c = b / sqrt(1 - a^2)."""
    s, t = np.asarray(s, dtype=float), np.asarray(t, dtype=float)
    n = len(s)
    if n < 3:
        raise ValueError(f"a Mohr-Coulomb fit with an uncertainty needs at least 3 tests, got {n}")
    sm, tm = s.mean(), t.mean()
    sxx = np.sum((s - sm) ** 2)
    if sxx <= 0:
        raise ValueError("the tests need different mean stresses")
    a = np.sum((s - sm) * (t - tm)) / sxx
    b = tm - a * sm
    if not -1 < a < 1:
        raise ValueError(f"slope sin(phi) = {a} outside (-1, 1)")
    res = t - (a * s + b)
    ssr = float(np.sum(res ** 2))
    sst = float(np.sum((t - tm) ** 2))
    var = ssr / (n - 2)
    cov = var * np.array([[1 / sxx, -sm / sxx], [-sm / sxx, 1 / n + sm ** 2 / sxx]])
    cos_phi = math.sqrt(1 - a * a)
    c = b / cos_phi
    grad_phi = np.array([1 / cos_phi, 0.0])                         # d phi / d(a, b), radians
    grad_c = np.array([a * b / cos_phi ** 3, 1 / cos_phi])          # d c / d(a, b)
    return MohrCoulombFit(
        phi_deg=math.degrees(math.asin(a)), c=float(c),
        phi_se_deg=math.degrees(math.sqrt(grad_phi @ cov @ grad_phi)),
        c_se=float(math.sqrt(grad_c @ cov @ grad_c)),
        slope=float(a), intercept=float(b),
        slope_se=float(math.sqrt(cov[0, 0])), intercept_se=float(math.sqrt(cov[1, 1])),
        covariance=cov.tolist(), r2=1 - ssr / sst if sst > 0 else 1.0, n=n)


# --- figure ---------------------------------------------------------------------

def figure(tests: list[dict], fit: MohrCoulombFit, path: Path, window: float = 0.01) -> Path:
    """Deviator and volumetric strain against axial strain per sigma3, and the peak
    Mohr circles with the fitted envelope."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.6), constrained_layout=True)
    colours = plt.cm.viridis(np.linspace(0, 0.9, len(tests)))
    for test, col in zip(tests, colours):
        tab, lab = test["table"], f"$\\sigma_3$ = {test['sigma3'] / 1e3:g} kPa"
        m = _smoothed(tab, window)
        ax[0].plot(100 * m["eps_a"], (m["s1"] - m["s3"]) / 1e3, color=col, label=lab)
        ax[0].plot(100 * m["eps_a"], (m["s1_LW"] - m["s3_LW"]) / 1e3, color=col, ls=":", lw=1)
        pk = test["peak"]
        ax[0].plot(100 * pk.eps_a, (pk.sigma1 - pk.sigma3) / 1e3, "o", color=col)
        ax[1].plot(100 * m["eps_a"], 100 * m["eps_v"], color=col, label=lab)
        centre, radius = pk.s, pk.t
        a = np.linspace(0, np.pi, 200)
        ax[2].plot((centre + radius * np.cos(a)) / 1e3, radius * np.sin(a) / 1e3, color=col, label=lab)
    ax[0].set_xlabel("axial strain $\\varepsilon_a$ [%]")
    ax[0].set_ylabel("deviator $\\sigma_1 - \\sigma_3$ [kPa]")
    ax[0].set_title("Stress-strain (walls; dotted: Love-Weber)")
    ax[0].legend(fontsize=8)
    ax[1].set_xlabel("axial strain $\\varepsilon_a$ [%]")
    ax[1].set_ylabel("volumetric strain $\\varepsilon_v$ [%] (compression +)")
    ax[1].set_title("Volume change")
    ax[1].axhline(0, color="k", lw=0.5)
    smax = max(t["peak"].sigma1 for t in tests)
    sig = np.linspace(0, 1.05 * smax, 50)
    ax[2].plot(sig / 1e3, fit.envelope(sig) / 1e3, "k--",
               label=f"$\\varphi_s$ = {fit.phi_deg:.1f} ± {fit.phi_se_deg:.1f}°, "
                     f"$c_s$ = {fit.c:.0f} ± {fit.c_se:.0f} Pa")
    ax[2].set_xlabel("normal stress $\\sigma$ [kPa]")
    ax[2].set_ylabel("shear stress $\\tau$ [kPa]")
    ax[2].set_title("Peak Mohr circles, Mohr-Coulomb envelope")
    ax[2].set_aspect("equal")
    ax[2].set_xlim(0, 1.05 * smax / 1e3)
    ax[2].set_ylim(0, None)
    ax[2].legend(fontsize=8, loc="upper left")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


# --- the study -----------------------------------------------------------------------

DEFAULT_SIGMA3 = (5e3, 15e3, 30e3, 60e3)


def _git_commit(root: Path) -> str:
    try:
        return subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, timeout=10).stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def analyse(folder: Path, sigma3: float, window: float) -> dict:
    """Peak and critical state of one finished test folder."""
    tab = read_shear(folder)
    state = read_state(folder)
    pk = peak(tab, window)
    cs, dilatancy = critical_state(tab)
    return {"sigma3": sigma3, "table": tab, "state": state, "peak": pk, "critical": cs,
            "dilatancy_rate": dilatancy, "servo_error": servo_error(tab, sigma3)}


def _summary(test: dict) -> dict:
    pk, cs = test["peak"], test["critical"]
    out = {"sigma3_target_Pa": test["sigma3"], "rate_per_s": test.get("rate"),
           "inertial_number": test.get("inertial"), "wall_time_s": test.get("wall_time"),
           "porosity0": test["state"]["porosity0[-]"], "coordination0": test["state"]["Z0[-]"],
           "W0_m": test["state"]["W0[m]"], "H0_m": test["state"]["H0[m]"],
           "side_wall_servo_max_error": test["servo_error"]}
    for name, p in (("peak", pk), ("critical", cs)):
        out[name] = {**asdict(p), "s_Pa": p.s, "t_Pa": p.t, "phi_mobilised_deg": p.phi_mobilised}
    out["critical"]["dilatancy_rate"] = test["dilatancy_rate"]
    return out


def run_study(out: Path, np_ranks: int, sigma3s: list[float], count: int, seed: int, inertial: float,
              strain_max: float, window: float, build: str | None, strength_file: Path,
              argv: list[str], deck_vars: dict[str, str] | None = None, fresh: bool = False) -> int:
    """The tests at every confining stress and the fit.  Each finished test is a
    restart point (<out>/run_state.json, soilbag.studies.paper.RunState): the study
    run again with the same options after a kill keeps the finished tests and runs
    the interrupted one again from its start."""
    import shutil

    from ..io import generator as geometry
    from ..presentation.progress import Progress
    from ..io.runner import ROOT, run_deck
    from .paper import RunState

    out.mkdir(parents=True, exist_ok=True)
    state = RunState.open(out, {"np": np_ranks, "sigma3": [float(x) for x in sigma3s], "count": count, "seed": seed,
                                "inertial": inertial, "strain_max": strain_max,
                                "deck_variables": dict(deck_vars or {})}, fresh, kind="biaxial study")
    spec = geometry.SampleSpec(count=count)
    sample = out / "sample"
    sample.mkdir(exist_ok=True)
    parts, rect = geometry.write_rectangle(spec, seed, sample / "biaxial.data")
    d_mean = float(parts.d_final.mean())
    print(f"sample: {count} disks in {rect.width:.4f} x {rect.height:.4f} m, mean diameter "
          f"{1e3 * d_mean:.2f} mm, seed {seed}")
    start = time.monotonic()
    tests = []
    for k, s3 in enumerate(sigma3s):
        rate = rate_for(inertial, d_mean, s3)
        folder = out / f"sigma3_{s3 / 1e3:g}kPa"

        def parse(values, s3=s3):
            phase, eps = values[1], values[2]
            if phase < 3:
                return 0.0, f"sigma3 {s3 / 1e3:g} kPa: {'growth' if phase == 1 else 'consolidation'}"
            return eps / strain_max, f"sigma3 {s3 / 1e3:g} kPa: shear, axial strain {100 * eps:.2f} %"

        wall = state.data.get("tests", {}).get(folder.name)
        if wall is not None and (folder / "biaxial.txt").exists():
            print(f"[{k + 1}/{len(sigma3s)}] sigma3 {s3 / 1e3:g} kPa: finished before (restart point), kept")
        else:
            if folder.exists():
                shutil.rmtree(folder)        # a test interrupted half-way: run again from its start
            progress = Progress(parse, label=f"[{k + 1}/{len(sigma3s)}] ")
            variables = {"out": folder, "libdir": ROOT / "decks" / "lib", "data": sample / "biaxial.data",
                         "growth": sample / "biaxial.growth", "wallfile": sample / "biaxial.walls",
                         "sigma3": s3, "rate": f"{rate:.6g}", "strain_max": strain_max, **(deck_vars or {})}
            res = run_deck(ROOT / DECK, folder, np=np_ranks, build=build, variables=variables, check=False,
                           timeout=7200, on_line=progress.feed)
            progress.close()
            if res.returncode != 0:
                print("\n".join(res.errors()) or res.output[-2000:], file=sys.stderr)
                return res.returncode
            for w in res.warnings():
                print(w, file=sys.stderr)
            wall = res.wall_time
            state.save(tests={**state.data.get("tests", {}), folder.name: wall})
        test = analyse(folder, s3, window)
        test.update(rate=rate, wall_time=wall,
                    inertial=inertial_number(rate, d_mean, test["peak"].s))
        tests.append(test)
        pk = test["peak"]
        print(f"  peak sigma1 {pk.sigma1 / 1e3:.2f} kPa at eps_a {100 * pk.eps_a:.2f} %, sigma3 "
              f"{pk.sigma3 / 1e3:.2f} kPa, phi_mob {pk.phi_mobilised:.2f} deg; {wall:.0f} s")
    elapsed = time.monotonic() - start

    fit = mohr_coulomb_fit([t["peak"].s for t in tests], [t["peak"].t for t in tests])
    fit_cs = mohr_coulomb_fit([t["critical"].s for t in tests], [t["critical"].t for t in tests])
    fig = figure(tests, fit, out / "biaxial.png", window)
    provenance = {
        "command": "python3 -m soilbag biaxial " + " ".join(argv),
        "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "machine": f"{platform.node()} ({platform.machine()}, {os.cpu_count()} cores)",
        "ranks": np_ranks, "seed": seed, "disks": count,
        "sample_W_m": rect.width, "sample_H_m": rect.height, "d_mean_m": d_mean,
        "d_range_m": [float(parts.d_final.min()), float(parts.d_final.max())],
        "porosity_target": spec.porosity, "strain_max": strain_max,
        "inertial_number_at_sigma3": inertial, "peak_window_strain": window,
        "deck": str(DECK), "deck_variables": deck_vars or {}, "git_commit": _git_commit(ROOT),
        "run_time_s": round(elapsed, 1)}
    strength = {
        "phi_deg": fit.phi_deg, "phi_se_deg": fit.phi_se_deg, "c_Pa": fit.c, "c_se_Pa": fit.c_se,
        "r2": fit.r2, "fit": "peak states, t = s sin(phi) + c cos(phi), least squares",
        "confining_stresses_Pa": list(sigma3s),
        "peak": [{"sigma3_Pa": t["peak"].sigma3, "sigma1_Pa": t["peak"].sigma1, "eps_a": t["peak"].eps_a}
                 for t in tests],
        "critical_state": {"phi_deg": fit_cs.phi_deg, "phi_se_deg": fit_cs.phi_se_deg, "c_Pa": fit_cs.c,
                           "c_se_Pa": fit_cs.c_se, "r2": fit_cs.r2},
        "provenance": provenance}
    results = {**strength, "fit_peak": asdict(fit), "fit_critical": asdict(fit_cs),
               "tests": [_summary(t) for t in tests]}
    (out / "results.json").write_text(json.dumps(results, indent=1) + "\n")
    strength_file.parent.mkdir(parents=True, exist_ok=True)
    strength_file.write_text(json.dumps(strength, indent=1) + "\n")
    print(f"phi_s = {fit.phi_deg:.2f} +- {fit.phi_se_deg:.2f} deg, c_s = {fit.c:.0f} +- {fit.c_se:.0f} Pa "
          f"(R^2 {fit.r2:.4f}); critical state phi = {fit_cs.phi_deg:.2f} deg, c = {fit_cs.c:.0f} Pa")
    state.save(finished=True)
    print(f"run time {elapsed:.0f} s\nfigure: {fig}\nresults: {out / 'results.json'}\nstrength: {strength_file}")
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    from ..io.options import (Parser, check_build, folder_to_write, fraction, nonnegative_int, positive_float,
                              positive_int)
    p = Parser(prog="python3 -m soilbag biaxial", description="Biaxial tests of the paper's soil at several "
               "confining stresses and the Mohr-Coulomb fit (phi_s, c_s).")
    p.add_argument("--np", type=positive_int, default=2, help="MPI ranks (default 2)")
    p.add_argument("--out", type=folder_to_write, default=Path("runs/biaxial"), help="run folder")
    p.add_argument("--sigma3", type=positive_float, nargs="+", default=list(DEFAULT_SIGMA3),
                   help="confining stresses, Pa (default 5e3 15e3 30e3 60e3)")
    p.add_argument("--count", type=positive_int, default=800, help="disks in the sample (default 800)")
    p.add_argument("--seed", type=nonnegative_int, default=1, help="sample seed (default 1)")
    p.add_argument("--inertial", type=positive_float, default=5e-4,
                   help="inertial number at sigma3 that sets each test's strain rate (default 5e-4)")
    p.add_argument("--strain", type=fraction, default=0.15, help="axial strain at the end (default 0.15)")
    p.add_argument("--window", type=positive_float, default=0.01,
                   help="axial-strain window of the running mean before the peak is taken (default 0.01)")
    p.add_argument("--set", nargs="+", default=[], metavar="NAME=VALUE",
                   help="other deck variables (decks/biaxial/in.biaxial header), e.g. every=500 tol=1e-4")
    p.add_argument("--build", default=None, help="build folder holding liggghts-soilbag")
    p.add_argument("--fresh", action="store_true",
                   help="start again: ignore the restart points of an interrupted study in --out")
    p.add_argument("--strength-file", type=Path, default=None,
                   help="where to write phi_s, c_s (default <out>/soil_strength.json; make biaxial: "
                        "postproc/soilbag/data/soil_strength.json)")
    a = p.parse_args(argv)
    if any("=" not in v or not v.split("=", 1)[0] for v in a.set):
        p.error(f"--set takes NAME=VALUE pairs, got {' '.join(a.set)}")
    if a.strength_file is not None and a.strength_file.is_dir():
        p.error(f"--strength-file {a.strength_file} is a folder, expected the JSON file to write")
    from ..io.decks import range_errors
    from ..io.runner import ROOT, DeckError, check_variables, variables_from_pairs
    deck = ROOT / "decks" / "biaxial" / "in.biaxial"
    try:
        given = variables_from_pairs([v.split("=", 1) for v in a.set], "--set")
        check_variables(deck, {"libdir": ROOT / "decks" / "lib", **given}, Path.cwd())
    except DeckError as e:
        p.error(str(e))
    errors = range_errors(deck, {"libdir": ROOT / "decks" / "lib", **given})
    if errors:
        p.error("; ".join(errors))
    check_build(p, a.build)
    out = a.out.resolve()
    return run_study(out, a.np, a.sigma3, a.count, a.seed, a.inertial, a.strain, a.window, a.build,
                     (a.strength_file or out / "soil_strength.json").resolve(), argv,
                     dict(v.split("=", 1) for v in a.set), a.fresh)


if __name__ == "__main__":
    from ..io.options import guarded
    sys.exit(guarded(main, prog="python3 -m soilbag biaxial"))

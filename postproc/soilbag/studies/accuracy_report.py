"""The accuracy study's page: docs/accuracy.md, docs/accuracy_pareto.png and
postproc/soilbag/data/accuracy.json (the default's errors, which the main job's
report quotes).  Reads the runs soilbag.studies.accuracy made (runs/study)."""
from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..analysis import accuracy as acc
from ..analysis import cyclic as an
from ..io.readers import read_dump, read_table
from ..io.runner import ROOT

DOCS = ROOT / "docs"
DATA = ROOT / "postproc" / "soilbag" / "data"
GOAL = 0.02                     # every listed output within 2 % of the reference
NOISE_RUNS = ("base", "base_np2", "base_p1")
NUMERICAL = ("noise", "dt", "rate", "servo")


INTRO = """
**Since 2026-12-17** the cyclic deck loads under equilibrium control by default (load increments and turning points held to a force ratio of 1e-4: [quasistatic.md](quasistatic.md), which also gives the errors of that default); every run of this page loads continuously (the study pins `eq_ratio 0 eq_stages 1`), so its numbers are those of the continuous loading.

How accurate is a cyclic run for the time it costs? The study sweeps the
numerical knobs of the test one at a time around the deck's defaults (the
*base*: time step 0.5 of the critical one, loading rate 2.4e4 N/s per metre,
local damping 0.3, servo gain 0.5) and compares every run with a *reference*
(a quarter of the critical time step and half the rate, the finest and slowest
run of the study), using the outputs a user reads.

Choices the issue left open:

* **Cost** is the CPU time of the run (one rank: equal to its wall time on an
  idle core; the 2-rank run counts both ranks). The study runs two runs at a
  time on the 2-core machine, next to other work, so wall times are noisier
  than CPU times; both are in the table.
* **Errors** are the largest over the three cycles of each output kind; the
  *largest error* of a run is the largest over all kinds. Errors below the
  noise floor (next section) cannot be told from zero.
* **Particle resolution** is not swept. The soil of the paper's bag is 479
  disks inside a ring of 180 bag disks; more, smaller disks is another granular
  material (the ratio of grain size to bag size changes the wrapped soil's
  behaviour) rather than a finer discretisation of the same one, so it has no
  converged limit to measure an error against. `python3 -m soilbag study run`
  without `--no-resolution` prepares and runs samples of 240 and 958 disks and
  other seeds of 479 for that comparison (sample-to-sample scatter); it was not
  run for this page.
* **Holds at the troughs**: two more runs (`hold_rate_*`) repeat the rate
  comparison with a 0.5 s hold at every trough (`-var hold_trough 0.5`), to
  see whether the residual strain's dependence on the rate is the sample still
  moving when the load turns.
* **Damping and servo gain** are swept although damping is also a model
  parameter (the paper's 0.3): their rows show how much the result depends on
  them, not an error to be removed.

"""


DEFAULT_TEXT = """**The decks' default.** `decks/soilbag_cyclic` keeps `dt_fraction 0.5` and
the rate 2.4e4 N/s per m. Between 0.33 and 0.65 of the critical time step
(`dt_0.25`, `dt_0.35`, `base`) every output's error is the same within its noise
floor: the time step is not what limits the accuracy. 0.5 lies inside that
range and keeps the stability margin of docs/stability.md (the estimate may
fall by 35 % as contacts form before the fix warns at 0.8; at 0.65 that margin
is 19 %); the main job's report quotes the larger error of the two measured
fractions around it. The rate is what matters: halving it costs twice the time
and moves the residual strain and the loop work by 20-30 % (more than their
noise floors), and the holds show why: the bag rebounds slowly at the trough,
so the residual strain read at the end of the unloading is not an equilibrium
value (0.18 at the default rate, 0.13 at half of it, 0.08-0.10 after a 0.5 s
hold at either rate). 0.5 s is not long enough either (the two rates still
differ by 20 % in residual strain): users who need residual strains or loop
areas should hold longer at the troughs (`-var hold_trough`) and check that the
hold's end no longer moves. The peak strain and the tension at the peaks are
within 2 % (peak strain) and within their noise floor (tension) at the default;
a rate twice as fast (`rate_48000`) keeps those two within 2 % at half the cost,
but moves the residual strain further, so the default stays.

**What a single run can tell.** The noise floor is the scatter between twin
runs that differ only by round-off (1 and 2 ranks, a time step changed by 1e-9):
about 2 % for the peak strain, 4 % for the tension at the peaks, 7 % for the
residual strain, 13 % for the loop work and 20-28 points for the Eq. 4
differences of the small domains. No time step or
rate removes it; averaging N independent runs (other seeds, or twins) divides
it by about sqrt(N)."""


@dataclass
class StudyRun:
    name: str
    group: str
    settings: dict
    np: int
    wall: float
    cpu: float
    steps: int
    returncode: int
    outputs: dict = field(default_factory=dict)
    indicators: dict = field(default_factory=dict)
    balance: list = field(default_factory=list)
    errors: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.returncode == 0 and bool(self.outputs)


def _energy_cycles(folder: Path, run: an.Run) -> tuple[dict, np.ndarray] | None:
    path = folder / "energy.txt"
    if not path.exists():
        return None
    e = read_table(path, one_row_per_step=True)
    steps = run["step[-]"]
    idx = np.clip(np.searchsorted(steps, e["step[-]"]), 0, len(steps) - 1)
    return e, run.cycle[idx]


def indicators(run: an.Run, energy: tuple | None, d_mean: float, rho: float) -> dict:
    """Quasi-static indicators over the cycles (rows with cycle > 0): the
    inertial number of the soil (median, 95th percentile, max), the force ratio
    and kinetic over strain energy (median, max)."""
    rows = run.cycle > 0
    rate = acc.strain_rate(run["t[s]"], run["gap[m]"])
    sxx, syy = run.domain_stress("mean")
    inertial = acc.inertial_number(rate, d_mean, rho, 0.5 * (sxx + syy))[rows]
    inertial = inertial[np.isfinite(inertial)]
    out = {"I_median": float(np.median(inertial)), "I_p95": float(np.percentile(inertial, 95)),
           "I_max": float(np.max(inertial))}
    if energy is not None:
        e, cyc = energy
        m = cyc > 0
        fr = acc.force_ratio(e)[m]
        ks = acc.kinetic_over_strain(e)[m]
        out.update({"force_ratio_median": float(np.nanmedian(fr)), "force_ratio_max": float(np.nanmax(fr)),
                    "ke_strain_median": float(np.nanmedian(ks)), "ke_strain_max": float(np.nanmax(ks))})
    return out


def load_runs(out: Path, plan_name: str = "plan.json") -> tuple[list[StudyRun], dict]:
    """The runs of a plan (plan.json: the accuracy part; the quasi-static part has its own)
    that have a run record, with their outputs, indicators and energy balance."""
    plan = json.loads((out / plan_name).read_text())
    samples = json.loads((out / "samples.json").read_text())
    sample = samples["count479_seed1"]
    mat_rho = 2650.0
    try:
        from ..io.decks import materials
        mat_rho = materials().get("rho_soil", mat_rho)
    except Exception:       # the deck library not readable: the paper's density
        pass
    atoms = read_dump(Path(sample["folder"]) / "prep_atoms.dump")[-1]
    d_mean = float(np.mean(2 * atoms["radius"][atoms["type"] == 2]))
    runs = []
    for spec in plan:
        folder = out / "runs" / spec["name"]
        rec_path = folder / "run.json"
        if not rec_path.exists():
            continue
        rec = json.loads(rec_path.read_text())
        r = StudyRun(spec["name"], spec["group"], spec["settings"], spec["np"], rec["wall_s"], rec["cpu_s"],
                     rec["steps"], rec["returncode"])
        if r.returncode == 0 and (folder / "cyclic.txt").exists():
            run = an.Run.load(folder)
            r.outputs = acc.outputs_from(an.cycles(run), an.tension_at_peaks(run), an.stresses_at_peaks(run))
            energy = _energy_cycles(folder, run)
            r.indicators = indicators(run, energy, d_mean, mat_rho)
            if energy is not None:
                r.balance = acc.energy_balance(*energy)
        runs.append(r)
    return runs, {"sample": sample, "d_mean": d_mean, "rho": mat_rho}


def _fmt_pct(x: float) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{100 * x:.2f}"


def _knob(r: StudyRun, dt_crit: float) -> str:
    s = r.settings
    return (f"{s['dt'] / dt_crit:.2f} ({s['dt']:.3g} s) | {s['rate']:g} | {s['alpha']:g} | {s['servo_alpha']:g} | {r.np}")


def figure(runs: list[StudyRun], ref: StudyRun, front: list[int], noise: float, default: StudyRun | None,
           path: Path, dt_crit: float) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12.5, 5.0))
    pts = [r for r in runs if r.ok and r is not ref and r.group in NUMERICAL]
    others = [r for r in runs if r.ok and r is not ref and r.group not in NUMERICAL]
    colors = {"noise": "0.45", "dt": "tab:blue", "rate": "tab:orange", "alpha": "tab:green", "servo": "tab:purple",
              "hold": "tab:brown"}
    for r in pts + others:
        e = acc.max_error(r.errors)
        ax.scatter(r.cpu / 60, 100 * e, color=colors.get(r.group, "k"), s=38, zorder=3,
                   marker="o" if r in pts else "x")
        ax.annotate(r.name, (r.cpu / 60, 100 * e), textcoords="offset points", xytext=(4, 4), fontsize=8)
    fr = [pts[i] for i in front]
    ax.plot([r.cpu / 60 for r in fr], [100 * acc.max_error(r.errors) for r in fr], "k--", lw=1,
            label="Pareto front")
    ax.axhline(100 * GOAL, color="tab:red", lw=1, label="goal: 2 %")
    ax.axhspan(0, 100 * noise, color="0.85", label="noise floor (round-off twins)")
    ax.axvline(ref.cpu / 60, color="0.3", lw=0.8, ls=":")
    ax.text(ref.cpu / 60, ax.get_ylim()[1] * 0.95, " reference", fontsize=8, va="top")
    if default is not None:
        ax.scatter(default.cpu / 60, 100 * acc.max_error(default.errors), s=160, facecolor="none",
                   edgecolor="tab:red", lw=1.5, zorder=4, label=f"recommended: {default.name}")
    for g, c in colors.items():
        ax.scatter([], [], color=c, label=g)
    ax.set_xscale("log")
    ax.set_xlabel("CPU time of the run [min] (1 rank; 2-rank runs: both ranks)")
    ax.set_ylabel("largest error of the listed outputs [%]")
    ax.set_title("Error against run time, 3-cycle test")
    ax.legend(fontsize=7.5, loc="lower right")
    # right: the error of each output kind along the time step and the rate
    for group, key, label, marker in (("dt", "dt", "time step / critical", "o"),
                                      ("rate", "rate", "loading rate / 2.4e4 N/s per m", "s")):
        base = next((r for r in runs if r.name == "base" and r.ok), None)
        sel = sorted([r for r in runs if r.group == group and r.ok] + ([base] if base else []),
                     key=lambda r: r.settings[key])
        xs = [r.settings[key] / (dt_crit if key == "dt" else 2.4e4) for r in sel]
        for kind, ls in (("eps_peak", "-"), ("T_peak", "--"), ("W", ":"), ("dyy", "-.")):
            ys = [100 * acc.by_kind(r.errors).get(kind, math.nan) for r in sel]
            bx.plot(xs, ys, ls=ls, marker=marker, color="tab:blue" if group == "dt" else "tab:orange",
                    label=f"{acc.LABELS[kind]} — {label}", ms=4)
    bx.axhline(100 * GOAL, color="tab:red", lw=1)
    bx.axhspan(0, 100 * noise, color="0.85")
    bx.set_xscale("log")
    bx.set_xlabel("knob value relative to its unit (time step: fraction of critical; rate: of 2.4e4 N/s per m)")
    bx.set_ylabel("error against the reference [%] (Eq. 4: points)")
    bx.set_title("Error of each output along the time step and the loading rate")
    bx.legend(fontsize=6.5, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def write(out: Path, build: Path | None = None, docs: Path = DOCS, data: Path = DATA) -> list[Path]:
    runs, info = load_runs(out)
    byname = {r.name: r for r in runs}
    ref = byname.get("ref")
    if ref is None or not ref.ok:
        raise SystemExit("accuracy report: the reference run (runs/study/runs/ref) is missing or failed")
    # the fractions are of the estimate fix timestep/critical makes in the test's scene (dashpots,
    # local damping, plates, every contact within the skin): the one the decks' dt_fraction means.
    # The study named its runs by the fraction of the sample's estimate without them (tool).
    dt_crit = info["sample"]["dt_crit"]
    info["dt_crit_tool"] = dt_crit
    for name in ("base", "ref"):
        screen = out / "runs" / name / "screen.txt"
        m = re.search(r"critical time step ([0-9.eE+-]+) s, set by ([^;]+);", screen.read_text(errors="replace")) \
            if screen.exists() else None
        if m:
            dt_crit, info["dt_crit_set_by"] = float(m.group(1)), m.group(2)
            break
    for r in runs:
        if r.ok:
            r.errors = acc.errors(r.outputs, ref.outputs)
    members = [byname[n].outputs for n in NOISE_RUNS if n in byname and byname[n].ok]
    nf = acc.noise_floor(members) if len(members) >= 2 else {}
    nf_kind = acc.by_kind(nf) if nf else {}
    noise = max(nf_kind.values()) if nf_kind else 0.0
    # the front and the recommendation among the numerical knobs (the damping is the paper's model
    # parameter, the hold a change of the load program: shown, not chosen from)
    pts = [r for r in runs if r.ok and r is not ref and r.group in NUMERICAL]
    front = acc.pareto_front([(r.cpu, acc.max_error(r.errors)) for r in pts])
    on_front = {pts[i].name for i in front}
    within = [r for r in pts if acc.max_error(r.errors) <= GOAL and r.np == 1]
    default = min(within, key=lambda r: r.cpu) if within else None
    # resolvable: every output within the goal or within its noise floor (no detectable error)
    def resolved(r):
        bk = acc.by_kind(r.errors)
        return all(e <= max(GOAL, nf_kind.get(k, 0.0)) for k, e in bk.items())
    resolvable = [r for r in pts if r.np == 1 and resolved(r)]
    cheapest_resolved = min(resolvable, key=lambda r: r.cpu) if resolvable else None
    base = byname.get("base")

    docs.mkdir(parents=True, exist_ok=True)
    fig = figure(runs, ref, front, noise, default, docs / "accuracy_pareto.png", dt_crit)

    kinds = list(acc.KINDS)
    L = ["# Error against run time of the cyclic soilbag test", "",
         "Made by `make study` (`python3 -m soilbag study run` then `report`, module "
         "`soilbag.studies.accuracy`, analysis `soilbag.analysis.accuracy`, this page `soilbag.studies.accuracy_report`). "
         "Every run is `decks/soilbag_cyclic` (the paper's program: preload 0.8 kN/m, three cycles "
         "0.8 → 24 → 0.8 kN/m, smooth plates) on the same prepared sample (479 soil disks, seed "
         f"{info['sample']['seed']}, fabric anisotropy {info['sample']['anisotropy']:+.1%}), at one MPI rank "
         "unless stated, with the energy outputs on (`-var energy 1`), two runs at a time on the "
         "2-core machine.", "",
         f"Critical time step of the test's scene (`fix timestep/critical` at the setup of the cyclic test: every "
         f"contact within the skin, plate and bond spring, the dashpots, the shared estimate of "
         f"`src_fix/core/timestep.h`): **{dt_crit:.3g} s**, {info.get('dt_crit_set_by', '')}. The decks' "
         f"`dt_fraction` is a fraction of it, and so is the table's time-step column. The run names "
         f"(`dt_0.25` ...) give fractions of the estimate the study made beforehand from the prepared sample's "
         f"dump without dashpots ({info['dt_crit_tool']:.3g} s; `soilbag-critical-timestep`): `base` is "
         f"{(byname['base'].settings['dt'] / dt_crit) if 'base' in byname else math.nan:.2f} of the scene's estimate, and `dt_0.8` ({0.8 * info['dt_crit_tool']:.3g} s) is above "
         f"it, so fix timestep/critical stopped it at the setup with its message (the stability half of the "
         f"issue, seen in the study).", "",
         "## Outputs and errors", "",
         "The outputs a user reads, per cycle c = 1, 2, 3: peak strain, residual strain, bag tension at "
         "the load peak, the work per cycle (loop area), and the differences of the measured domain "
         "stresses from Eq. 4 at the peak (σyy, σxx). Errors are relative to the reference value; for the "
         "Eq. 4 differences, which are already relative, the absolute difference (0.02 = 2 points). "
         "The table gives the largest error of each kind over the three cycles, in percent.", "",
         "![error against run time](accuracy_pareto.png)", "",
         "| run | dt / critical (s) | rate [N/s per m] | damping α | servo gain | ranks | steps | wall [s] | CPU [s] | "
         + " | ".join(acc.LABELS[k] for k in kinds) + " | largest | front |",
         "|" + "---|" * (9 + len(kinds) + 2)]
    for r in runs:
        if not r.ok:
            why = "failed"
            screen = out / "runs" / r.name / "screen.txt"
            if screen.exists() and "at or above the stable limit" in screen.read_text(errors="replace"):
                why = "stopped at the setup by fix timestep/critical: above the stable limit"
            L.append(f"| {r.name} | {_knob(r, dt_crit)} | — | {r.wall:.0f} | {r.cpu:.0f} | {why} (exit {r.returncode}) |")
            continue
        bk = acc.by_kind(r.errors) if r is not ref else {}
        cells = [_fmt_pct(bk.get(k)) if r is not ref else "ref" for k in kinds]
        largest = "ref" if r is ref else _fmt_pct(acc.max_error(r.errors))
        L.append(f"| {r.name} | {_knob(r, dt_crit)} | {r.steps} | {r.wall:.0f} | {r.cpu:.0f} | "
                 + " | ".join(cells) + f" | {largest} | {'yes' if r.name in on_front else ''} |")
    L += ["", "## Noise floor", "",
          "DEM of a dense packing is chaotic: two runs that differ by round-off (a time step changed by "
          "1e-9, or 2 ranks instead of 1) end in different, equally valid states. The rms difference of "
          f"two members of the ensemble {', '.join(n for n in NOISE_RUNS if n in byname)} (all at the base "
          "settings) is the floor below which an error cannot be resolved:", "",
          "| output | " + " | ".join(acc.LABELS[k] for k in kinds) + " |", "|---|" + "---|" * len(kinds),
          "| noise floor [%] | " + " | ".join(_fmt_pct(nf_kind.get(k)) for k in kinds) + " |", ""]
    # the reference's convergence
    conv = []
    for name, what in (("dt_0.25", "the reference's time step at twice its rate (the rate halved → reference)"),
                       ("rate_12000", "the reference's rate at the base time step (the step refined → reference)")):
        if name in byname and byname[name].ok:
            conv.append((name, what, acc.max_error(byname[name].errors), acc.by_kind(byname[name].errors)))
    L += ["## Is the reference converged?", "",
          "The reference halves the base rate and takes a quarter of the critical time step. The two runs "
          "that change one of these by a factor of two show how far a further halving would move it. Where "
          "their differences are at the noise floor, the reference is converged as far as a single run can "
          "show; where they are above it, the reference still depends on that knob and the errors of the sweep "
          "for that output are lower bounds:", "",
          "| run | what it measures | largest difference [%] | " + " | ".join(acc.LABELS[k] for k in kinds) + " |",
          "|---|---|---|" + "---|" * len(kinds)]
    for name, what, m, bk in conv:
        L.append(f"| {name} | {what} | {_fmt_pct(m)} | " + " | ".join(_fmt_pct(bk.get(k)) for k in kinds) + " |")
    L += ["", "## Quasi-static indicators", "",
          "Over the three cycles (rows with cycle > 0): the inertial number of the soil I = ε̇ d √(ρ/p) "
          f"(d = {1000 * info['d_mean']:.2f} mm mean soil diameter, ρ = {info['rho']:g} kg/m³, p the mean stress of the "
          "three domains, ε̇ from the plate gap; I < 1e-3 is the usual quasi-static bound), the force ratio "
          "(mean unbalanced force over mean contact force) and the kinetic over the strain energy.", "",
          "| run | I median | I 95 % | I max | force ratio median | force ratio max | E_kin/E_strain median | max |",
          "|---|---|---|---|---|---|---|---|"]
    for r in runs:
        if r.ok:
            i = r.indicators
            L.append(f"| {r.name} | {i['I_median']:.2e} | {i['I_p95']:.2e} | {i['I_max']:.2e} | "
                     f"{i.get('force_ratio_median', math.nan):.2e} | {i.get('force_ratio_max', math.nan):.2e} | "
                     f"{i.get('ke_strain_median', math.nan):.2e} | {i.get('ke_strain_max', math.nan):.2e} |")
    L += ["", "## Energy balance per cycle", "",
          "Plate work on the particles = change of kinetic energy + change of elastic energy (contacts, "
          "plates, bonds) + losses to local damping, contact dashpots and sliding (`fix energy/balance`, "
          "J per m of thickness). The imbalance is what the bookkeeping misses: the integration error of "
          "the time step.", "",
          "| run | cycle | plate work [J] | ΔE_kin [J] | ΔE_elastic [J] | damping [J] | dashpots [J] | sliding [J] | imbalance [J] | imbalance / work [%] |",
          "|---|---|---|---|---|---|---|---|---|---|"]
    for r in runs:
        if r.ok and r.balance and (r.group in ("reference", "dt") or r.name == "base"):
            for c in r.balance:
                L.append(f"| {r.name} | {c.cycle} | {c.work:.4g} | {c.d_kinetic:.3g} | {c.d_elastic:.4g} | "
                         f"{c.damping:.4g} | {c.viscous:.4g} | {c.friction:.4g} | {c.imbalance:.3g} | "
                         f"{100 * c.relative_imbalance:.3f} |")
    worst_imb = max((abs(c.relative_imbalance) for r in runs if r.ok for c in r.balance), default=math.nan)
    L += ["", f"Largest |imbalance| / work over every run and cycle: {100 * worst_imb:.3f} %.", ""]
    # the residual strain's dependence on the rate, with and without holds at the troughs
    pairs = [("without holds", "base", "rate_12000"), ("with 0.5 s holds at the troughs", "hold_rate_24000",
                                                       "hold_rate_12000")]
    rows = []
    for label, fast, slow in pairs:
        if fast in byname and slow in byname and byname[fast].ok and byname[slow].ok:
            a, b = byname[fast].outputs, byname[slow].outputs
            d = {k: acc.error(k, a[k], b[k]) for k in b if k in a}
            bk = acc.by_kind(d)
            rows.append(f"| {label} | {fast} against {slow} | " + " | ".join(_fmt_pct(bk.get(k)) for k in kinds) + " |")
    if rows:
        L += ["## The loading rate, with and without holds at the troughs", "",
              "Halving the rate from the base's 2.4e4 N/s per m: the difference of each output between the two "
              "rates at the base time step (relative to the slower run), in percent. The residual strain is read at "
              "the end of the unloading, where the soil's stress is lowest and its response slowest (the inertial "
              "number is largest there); with a hold at each trough it is read at the end of the hold.", "",
              "| program | runs | " + " | ".join(acc.LABELS[k] for k in kinds) + " |", "|---|---|" + "---|" * len(kinds)]
        L += rows + [""]
    L += ["## Recommended default", ""]
    if default is not None:
        bk = acc.by_kind(default.errors)
        ratio = default.cpu / ref.cpu
        L += [f"The cheapest 1-rank run with every listed output within {100 * GOAL:.0f} % of the reference is "
              f"**{default.name}**: time step {default.settings['dt'] / dt_crit:.2f} of the critical one, rate "
              f"{default.settings['rate']:g} N/s per m, damping {default.settings['alpha']:g}, servo gain "
              f"{default.settings['servo_alpha']:g}. Its CPU time is {ratio:.2f} of the reference's; its largest "
              f"error {_fmt_pct(acc.max_error(default.errors))} % ("
              + ", ".join(f"{acc.LABELS[k]} {_fmt_pct(bk.get(k))}" for k in kinds) + ").", ""]
    else:
        L += [f"No 1-rank run of the sweep has every output within {100 * GOAL:.0f} % of the reference.", ""]
    if cheapest_resolved is not None:
        bk = acc.by_kind(cheapest_resolved.errors)
        L += [f"The cheapest run of the time-step and rate sweeps whose every output is within "
              f"{100 * GOAL:.0f} % **or within its noise floor** (an error the round-off scatter of the "
              f"test hides) is **{cheapest_resolved.name}** (CPU time {cheapest_resolved.cpu / ref.cpu:.2f} of the "
              "reference's): " + ", ".join(f"{acc.LABELS[k]} {_fmt_pct(bk.get(k))} (floor "
                                           f"{_fmt_pct(nf_kind.get(k))})" for k in kinds) + ".", ""]
    # per output: the cheapest 1-rank numerical setting within the goal or its noise floor
    L += ["Per output, the cheapest 1-rank run of the numerical sweep (time step, rate, servo gain, the "
          "base's twins) whose error is within 2 % or within the noise floor:", "",
          "| output | cheapest run | its error [%] | noise floor [%] | CPU time / reference's |", "|---|---|---|---|---|"]
    for k in kinds:
        ok = [r for r in pts if r.np == 1 and acc.by_kind(r.errors).get(k, math.inf) <= max(GOAL, nf_kind.get(k, 0.0))]
        if ok:
            r = min(ok, key=lambda r: r.cpu)
            L.append(f"| {acc.LABELS[k]} | {r.name} | {_fmt_pct(acc.by_kind(r.errors)[k])} | "
                     f"{_fmt_pct(nf_kind.get(k))} | {r.cpu / ref.cpu:.2f} |")
        else:
            L.append(f"| {acc.LABELS[k]} | none | — | {_fmt_pct(nf_kind.get(k))} | — |")
    L += ["", DEFAULT_TEXT, ""]
    page = docs / "accuracy.md"
    page.write_text("\n".join(L[:2]) + "\n" + INTRO + "\n".join(L[2:]) + "\n")

    data.mkdir(parents=True, exist_ok=True)
    summary = {"source": "make study (soilbag.studies.accuracy, soilbag.studies.accuracy_report); docs/accuracy.md",
               "dt_crit": dt_crit, "goal": GOAL, "noise_floor": nf_kind,
               "reference": {"settings": ref.settings, "cpu_s": ref.cpu},
               "runs": {r.name: {"settings": r.settings, "np": r.np, "cpu_s": r.cpu, "wall_s": r.wall,
                                 "steps": r.steps, "errors_by_kind": acc.by_kind(r.errors) if r.errors else {},
                                 "max_error": acc.max_error(r.errors) if r.errors else None,
                                 "fraction": r.settings["dt"] / dt_crit}
                        for r in runs if r.ok and r is not ref},
               "recommended": default.name if default else None,
               "cheapest_within_goal_or_noise": cheapest_resolved.name if cheapest_resolved else None}
    if base is not None and base.ok:
        summary["base"] = "base"
    (data / "accuracy.json").write_text(json.dumps(summary, indent=1))
    return [page, fig, data / "accuracy.json"]

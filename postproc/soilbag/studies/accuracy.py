"""Error against run time of the paper's cyclic test (issue 7): the sweep and its runs.

    python3 -m soilbag study run      # prepares the samples, runs the sweep (resumable)
    python3 -m soilbag study report   # docs/accuracy.md, docs/accuracy_pareto.png,
                                      # postproc/soilbag/data/accuracy.json
    make study                        # both

Every run is decks/soilbag_cyclic (3 cycles, smooth plates, energy outputs on)
at one MPI rank, two runs at a time at most (the machine is shared); each run
folder gets run.json with its settings, steps, wall and CPU time.  The analysis
is in soilbag.analysis.accuracy (errors, noise floor, Pareto front, indicators, energy
balance); the page in soilbag.studies.accuracy_report.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import signal
import subprocess
import sys
import threading
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..io.decks import materials
from ..io.readers import read_dump
from ..io.runner import ROOT, command
from ..io.scene import load as load_scene

DECKS = ROOT / "decks"
OUT = ROOT / "runs" / "study"
TOOL = "soilbag-critical-timestep"

# The settings the sweep varies, at the defaults of decks/soilbag_cyclic: the time
# step half the critical one (dt_fraction 0.5; BASE["dt"] is replaced by that
# fraction of the sample's critical step), rate 2.4e4 N/s per m, local damping 0.3,
# servo gain 0.5.
BASE = {"dt": 2e-6, "rate": 2.4e4, "alpha": 0.3, "servo_alpha": 0.5}
BASE_FRACTION = 0.5
HOLD = 0.5          # s, the hold at the troughs of the hold group
# the run outputs every ~4 ms of simulated time whatever the time step (the
# deck's default interval at its default step); `every` must divide 10000
OUTPUT_INTERVAL = 4e-3
EVERY_CHOICES = (1000, 1250, 2000, 2500, 5000, 10000)
# the equilibrium control of decks/soilbag_cyclic (soilbag.studies.quasistatic varies them)
EQ_KEYS = ("eq_ratio", "eq_rate", "eq_stages", "eq_max", "eq_every")


def every_for(dt: float) -> int:
    return min(EVERY_CHOICES, key=lambda e: abs(math.log(e * dt / OUTPUT_INTERVAL)))


# --- critical time step of a sample (src_fix/core/timestep.h through the tool) ----------

def scene_records(ids, types, radius, x, y, y_floor: float, y_top: float, bag_ids: list[int],
                  mat: dict[str, float], reach: float = 1e-5) -> str:
    """The scene of a 2D sample for soilbag-critical-timestep: disks (bag type 1,
    soil type 2) with the paper's masses, every pair within `reach` of touching
    (the dump's coordinates have 6 digits, so contacts are found with a
    tolerance, which also counts contacts about to form), the bonds of the closed
    bag chain `bag_ids` (in chain order), the plates' contacts."""
    ids, types = np.asarray(ids, int), np.asarray(types, int)
    r, x, y = (np.asarray(a, float) for a in (radius, x, y))
    rho = np.where(types == 1, mat["rho_bag"], mat["rho_soil"])
    m = math.pi * r * r * rho
    inertia = 0.5 * m * r * r
    kn = {(1, 1): mat["kn_bb"], (1, 2): mat["kn_bs"], (2, 2): mat["kn_ss"]}
    kt = {(1, 1): 0.0, (1, 2): 0.0, (2, 2): mat["kt_ss"]}
    meff_rep = 0.5 * math.pi * 0.25 * mat["d_rep"] ** 2 * mat["rho_soil"]
    gn_ss = 2 * mat["beta_ss"] * math.sqrt(mat["kn_ss"] / meff_rep)   # as materials_paper.in
    lines = [f"particle {i} {mi:.17g} {ii:.17g}" for i, mi, ii in zip(ids, m, inertia)]
    dx = x[:, None] - x[None, :]
    dy = y[:, None] - y[None, :]
    dist = np.hypot(dx, dy)
    gap = dist - (r[:, None] + r[None, :])
    for a, b in zip(*np.nonzero(np.triu(gap < reach, 1))):
        key = tuple(sorted((types[a], types[b])))
        delta = max(-gap[a, b], 0.0)
        meff = m[a] * m[b] / (m[a] + m[b])
        beta = (meff * gn_ss / (2 * math.sqrt(mat["kn_ss"] * meff))) if key == (2, 2) else 0.0
        lines.append(f"contact {ids[a]} {ids[b]} {kn[key]:.9g} {kt[key]:.9g} {beta:.9g} "
                     f"{r[a] - 0.5 * delta:.9g} {r[b] - 0.5 * delta:.9g}")
    index = {int(i): k for k, i in enumerate(ids)}
    for a, b in zip(bag_ids, bag_ids[1:] + bag_ids[:1]):
        ia, ib = index[a], index[b]
        rbar = min(r[ia], r[ib])                       # fix bag/chain's bond radius (lambda 1), 1 m thick
        kbar_n_a = mat["pb_kn"] * 2 * rbar
        kbar_s_a = mat["pb_ks"] * 2 * rbar
        kbar_i = mat["pb_kn"] * 2.0 / 3.0 * rbar ** 3
        half = 0.5 * dist[ia, ib]
        lines.append(f"bond {a} {b} {kbar_n_a:.9g} {kbar_s_a:.9g} {kbar_i:.9g} {half:.9g} {half:.9g}")
    for k in range(len(ids)):
        for plane in (y_floor, y_top):
            d = abs(y[k] - plane)
            if d - r[k] < reach:
                knw = mat["kn_bw"] if types[k] == 1 else mat["kn_sw"]
                ktw = mat["kt_bw"] if types[k] == 1 else mat["kt_sw"]
                lines.append(f"wall {ids[k]} {knw:.9g} {ktw:.9g} 0 {min(d, r[k]):.9g}")
    return "\n".join(lines) + "\n"


def critical_timestep(records: str, build: Path) -> tuple[float, str]:
    """(dt_crit, what sets it) from the shared estimate."""
    res = subprocess.run([str(build / TOOL)], input=records, capture_output=True, text=True, check=True)
    words = res.stdout.split(maxsplit=2)
    return float(words[1]), words[2].strip()


def sample_timestep(atoms_dump: Path, build: Path, y_top: float | None = None) -> tuple[float, str]:
    """Critical time step of a sample from a dump with id type radius x y (the
    preparation's prep_atoms.dump or a snapshot), the geometry from the scene
    description of the dump's folder; plates at the prepared sample's positions
    unless `y_top` gives the top plate's."""
    scene = load_scene(Path(atoms_dump).parent)
    f = read_dump(atoms_dump)[-1].sorted_by("id")
    mat = materials()
    y_floor = scene.yc - 0.5 * scene.H - 0.5 * scene.d_bag
    top = (scene.yc + (scene.nbags - 1) * scene.pitch + 0.5 * scene.H + 0.5 * scene.d_bag) if y_top is None else y_top
    bag = [int(i) for i, t in zip(f["id"], f["type"]) if t == 1]
    return critical_timestep(scene_records(f["id"], f["type"], f["radius"], f["x"], f["y"], y_floor, top,
                                           bag, mat), build)


# --- the sweep ---------------------------------------------------------------------------

@dataclass
class Spec:
    """One run of the study: deck variables on top of BASE, ranks, sample."""
    name: str
    group: str                      # the knob it varies: reference, noise, dt, rate, alpha, servo, count
    settings: dict                  # dt, rate, alpha, servo_alpha (complete)
    np: int = 1
    sample: str = "count479_seed1"  # key into the prepared samples
    perturb: float = 0.0            # relative change of dt that makes a round-off twin

    def variables(self) -> dict:
        s = self.settings
        dt = s["dt"] * (1 + self.perturb)
        out = {"dt": repr(dt), "rate": s["rate"], "alpha": s["alpha"], "servo_alpha": s["servo_alpha"],
               "every": every_for(s["dt"]), "cycles": 3, "energy": 1, "snapshots": 0,
               "max_blocks": 20000}
        for key in ("hold_trough",) + EQ_KEYS:
            if s.get(key):
                out[key] = s[key]
        # the accuracy part's runs (and the quasi-static part's "today") load continuously,
        # without equilibrium control, whatever the deck's default
        if not (s.get("eq_ratio") or s.get("eq_rate")):
            out.update({"eq_ratio": 0, "eq_stages": 1})
        return out


def settings(**kw) -> dict:
    return {**BASE, **kw}


def plan(dt_crit: float, quick: bool = False) -> list[Spec]:
    """The sweep: one knob at a time around BASE (the cyclic deck's defaults), the
    reference, a round-off ensemble at BASE (noise floor).  Time steps as
    fractions of the sample's critical one (3 significant digits)."""
    def frac(f: float) -> float:
        return float(f"{f * dt_crit:.3g}")
    base = settings(dt=frac(BASE_FRACTION))
    if quick:
        q = {**base, "rate": 9.6e4}
        return [Spec("quick_a", "noise", q), Spec("quick_b", "noise", q, perturb=1e-9)]
    # reference: a fine step (0.25 of the critical) and half the rate; the runs that
    # show it converged are in the sweep: dt_0.25 (its step at twice its rate) and
    # rate_12000 (its rate at BASE's step, twice its own)
    ref = {**base, "dt": frac(0.25), "rate": BASE["rate"] / 2}
    specs = [Spec("ref", "reference", ref)]
    # noise floor: round-off twins of BASE (2 ranks; dt changed by 1e-9)
    specs += [Spec("base", "noise", base), Spec("base_np2", "noise", base, np=2),
              Spec("base_p1", "noise", base, perturb=1e-9)]
    # time step as a fraction of the critical one (BASE: 0.5)
    specs += [Spec(f"dt_{f:g}", "dt", {**base, "dt": frac(f)}) for f in (0.25, 0.35, 0.8)]
    # loading rate (BASE 2.4e4 N/s per m: one loading ramp in about 1 s)
    specs += [Spec(f"rate_{r:g}", "rate", {**base, "rate": r}) for r in (9.6e4, 4.8e4, 1.2e4)]
    # local damping (BASE 0.3, the paper's) and servo gain (BASE 0.5)
    specs += [Spec(f"alpha_{a:g}", "alpha", {**base, "alpha": a}) for a in (0.1, 0.7)]
    specs += [Spec(f"servo_{g:g}", "servo", {**base, "servo_alpha": g}) for g in (0.2, 1.0)]
    # the residual strain is read at the end of the unloading: is its rate dependence the
    # sample still moving when the load turns?  The same two rates with a 0.5 s hold at
    # every trough (the residual strain then read at the hold's end)
    specs += [Spec(f"hold_rate_{r:g}", "hold", {**base, "rate": r, "hold_trough": HOLD}) for r in (2.4e4, 1.2e4)]
    return specs


def resolution_plan(samples: dict[str, dict]) -> list[Spec]:
    """BASE on every prepared sample of the resolution set, the time step at the
    same fraction of each sample's critical one as BASE on the main sample."""
    frac = BASE_FRACTION
    out = []
    for key, s in samples.items():
        if key == "count479_seed1":
            continue
        out.append(Spec(f"res_{key}", "count", settings(dt=float(f"{frac * s['dt_crit']:.3g}")), sample=key))
    return out


# --- preparing the samples ----------------------------------------------------------------

RESOLUTION = [(479, 1), (479, 11), (479, 21), (240, 1), (240, 11), (958, 1), (958, 11)]


def prepare_samples(build: Path, resolution: bool, log) -> dict[str, dict]:
    """Prepared samples (soilbag.studies.paper.prepare: generation, preparation at one
    rank, the paper's fabric acceptance), each with its critical time step;
    cached in runs/study/samples.json."""
    from . import paper
    cache = OUT / "samples.json"
    samples = json.loads(cache.read_text()) if cache.exists() else {}
    wanted = RESOLUTION if resolution else RESOLUTION[:1]
    for count, seed in wanted:
        key = f"count{count}_seed{seed}"
        if key in samples and (Path(samples[key]["folder"]) / "soil_packed.restart").exists():
            continue
        log(f"preparing sample {key}")
        p = paper.prepare(OUT / "samples" / key, seed, 1, str(build), 5, {}, geometry_args=["--count", str(count)])
        dt, what = sample_timestep(p.folder / "prep_atoms.dump", build)
        samples[key] = {"folder": str(p.folder), "count": count, "seed": p.seed, "first_seed": seed,
                        "anisotropy": p.summary.anisotropy, "rejected": p.rejected, "dt_crit": dt,
                        "dt_crit_set_by": what, "d_min": p.summary.d_min, "d_max": p.summary.d_max}
        cache.parent.mkdir(parents=True, exist_ok=True)
        cache.write_text(json.dumps(samples, indent=1))
    return samples


# --- running ------------------------------------------------------------------------------

RUNNING: set[int] = set()   # process groups of the runs in progress


def stop_running(*_):
    """Stops the runs in progress (their process groups) and exits."""
    for pid in list(RUNNING):
        try:
            os.killpg(pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
    os._exit(1)


def run_one(spec: Spec, sample: dict, build: Path, log) -> dict:
    """Runs one spec (skipped when its run.json says it finished); returns run.json."""
    folder = OUT / "runs" / spec.name
    record_path = folder / "run.json"
    if record_path.exists():
        rec = json.loads(record_path.read_text())
        if rec.get("returncode") == 0 and rec.get("spec", {}).get("settings") == spec.settings:
            return rec
    folder.mkdir(parents=True, exist_ok=True)
    prep = Path(sample["folder"])
    variables = {"libdir": DECKS / "lib", "out": folder, "restart": prep / "soil_packed.restart",
                 "scenedir": prep, **spec.variables()}
    cmd = command(DECKS / "soilbag_cyclic" / "in.soilbag_cyclic", spec.np, variables, build)
    log(f"start {spec.name} ({spec.group}): {spec.variables()}")
    start = time.monotonic()
    with open(folder / "screen.txt", "w") as screen:
        proc = subprocess.Popen(cmd, cwd=folder, stdout=screen, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True)
        RUNNING.add(proc.pid)
        # wait4: the CPU time of the whole process tree (mpirun waits for its ranks)
        try:
            _, status, usage = os.wait4(proc.pid, 0)
        finally:
            RUNNING.discard(proc.pid)
        proc.returncode = os.waitstatus_to_exitcode(status)
    wall = time.monotonic() - start
    steps = 0
    table = folder / "cyclic.txt"
    if table.exists():
        rows = [l.split() for l in table.read_text().splitlines() if l and not l.startswith("#")]
        if len(rows) > 1:
            steps = int(float(rows[-1][1])) - int(float(rows[0][1]))
    rec = {"spec": asdict(spec), "variables": {k: str(v) for k, v in variables.items()}, "command": cmd and
           " ".join(str(c) for c in cmd), "returncode": proc.returncode, "wall_s": wall,
           "cpu_s": usage.ru_utime + usage.ru_stime, "steps": steps, "finished": time.strftime("%Y-%m-%d %H:%M:%S"),
           "machine": f"{platform.node()}, {os.cpu_count()} cores", "load_avg_end": os.getloadavg()}
    record_path.write_text(json.dumps(rec, indent=1))
    log(f"done  {spec.name}: exit {proc.returncode}, {steps} steps, wall {wall:.0f} s, CPU {rec['cpu_s']:.0f} s")
    return rec


def run_all(specs: list[Spec], samples: dict, build: Path, jobs: int, log) -> None:
    """Runs the specs, `jobs` at a time, longest first (a 2-rank run takes two slots)."""
    pending = sorted(specs, key=lambda s: -cost_estimate(s))
    lock = threading.Lock()
    free = [jobs]
    cond = threading.Condition(lock)
    threads = []

    def work(spec: Spec):
        try:
            run_one(spec, samples[spec.sample], build, log)
        finally:
            with cond:
                free[0] += min(spec.np, jobs)
                cond.notify_all()

    while pending:
        with cond:
            # the longest spec that fits the free slots (a 2-rank run waits for two)
            while not any(min(s.np, jobs) <= free[0] for s in pending):
                cond.wait()
            spec = next(s for s in pending if min(s.np, jobs) <= free[0])
            pending.remove(spec)
            free[0] -= min(spec.np, jobs)
        t = threading.Thread(target=work, args=(spec,))
        t.start()
        threads.append(t)
    for t in threads:
        t.join()


def cost_estimate(spec: Spec) -> float:
    """Steps of a spec's load program (3 cycles of 2 ramps of (F_max - F_min)/rate, and
    with equilibrium control about 0.2 s per hold: 2 stages holds per cycle), for ordering."""
    s = spec.settings
    holds = 6 * s.get("eq_stages", 1) * 0.2 if s.get("eq_ratio") or s.get("eq_rate") else 0.0
    return (6 * (24000 - 800) / s["rate"] + 0.2 + holds) / s["dt"] * spec.np


def main(argv: list[str] | None = None) -> int:
    from ..io.options import Parser, check_build, positive_int
    p = Parser(prog="python3 -m soilbag study", description=__doc__,
               formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("what", choices=["run", "report", "all"])
    p.add_argument("--build", default=str(ROOT / "build"))
    p.add_argument("--jobs", type=positive_int, default=2, help="runs at a time (default 2: the machine's cores)")
    p.add_argument("--quick", action="store_true", help="two short runs only (checks the machinery)")
    p.add_argument("--no-resolution", action="store_true", help="skip the particle-count runs")
    p.add_argument("--only", nargs="*", default=None, help="run only these spec names")
    p.add_argument("--part", choices=["accuracy", "quasistatic", "both"], default="accuracy",
                   help="accuracy: the sweep of time step, rate, damping and servo gain (docs/accuracy.md); "
                        "quasistatic: the equilibrium-controlled loading (docs/quasistatic.md); both")
    a = p.parse_args(argv)
    from . import quasistatic
    parts = ["accuracy", "quasistatic"] if a.part == "both" else [a.part]
    if a.quick and "quasistatic" in parts:
        p.error("--quick checks the accuracy part's machinery only; it cannot be given with --part quasistatic")
    if a.what in ("run", "all"):
        check_build(p, a.build)
    if a.only:
        # the names do not depend on the samples' time steps: the plan of any dt has them all
        known = [s.name for s in plan(1e-6, a.quick)] if "accuracy" in parts else []
        if "quasistatic" in parts:
            known += [s.name for s in quasistatic.plan(1e-6)]
        if "accuracy" in parts and not (a.quick or a.no_resolution):
            known += [f"res_count{n}_seed{k}" for n, k in RESOLUTION if (n, k) != (479, 1)]
        unknown = [n for n in a.only if n not in known]
        if unknown:
            p.error(f"--only {' '.join(unknown)}: no such run in the plan (its runs: {', '.join(known)})")
    build = Path(a.build).resolve()
    OUT.mkdir(parents=True, exist_ok=True)
    logfile = open(OUT / "study.log", "a")

    def log(msg: str):
        line = f"{time.strftime('%H:%M:%S')} {msg}"
        print(line, flush=True)
        logfile.write(line + "\n")
        logfile.flush()

    if a.what in ("run", "all"):
        signal.signal(signal.SIGTERM, stop_running)
        signal.signal(signal.SIGINT, stop_running)
        resolution = "accuracy" in parts and not (a.quick or a.no_resolution)
        samples = prepare_samples(build, resolution, log)
        dt_crit = samples["count479_seed1"]["dt_crit"]
        specs = []
        if "accuracy" in parts:
            specs = plan(dt_crit, a.quick)
            if resolution:
                specs += resolution_plan(samples)
            (OUT / "plan.json").write_text(json.dumps([asdict(s) for s in specs], indent=1))
        if "quasistatic" in parts:
            qs_specs = quasistatic.plan(dt_crit)
            (OUT / quasistatic.PLAN).write_text(json.dumps([asdict(s) for s in qs_specs], indent=1))
            specs += qs_specs
        if a.only:
            specs = [s for s in specs if s.name in a.only]
        run_all(specs, samples, build, a.jobs, log)
    if a.what in ("report", "all"):
        if "accuracy" in parts:
            from .accuracy_report import write
            for path in write(OUT, build):
                log(f"wrote {path}")
        if "quasistatic" in parts:
            for path in quasistatic.write(OUT, build):
                log(f"wrote {path}")
    return 0


if __name__ == "__main__":
    from ..io.options import guarded
    sys.exit(guarded(main, prog="python3 -m soilbag study"))

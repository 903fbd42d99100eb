"""Stiff and extreme cases of the soilbag test (issue 7, stability).

Each case is the package's two decks with changed variables: the sample
preparation (decks/sample_prep) and the cyclic test (decks/soilbag_cyclic), both
with the time step chosen by fix timestep/critical (dt_fraction of the critical
time step of every spring) and the leak check of fix bag/chain.  For each case it
measures whether the run stays stable (no lost particle: the engine stops on one;
no dangerous neighbour build; kinetic energy bounded by the plate work; no soil
particle outside the bag and no bond beyond the leak limit) and then checks that
a fixed time step beyond the limit stops at once with the fix's message.

Sizes: ``small`` (a 0.12 m x 0.05 m bag of 58 disks with 30 soil disks, a short
preparation and one fast cycle), ``quick`` (the same at six times the rate: the
test suite) or ``full`` (the paper's bag and sample, one cycle at the paper's
rate: the study).

    python3 -m soilbag stability --size small --np 2 --out runs/stability

A study that was stopped (Ctrl-C, a kill) continues when run again with the same
options: each finished case and each finished preparation is a restart point
(<out>/<size>/run_state.json); only the case it was in runs again, from its start
(--fresh: start again).
"""
from __future__ import annotations

import argparse
import math
import os
import re
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..analysis.cyclic import read_leak_events
from ..io.readers import read_dump, read_table
from ..io.runner import ROOT, run_deck

DECKS = ROOT / "decks"

# contact stiffnesses of decks/lib/materials_paper.in and plates_paper.in, x10
STIFF_CONTACTS = {"kn_ss": 5e9, "kt_ss": 5e8, "kn_bs": 9.9e7, "kn_bb": 5e7, "kn_bw": 9.9e7, "kn_sw": 5e9,
                  "kt_sw": 5e8}


@dataclass
class Case:
    name: str
    what: str
    geometry: dict = field(default_factory=dict)   # soilbag.io.generator options
    prep: dict = field(default_factory=dict)       # sample_prep variables (materials too)
    test: dict = field(default_factory=dict)       # soilbag_cyclic variables
    load_scale: float = 1.0                        # on preload, fmin, fmax
    shares_prep: bool = False                      # uses the baseline's prepared sample


CASES = [
    Case("baseline", "paper parameters (tension-only bag)"),
    Case("bond_x100", "bond stiffness x100", prep={"pb_kn": 1e10, "pb_ks": 1e9}),
    Case("bond_x1000", "bond stiffness x1000", prep={"pb_kn": 1e11, "pb_ks": 1e10}),
    Case("contact_x10", "every contact stiffness x10", prep=dict(STIFF_CONTACTS)),
    Case("load_x10", "ten times the peak load", load_scale=10.0, shares_prep=True),
    Case("load_zero", "near-zero load program (1/100 of the paper's: 20 Pa preload, 600 Pa peak)", load_scale=0.01,
         shares_prep=True),
    Case("bag_compression", "bag bonds also in compression (tension_only no)", test={"bag_tension_only": "no"},
         shares_prep=True),
    Case("size_ratio_10", "soil size ratio 1:10", geometry={"d-min": 0.0016, "d-max": 0.016}),
    # at dt_fraction 0.5 the ejected particles travel more than half the skin in a step (4 dangerous
    # neighbour builds in the small sample): the critical time step bounds oscillation, not travel
    Case("overlap_start", "heavily overlapping start: the soil jumps from half to full size at once "
         "(dt_fraction 0.25)", prep={"stages_rigid": 1, "f_rigid": 1.0, "stages": 1, "dt_fraction": 0.25}),
]
BY_NAME = {c.name: c for c in CASES}

SIZES = {
    # bag, soil count, preparation and cyclic settings
    "small": {"geometry": {"B": 0.12, "H": 0.05, "count": 30},
              "prep": {"stage_steps": 2000, "tol": 1e-3, "relax_max": 3},
              "test": {"preload": 240, "fmin": 240, "fmax": 7200, "cycles": 1, "rate": 4.8e4, "snapshots": 1}},
    # the test suite's short program: the small sample, one cycle at six times the rate, loaded
    # continuously (the deck's 4 load increments held to equilibrium would be shorter than the
    # ramps' smoothing at this rate; the cases test the time step and the stiffness, not the holds)
    "quick": {"geometry": {"B": 0.12, "H": 0.05, "count": 30},
              "prep": {"stage_steps": 2000, "tol": 1e-3, "relax_max": 3},
              "test": {"preload": 240, "fmin": 240, "fmax": 7200, "cycles": 1, "rate": 2.88e5, "snapshots": 1,
                       "eq_ratio": 0, "eq_stages": 1}},
    "full": {"geometry": {}, "prep": {}, "test": {"preload": 800, "fmin": 800, "fmax": 24000, "cycles": 1,
                                                  "snapshots": 1}},
}

REPORT = re.compile(r"critical time step ([0-9.eE+-]+) s, set by (.*?); damping factor ([0-9.eE+-]+); "
                    r"(\d+) pair contacts, (\d+) wall contacts and (\d+) bonds .*?; time step ([0-9.eE+-]+) s")


@dataclass
class Outcome:
    case: str
    np: int
    ok: bool = False
    dt: float = math.nan               # time step of the cyclic test
    dt_crit: float = math.nan          # its critical time step at the setup
    fraction: float = 0.5              # dt_fraction of the case
    set_by: str = ""
    steps: int = 0                     # steps of preparation + test
    max_overlap: float = math.nan      # largest contact overlap / smaller diameter at the snapshots
    ke_max: float = math.nan           # largest kinetic energy of the test [J/m]
    work: float = math.nan             # largest magnitude of the plate work so far [J/m]
    dangerous: int = 0
    outside: int = 0                   # reports of soil particles outside the bag
    stretched: int = 0                 # reports of bonds beyond the leak limit (gap > smallest soil diameter)
    beyond_stops: bool = False         # a fixed dt of 1.5 dt_crit stopped with the message
    beyond_message: str = ""
    wall: float = 0.0
    error: str = ""

    def row(self) -> str:
        return (f"| {self.case} | {self.np} | {'yes' if self.ok else 'NO'} | {self.dt:.3g} | {self.dt_crit:.3g} | "
                f"{self.set_by} | {self.steps} | {100 * self.max_overlap:.3g} % | {self.ke_max:.3g} | "
                f"{self.work:.3g} | {self.dangerous} | {self.outside} | {self.stretched} | {'yes' if self.beyond_stops else 'NO'} | "
                f"{self.wall:.0f} |")


HEADER = ("| case | ranks | stable | dt [s] | dt_crit [s] | set by | steps | max overlap | max E_kin [J/m] | "
          "max abs plate work [J/m] | dangerous builds | soil outside | bonds over leak limit | 1.5 dt_crit stops | wall [s] |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")


def _vars(base: dict, extra: dict) -> dict:
    out = dict(base)
    out.update(extra)
    return out


def prepare(case: Case, size: str, folder: Path, ranks: int, build=None, log=print) -> tuple[Path, str]:
    """Generates the sample and runs the preparation; returns (folder, screen output)."""
    import subprocess
    folder.mkdir(parents=True, exist_ok=True)
    geo = _vars(SIZES[size]["geometry"], case.geometry)
    args = [sys.executable, "-m", "soilbag", "generate", "--out", str(folder / "bag.data")]
    for k, v in geo.items():
        args += [f"--{k}", str(v)]
    env = dict(os.environ, PYTHONPATH=str(ROOT / "postproc"))
    subprocess.run(args, check=True, capture_output=True, cwd=ROOT, env=env)
    variables = _vars(SIZES[size]["prep"], case.prep) | {"out": folder, "libdir": DECKS / "lib"}
    res = run_deck(DECKS / "sample_prep" / "in.sample_prep", folder, np=ranks, variables=variables, build=build,
                   check=True, timeout=7200)
    log(f"  {case.name}: prepared in {res.wall_time:.0f} s")
    return folder, res.output


def test_variables(case: Case, size: str, folder: Path) -> dict:
    t = dict(SIZES[size]["test"])
    for k in ("preload", "fmin", "fmax") + (("rate",) if "rate" in t else ()):
        t[k] = t[k] * case.load_scale  # the rate too: the same cycle time
    t.update(case.prep)   # materials of the preparation hold in the test too
    for k in ("stages_rigid", "f_rigid", "stages"):
        t.pop(k, None)
    t.update(case.test)
    t.update({"out": folder, "libdir": DECKS / "lib"})
    return t


def max_overlap(folder: Path) -> float:
    """Largest overlap over the smaller diameter of each contact, in the snapshot atom dumps."""
    worst = 0.0
    for f in sorted(folder.glob("snap_*_atoms.dump")):
        fr = read_dump(f)[-1]
        x, y, r = (np.asarray(fr.columns[k]) for k in ("x", "y", "radius"))
        for i in range(len(x)):
            d = np.hypot(x[i + 1:] - x[i], y[i + 1:] - y[i])
            ov = (r[i] + r[i + 1:] - d) / (2 * np.minimum(r[i], r[i + 1:]))
            if len(ov):
                worst = max(worst, float(ov.max()))
    return worst


def dangerous_builds(text: str) -> int:
    return sum(int(m) for m in re.findall(r"Dangerous builds = (\d+)", text))


def run_case(case: Case, size: str, out: Path, ranks: int = 2, build=None, prep_cache: dict | None = None,
             log=print) -> Outcome:
    """Prepares (or reuses the baseline's sample), runs the cyclic test, then
    the same test with a fixed time step of 1.5 times the critical one."""
    o = Outcome(case.name, ranks)
    start = time.monotonic()
    base = out / case.name
    try:
        key = "baseline" if case.shares_prep else case.name
        if prep_cache is not None and key in prep_cache:
            prep_dir, prep_text = prep_cache[key]
        else:
            prep_dir, prep_text = prepare(BY_NAME[key], size, out / key / "prep", ranks, build, log)
            if prep_cache is not None:
                prep_cache[key] = (prep_dir, prep_text)
        test_dir = base / "test"
        variables = test_variables(case, size, test_dir)
        variables.update({"scenedir": prep_dir})
        res = run_deck(DECKS / "soilbag_cyclic" / "in.soilbag_cyclic", test_dir, np=ranks, variables=variables,
                       build=build, check=True, timeout=7200)
        text = prep_text + res.output
        m = REPORT.findall(res.output)
        o.dt_crit, o.set_by, o.dt = float(m[0][0]), m[0][1].split(",")[0], float(m[0][6])
        tab = read_table(test_dir / "cyclic.txt", one_row_per_step=True)
        y, f = tab["y_top[m]"], tab["F_top[N/m]"]
        # plate work into the sample so far (negative: stored energy of the preparation given back)
        o.work = float(np.abs(np.cumsum(0.5 * (f[1:] + f[:-1]) * -(y[1:] - y[:-1]))).max())
        o.ke_max = float(tab["E_kin[J/m]"].max())
        steps_prep = int(re.findall(r"PREPARED .* step (\d+)", prep_text)[-1])
        o.steps = steps_prep + int(tab["step[-]"][-1] - tab["step[-]"][0])
        o.max_overlap = max_overlap(test_dir)
        o.dangerous = dangerous_builds(text)
        # fix bag/chain's leak events of the preparation and the test (leak_file: one record per particle or bond)
        events = read_leak_events(prep_dir / "prep_leaks.txt") + read_leak_events(test_dir / "leaks.txt")
        o.outside = sum(1 for e in events if e["kind"] == 1)
        o.stretched = sum(1 for e in events if e["kind"] == 2)
        o.fraction = float(variables.get("dt_fraction", 0.5))
        o.ok = o.dangerous == 0 and o.outside == 0 and o.ke_max <= o.work and "DONE" in res.output
        # beyond the limit: a fixed time step of 1.5 dt_crit must stop at the setup with the message
        beyond = run_deck(DECKS / "soilbag_cyclic" / "in.soilbag_cyclic", base / "beyond", np=ranks,
                          variables=variables | {"out": base / "beyond", "dt": 1.5 * o.dt_crit}, build=build,
                          check=False, timeout=600)
        errs = beyond.errors()
        o.beyond_message = errs[0] if errs else beyond.output[-500:]
        o.beyond_stops = beyond.returncode != 0 and bool(errs) and "at or above the stable limit" in errs[0]
    except Exception as e:  # a failed case is an outcome to report, not a crash of the study
        o.error = str(e)[-1500:]
    o.wall = time.monotonic() - start
    return o


PREP_ONLY = ("stages_rigid", "f_rigid", "stages", "stage_steps", "tol", "relax_max")


def threshold(case: Case, size: str, prep_dir: Path, out: Path, ranks: int = 2, steps: int = 20000, build=None,
              bisections: int = 5, log=print) -> dict:
    """Observed blow-up threshold of a prepared sample (decks/extreme/in.threshold):
    bisection on a fixed time step between the estimate and 4 times it.  Stable:
    the run ends without an engine error and its kinetic energy stays below 100
    times that of the run at half the estimate."""
    base = {k: v for k, v in SIZES[size]["test"].items() if k in ("preload", "fmax", "rate")}
    base.update({k: v for k, v in case.prep.items() if k not in PREP_ONLY})
    base.update({"libdir": DECKS / "lib", "scenedir": prep_dir, "steps": steps})
    deck = DECKS / "extreme" / "in.threshold"

    def go(dt, tag):
        folder = out / f"dt_{tag}"
        res = run_deck(deck, folder, np=ranks, variables=base | {"out": folder, "dt": dt}, build=build, check=False,
                       timeout=3600)
        try:
            ke = float(np.max(read_table(folder / "threshold.txt", one_row_per_step=True)["E_kin[J]"]))
        except (OSError, ValueError):  # stopped before its first output
            ke = math.inf
        return res, ke

    res, _ = go(1e-9, "probe")
    est = float(REPORT.findall(res.output)[0][0]) if REPORT.findall(res.output) else math.nan
    _, ke_ref = go(0.5 * est, "ref")

    def stable(dt):
        r, ke = go(dt, f"{dt:.4g}")
        ok = r.returncode == 0 and ke < 100 * ke_ref
        log(f"    dt {dt:.4g} s ({dt / est:.2f} of the estimate): {'stable' if ok else 'blows up'}"
            f"{'' if r.returncode == 0 else ': ' + (r.errors() or ['?'])[0][:160]}")
        return ok

    lo, hi = est, 4 * est
    est_stable = stable(lo)
    while stable(hi) and hi < 64 * est:
        lo, hi = hi, 2 * hi
    for _ in range(bisections):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return {"case": case.name, "estimate": est, "estimate_stable": est_stable, "stable": lo, "unstable": hi,
            "ratio": est / hi}


def _prep_record(text: str) -> str:
    """The lines of a preparation's output that run_case reads (its last PREPARED line, the
    dangerous neighbour builds): what a restart point keeps of a finished preparation."""
    return "\n".join(line for line in text.splitlines() if "PREPARED" in line or "Dangerous builds" in line)


def run_cases(names: list[str], size: str, out: Path, ranks: int, build=None, fresh: bool = False,
              log=print) -> list[Outcome]:
    """The cases one after the other.  Each finished case (and each finished preparation)
    is a restart point (<out>/run_state.json, soilbag.studies.paper.RunState, as the
    biaxial study's): the study run again with the same options after a kill keeps the
    finished cases and preparations and runs the interrupted case again from its start
    (its folder emptied).  A case that ended with an error is an outcome, kept too."""
    import shutil
    from dataclasses import asdict

    from .paper import RunState

    out.mkdir(parents=True, exist_ok=True)
    state = RunState.open(out, {"size": size, "np": ranks, "cases": list(names)}, fresh, kind="stability study")
    done = state.data.get("cases", {})
    # finished preparations (a case that shares the baseline's sample needs it, whether
    # the baseline case itself finished or not)
    cache = {k: (Path(v["folder"]), v["output"]) for k, v in state.data.get("preps", {}).items()
             if (Path(v["folder"]) / "soil_packed.restart").exists()}

    class Cache(dict):
        def __setitem__(self, key, value):
            super().__setitem__(key, value)
            state.save(preps={**state.data.get("preps", {}),
                              key: {"folder": str(value[0]), "output": _prep_record(value[1])}})

    cache = Cache(cache)
    rows = []
    for name in names:
        if name in done:
            o = Outcome(**done[name])
            log(f"{name}: finished before (restart point), kept")
        else:
            folder = out / name
            keep = folder / "prep" if name in cache else None
            if folder.exists():        # interrupted half-way: again from its start (a finished preparation kept)
                for child in folder.iterdir():
                    if child != keep:
                        shutil.rmtree(child) if child.is_dir() else child.unlink()
            o = run_case(BY_NAME[name], size, out, ranks, build, cache, log)
            state.save(cases={**state.data.get("cases", {}), name: asdict(o)})
        if not rows:
            log(HEADER.splitlines()[0])
        log(o.row() + (f"  ERROR: {o.error}" if o.error else ""))
        rows.append(o)
    state.save(finished=True)
    return rows


def main(argv=None) -> int:
    from ..io.options import Parser, check_build, folder_to_write, positive_int
    p = Parser(prog="python3 -m soilbag stability", description=__doc__,
               formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--size", choices=sorted(SIZES), default="small")
    p.add_argument("--np", type=positive_int, default=2)
    p.add_argument("--cases", nargs="*", default=[c.name for c in CASES], choices=[c.name for c in CASES])
    p.add_argument("--out", type=folder_to_write, default=str(ROOT / "runs" / "stability"))
    p.add_argument("--build", default=None)
    p.add_argument("--threshold", action="store_true",
                   help="measure the observed blow-up threshold of each case's prepared sample instead")
    p.add_argument("--fresh", action="store_true",
                   help="start again: ignore the restart points of an interrupted study in --out")
    a = p.parse_args(argv)
    check_build(p, a.build)
    out = Path(a.out).resolve() / a.size
    if a.threshold:
        lines = ["| case | estimate [s] | stable at the estimate | largest stable dt [s] | smallest unstable dt [s] | "
                 "estimate / unstable |", "|---|---|---|---|---|---|"]
        for name in a.cases:
            case = BY_NAME[name]
            key = "baseline" if case.shares_prep else name
            prep_dir = out / key / "prep"
            if not (prep_dir / "soil_packed.restart").exists():
                prepare(BY_NAME[key], a.size, prep_dir, a.np, a.build)
            t = threshold(case, a.size, prep_dir, out / name / "threshold", a.np, build=a.build)
            lines.append(f"| {name} | {t['estimate']:.3g} | {'yes' if t['estimate_stable'] else 'NO'} | "
                         f"{t['stable']:.3g} | {t['unstable']:.3g} | {t['ratio']:.2f} |")
            print(lines[-1], flush=True)
        (out / "threshold.md").write_text("\n".join(lines) + "\n")
        return 0
    rows = run_cases(a.cases, a.size, out, a.np, a.build, a.fresh)
    summary = out / "summary.md"
    summary.write_text(f"# Stability cases ({a.size}, {a.np} ranks)\n\n{HEADER}\n" +
                       "\n".join(o.row() for o in rows) + "\n\n" +
                       "\n".join(f"* {o.case}: {o.beyond_message}" for o in rows) + "\n")
    print(f"summary: {summary}")
    return 0 if all(o.ok and o.beyond_stops for o in rows) else 1


if __name__ == "__main__":
    from ..io.options import guarded
    sys.exit(guarded(main, prog="python3 -m soilbag stability"))

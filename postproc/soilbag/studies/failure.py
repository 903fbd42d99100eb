"""The strength study: soilbags compressed to failure against the paper's strength
formula (issue 18, docs/failure.md)::

    python3 -m soilbag failure --out runs/failure            (make failure)

For every bag aspect ratio B/H and generator seed it generates and prepares a
sample (decks/sample_prep), compresses it to failure (decks/soilbag_failure) for
every fabric strength T_f, and sets the DEM peak beside the three predictions of
soilbag.analysis.failure, with the scatter over the seeds (mean, standard
deviation, 95 % interval of the mean, Student's t).  A stiffer, realistic fabric
(its own preparation: the bag's stiffness shapes the packing) and a slower strain
rate (the rate check) are extra cases.  Each finished run is a restart point
(<out>/run_state.json): the study run again after a kill keeps them.  Independent
runs go side by side (--jobs, one rank each by default: the bags are small).
"""
from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import platform
import shutil
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..analysis.failure import FailureRun, stress_strain_figure, torn_bag_figure
from ..analysis.statistics import stats

PREP = {"stages_rigid": 3, "stages": 3, "stage_steps": 2000, "tol": 1e-4, "relax_max": 150}
REF_COUNT, REF_B, REF_H = 100, 0.2, 0.06     # the suite's reduced bag: 100 soil disks in B 0.2 x H 0.06


def soil_count(B: float, H: float) -> int:
    """Soil disks of a bag B x H at the reduced bag's filling (count scales with the inner area S0)."""
    def s0(b, h):
        return math.pi * (0.5 * h) ** 2 + h * (b - h)
    return int(round(REF_COUNT * s0(B, H) / s0(REF_B, REF_H)))


@dataclass(frozen=True)
class Case:
    """One failure test: a sample (aspect, seed, fabric stiffness) and a fabric strength and rate."""
    aspect: float
    seed: int
    T_f: float
    pb_kn: float
    erate: float
    group: str                   # "soft" (the paper's fabric), "stiff", "rate"
    sigma3: float = 0.0          # confining stress on the bag's sides, Pa

    @property
    def sample(self) -> str:
        return f"sample_a{self.aspect:g}_s{self.seed}_k{self.pb_kn:g}"

    @property
    def name(self) -> str:
        return (f"fail_a{self.aspect:g}_s{self.seed}_k{self.pb_kn:g}_T{self.T_f:g}_e{self.erate:g}"
                + (f"_c{self.sigma3:g}" if self.sigma3 > 0 else ""))


def cases(aspects, seeds, strengths, erate, stiff_kn, stiff_T, rate_check, sigma3=0.0) -> list[Case]:
    soft = "soft" if sigma3 == 0 else "confined"
    out = [Case(a, s, t, 1e8, erate, soft, sigma3) for a in aspects for s in seeds for t in strengths]
    if stiff_kn > 0:
        out += [Case(a, s, stiff_T, stiff_kn, erate, "stiff", sigma3) for a in aspects for s in seeds]
    if rate_check > 0:
        mid_a, mid_t = aspects[len(aspects) // 2], strengths[len(strengths) // 2]
        out += [Case(mid_a, s, mid_t, 1e8, rate_check, "rate", sigma3) for s in seeds]
    return out


def run_study(out: Path, a, argv: list[str]) -> int:
    from ..io.generator import main as generate
    from ..io.runner import ROOT, run_deck
    from ..model.calibration import load_strength
    from .paper import RunState

    out.mkdir(parents=True, exist_ok=True)
    todo = cases(a.aspect, a.seeds, a.strengths, a.erate, a.stiff_kn, a.stiff_T, a.rate_check, a.sigma3)
    options = {"H": a.H, "aspect": a.aspect, "seeds": a.seeds, "strengths": a.strengths, "erate": a.erate,
               "stiff_kn": a.stiff_kn, "stiff_T": a.stiff_T, "rate_check": a.rate_check, "np": a.np}
    if a.sigma3 > 0:
        options["sigma3"] = a.sigma3
    state = RunState.open(out, options, a.fresh, kind="failure study", reuse_finished=True)
    lib = ROOT / "decks" / "lib"
    start = time.monotonic()
    lock = threading.Lock()    # the restart points are saved from the worker threads

    def prepare(sample: str, aspect: float, seed: int, pb_kn: float) -> None:
        folder = out / sample
        if state.data.get("samples", {}).get(sample) and (folder / "soil_packed.restart").exists():
            return
        if folder.exists():
            shutil.rmtree(folder)
        B = aspect * a.H
        generate(["--out", str(folder / "bag.data"), "--B", f"{B:.6g}", "--H", f"{a.H:g}",
                  "--count", str(soil_count(B, a.H)), "--seed", str(seed)])
        res = run_deck(ROOT / "decks/sample_prep/in.sample_prep", folder, np=a.np, build=a.build, check=False,
                       timeout=3600, variables={"libdir": lib, "out": folder, "pb_kn": pb_kn, **PREP})
        if res.returncode != 0:
            raise RuntimeError(f"{sample}: preparation failed: " + "; ".join(res.errors()[:3]))
        with lock:
            state.save(samples={**state.data.get("samples", {}), sample: res.wall_time})

    def failure(c: Case) -> tuple[Case, float]:
        folder = out / c.name
        done = state.data.get("cases", {}).get(c.name)
        if done is not None and (folder / "failure_state.txt").exists():
            return c, float(done)
        if folder.exists():
            shutil.rmtree(folder)
        res = run_deck(ROOT / "decks/soilbag_failure/in.soilbag_failure", folder, np=a.np, build=a.build,
                       check=False, timeout=7200,
                       variables={"libdir": lib, "out": folder, "scenedir": out / c.sample, "T_f": c.T_f,
                                  "pb_kn": c.pb_kn, "erate": c.erate, "sigma3": c.sigma3, "snapshots": 1})
        if res.returncode != 0:
            raise RuntimeError(f"{c.name}: failure run failed: " + "; ".join(res.errors()[:3]))
        return c, res.wall_time

    samples = sorted({(c.sample, c.aspect, c.seed, c.pb_kn) for c in todo})
    print(f"failure study: {len(samples)} samples, {len(todo)} runs, {a.jobs} at a time at {a.np} rank(s) each "
          f"(machine: {os.cpu_count()} cores); restart points in {state.path}")
    with ThreadPoolExecutor(max_workers=a.jobs) as pool:
        for f in [pool.submit(prepare, *s) for s in samples]:
            f.result()
        print(f"samples ready ({time.monotonic() - start:.0f} s)")
        finished = 0
        for f in [pool.submit(failure, c) for c in todo]:
            c, wall = f.result()
            finished += 1
            with lock:
                state.save(cases={**state.data.get("cases", {}), c.name: wall})
            r = FailureRun.load(out / c.name)
            print(f"[{finished}/{len(todo)}] {c.name}: peak {r.peak.sigma / 1e3:.2f} kPa at strain "
                  f"{r.peak.strain:.3f}, {'torn' if r.torn else 'NOT torn'}, {r.outside_end} disks spilled "
                  f"({wall:.0f} s)")
    elapsed = time.monotonic() - start

    st = load_strength(a.strength_file)
    c_s = st.c          # the fitted value as it is (as the cyclic report uses it)
    rows = []
    for c in todo:
        r = FailureRun.load(out / c.name)
        s = r.summary(st.phi, c_s)
        s.update(group=c.group, case=c.name, wall_s=state.data["cases"][c.name])
        rows.append(s)
    groups = {}
    for s in rows:
        key = (s["group"], s["aspect_B/H[-]"], s["T_f[N/m]"], s["erate[1/s]"], s["sigma3[Pa]"])
        groups.setdefault(key, []).append(s)
    table = []
    for (group, aspect, T_f, erate, s3), members in sorted(groups.items(),
                                                           key=lambda kv: (kv[0][0] != "soft",) + kv[0]):
        entry = {"group": group, "aspect": aspect, "T_f": T_f, "erate": erate, "sigma3": s3, "runs": len(members),
                 "torn": sum(m["torn[-]"] for m in members),
                 "spilled": stats([m["outside_end[-]"] for m in members]),
                 "peak": stats([m["peak_sigma[Pa]"] for m in members]),
                 "strain_at_peak": stats([m["strain_at_peak[-]"] for m in members]),
                 "T_mean_at_peak": stats([m["T_mean_at_peak[N/m]"] for m in members]),
                 "T_max_at_peak": stats([m["T_max_at_peak[N/m]"] for m in members])}
        for k in ("eq16", "eq7", "limit"):
            entry[k] = stats([m["predicted"][k] for m in members])
            entry["ratio_" + k] = stats([m["peak_sigma[Pa]"] / m["predicted"][k] for m in members])
        table.append(entry)

    # the ratios pooled over the aspect ratios and strengths of a fabric (every run one draw)
    pooled = []
    for group in dict.fromkeys(s["group"] for s in rows):
        members = [m for m in rows if m["group"] == group]
        pooled.append({"group": group, "runs": len(members),
                       **{"ratio_" + k: stats([m["peak_sigma[Pa]"] / m["predicted"][k] for m in members])
                          for k in ("eq16", "eq7", "limit")},
                       "T_mean_over_T_f": stats([m["T_mean_at_peak[N/m]"] / m["T_f[N/m]"] for m in members]),
                       "T_max_over_T_f": stats([m["T_max_at_peak[N/m]"] / m["T_f[N/m]"] for m in members])})
    figs = figures(out, todo, table)
    walls = state.data.get("cases", {})
    provenance = {"command": "python3 -m soilbag failure " + " ".join(argv),
                  "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
                  "machine": f"{platform.node()} ({platform.machine()}, {os.cpu_count()} cores)",
                  "run_time_s": round(elapsed, 1), "jobs": a.jobs, "ranks": a.np,
                  "runs_wall_s_sum": round(sum(walls.values()) + sum(state.data.get("samples", {}).values()), 1),
                  "soil_strength": {"phi_deg": st.phi_deg, "phi_se_deg": st.phi_se_deg, "c_Pa": c_s, "c_se_Pa": st.c_se,
                                    "source": str(st.source)}, "prep": PREP}
    results = {"provenance": provenance, "options": options, "table": table, "pooled": pooled, "runs": rows,
               "figures": {k: str(v) for k, v in figs.items()}}
    (out / "results.json").write_text(json.dumps(results, indent=1, default=float) + "\n")
    (out / "results.md").write_text("\n".join(markdown(table, provenance, pooled)) + "\n")
    state.save(finished=True)
    print("\n".join(markdown(table, provenance, pooled)))
    print(f"\nrun time {elapsed:.0f} s; results: {out / 'results.json'}, {out / 'results.md'}; figures: "
          + ", ".join(str(p) for p in figs.values()))
    return 0


def _pm(s: dict, scale: float = 1.0, fmt: str = ".2f") -> str:
    if s["n"] == 0:
        return "-"
    if s["n"] == 1 or not np.isfinite(s["ci95"]):
        return f"{s['mean'] / scale:{fmt}}"
    return f"{s['mean'] / scale:{fmt}} ± {s['ci95'] / scale:{fmt}}"


def markdown(table: list[dict], provenance: dict, pooled: list[dict] = ()) -> list[str]:
    lines = ["| fabric | B/H | T_f [kN/m] | rate [1/s] | sigma_3 [kPa] | torn | DEM peak [kPa] | strain at peak | T_mean / T_max at peak "
             "[N/m] | (a) Eq. 16 [kPa] | (b) Eq. 7, DEM T [kPa] | (c) limit, T = T_f [kPa] | DEM/(a) | DEM/(b) | "
             "DEM/(c) | soil spilled |", "|" + "---|" * 16]
    for e in table:
        lines.append(
            f"| {e['group']} | {e['aspect']:.2f} | {e['T_f'] / 1e3:g} | {e['erate']:g} | {e.get('sigma3', 0) / 1e3:g} | "
            f"{e['torn']}/{e['runs']} | "
            f"{_pm(e['peak'], 1e3)} | {_pm(e['strain_at_peak'], 1, '.3f')} | "
            f"{_pm(e['T_mean_at_peak'], 1, '.0f')} / {_pm(e['T_max_at_peak'], 1, '.0f')} | {_pm(e['eq16'], 1e3)} | "
            f"{_pm(e['eq7'], 1e3)} | {_pm(e['limit'], 1e3)} | {_pm(e['ratio_eq16'], 1, '.3f')} | "
            f"{_pm(e['ratio_eq7'], 1, '.3f')} | {_pm(e['ratio_limit'], 1, '.3f')} | {_pm(e['spilled'], 1, '.1f')} |")
    if pooled:
        lines += ["", "Pooled over the aspect ratios and strengths of each fabric (each run one draw):", "",
                  "| fabric | runs | DEM/(a) Eq. 16 | DEM/(b) Eq. 7, DEM T | DEM/(c) limit, T = T_f | T_mean/T_f at peak | "
                  "T_max/T_f at peak |", "|---|---|---|---|---|---|---|"]
        for e in pooled:
            lines.append(f"| {e['group']} | {e['runs']} | {_pm(e['ratio_eq16'], 1, '.3f')} | "
                         f"{_pm(e['ratio_eq7'], 1, '.3f')} | {_pm(e['ratio_limit'], 1, '.3f')} | "
                         f"{_pm(e['T_mean_over_T_f'], 1, '.3f')} | {_pm(e['T_max_over_T_f'], 1, '.3f')} |")
    lines += ["", f"Means over the seeds ± the 95 % interval of the mean (Student's t). phi_s = "
              f"{provenance['soil_strength']['phi_deg']:.2f} ± {provenance['soil_strength']['phi_se_deg']:.2f} deg, c_s = "
              f"{provenance['soil_strength']['c_Pa']:.0f} ± {provenance['soil_strength']['c_se_Pa']:.0f} Pa (the biaxial "
              f"fit, ± one standard error). `{provenance['command']}`, "
              f"{provenance['date']}, {provenance['machine']}; the runs' wall times sum to "
              f"{provenance.get('runs_wall_s_sum', float('nan')):.0f} s ({provenance['jobs']} at a time, "
              f"{provenance['ranks']} rank(s) each)."]
    return lines


def figures(out: Path, todo: list[Case], table: list[dict]) -> dict[str, Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figs = {}
    # stress-strain, first seed, the paper's fabric: one panel per aspect ratio
    first = min(c.seed for c in todo)
    titles = {"soft": "the paper's fabric (J = 2.5 kN/m)", "confined": "the paper's fabric, confined",
              "stiff": "a stiff fabric"}
    panels = []
    for group, title in titles.items():
        curves = [(f"B/H {c.aspect:.3g}, T_f {c.T_f / 1e3:g} kN/m", FailureRun.load(out / c.name))
                  for c in todo if c.seed == first and c.group == group]
        if curves:
            panels.append((f"{title}, seed {first}", curves))
    figs["stress_strain"] = stress_strain_figure([], out / "failure_stress_strain.png", panels)
    # predicted against simulated strength, 1:1
    fig, ax = plt.subplots(figsize=(6, 6))
    marks = {"eq16": ("o", "(a) Eq. 16 at the DEM strain"), "eq7": ("s", "(b) Eq. 7 with the DEM tension"),
             "limit": ("^", "(c) limit formula, T = T_f")}
    hi = 0.0
    for key, (m, label) in marks.items():
        x = [e["peak"]["mean"] / 1e3 for e in table]
        y = [e[key]["mean"] / 1e3 for e in table]
        xe = [np.nan_to_num(e["peak"]["ci95"]) / 1e3 for e in table]
        ye = [np.nan_to_num(e[key]["ci95"]) / 1e3 for e in table]
        ax.errorbar(x, y, xerr=xe, yerr=ye, fmt=m, ms=6, capsize=2, label=label, alpha=0.85)
        hi = max(hi, max(x + y))
    ax.plot([0, 1.05 * hi], [0, 1.05 * hi], "k-", lw=0.8, label="1:1")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("DEM peak plate stress [kPa]")
    ax.set_ylabel("predicted sigma_1f [kPa]")
    ax.set_title("strength formula against the DEM (means ± 95 % interval over seeds)", fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "failure_one_to_one.png", dpi=130)
    plt.close(fig)
    figs["one_to_one"] = out / "failure_one_to_one.png"
    # the torn bag of the middle case
    mid = [c for c in todo if c.seed == first and c.group in ("soft", "confined")]
    if mid:
        c = mid[len(mid) // 2]
        p = torn_bag_figure(FailureRun.load(out / c.name), out / "failure_torn_bag.png")
        if p is not None:
            figs["torn_bag"] = p
    return figs


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    from ..io.options import (Parser, check_build, folder_to_write, nonnegative_float, nonnegative_int,
                              positive_float, positive_int)
    p = Parser(prog="python3 -m soilbag failure", description=__doc__,
               formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=folder_to_write, default=Path("runs/failure"), help="study folder")
    p.add_argument("--H", type=positive_float, default=REF_H, help="bag height, m (default 0.06)")
    p.add_argument("--aspect", type=positive_float, nargs="+", default=[2.0, 10 / 3, 5.0],
                   help="bag aspect ratios B/H (default 2 3.333 5)")
    p.add_argument("--seeds", type=nonnegative_int, nargs="+", default=[1, 2, 3], help="generator seeds (1 2 3)")
    p.add_argument("--strengths", type=positive_float, nargs="+", default=[500.0, 1000.0, 2000.0],
                   help="fabric strengths T_f of the paper's fabric (pb_kn 1e8), N/m (default 500 1000 2000)")
    p.add_argument("--erate", type=positive_float, default=0.2, help="strain rate, 1/s (default 0.2)")
    p.add_argument("--stiff-kn", type=nonnegative_float, default=8e9,
                   help="pb_kn of the stiff, realistic fabric, N/m^3 (default 8e9: J = kn A r0 = 203 kN/m for "
                        "5 mm disks; 0: no stiff case)")
    p.add_argument("--stiff-T", type=positive_float, default=20e3,
                   help="its strength T_f, N/m (default 20e3: a woven PP geotextile of 20 kN/m)")
    p.add_argument("--rate-check", type=nonnegative_float, default=0.1,
                   help="strain rate of the rate check (middle aspect ratio and strength), 1/s (default 0.1; 0: none)")
    p.add_argument("--sigma3", type=nonnegative_float, default=0.0,
                   help="confining stress on the bags' sides, Pa (default 0: unconfined, the paper's case)")
    p.add_argument("--np", type=positive_int, default=1, help="MPI ranks per run (default 1)")
    p.add_argument("--jobs", type=positive_int, default=2, help="runs side by side (default 2)")
    p.add_argument("--strength-file", type=Path, default=None,
                   help="phi_s, c_s (default: the package's soil_strength.json of make biaxial)")
    p.add_argument("--build", default=None, help="build folder holding liggghts-soilbag")
    p.add_argument("--fresh", action="store_true", help="start again: ignore the restart points in --out")
    a = p.parse_args(argv)
    check_build(p, a.build)
    try:
        return run_study(a.out.resolve(), a, argv)
    except RuntimeError as e:         # a deck that failed: its message, not a traceback
        print(f"python3 -m soilbag failure: {e}\n(the finished runs are restart points: fix the cause and run the "
              "same command again)", file=sys.stderr)
        return 1


if __name__ == "__main__":
    from ..io.options import guarded
    sys.exit(guarded(main, prog="python3 -m soilbag failure"))

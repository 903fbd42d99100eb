"""fix wall/servo: overhead, a side-by-side with LIGGGHTS' mesh servo, and the
loading-rate study behind the program's default rate.

1. Overhead: a 2D hex packing of about 690 and of 10,000 disks pressed by a
   servo plate (constant target); the fix's own share of the loop time from
   `modify_timing on`, inside one engine run, for `servo target v_name` and for
   the built-in `servo program`.  Goal: <= 2 %.
2. Side by side on the 690-disk packing and one program (hold F_min, then
   F_min -> F_max -> F_min at 24 kN/s per 0.4 m with 0.05 s holds, given as the
   same equal-style variable to both): fix wall/servo (`servo target v_prog`)
   against fix mesh/surface/stress/servo on an equivalent plate (an STL split
   into 144 triangles, which its neighbour list needs in a thin 2D box) over a
   small scan of its PID gains; plus the built-in program (preload detection,
   smoothed ramps).  Tracking errors and loop time.
3. Rate study: the built-in program at 48, 24 and 12 kN/s; the plate position
   at the end of the peak and trough holds (how much the loading rate still
   changes the response) and the largest inertial number I = (v/H) d sqrt(rho/p).
"""
from __future__ import annotations

import math
import re
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from benchlib import blocks, median  # noqa: E402
from soilbag.io.readers import read_table  # noqa: E402
from soilbag.io.runner import ROOT, run_deck  # noqa: E402

A = 0.0112            # lattice spacing of the deck (m)
SMALL = (36, 19)      # about 690 disks
LARGE = (142, 71)     # about 10,000 disks
PHASE_DONE = 6


def geometry(nx: int, ny: int) -> tuple[float, float, float]:
    """Plate width, start height and force scale (the paper's 0.4 m) of the deck."""
    width = nx * A
    y0 = (ny + 1.5) * A * math.sqrt(3) / 2 + 0.004
    return width, y0, width / 0.4


def write_plate_stl(path: Path, width: float, y0: float, nx: int = 72, nz: int = 2) -> None:
    """A flat plate at y = y0 over the box (x in [0, width], z in +-0.005) as nx x nz x 2 triangles."""
    z0, z1 = -0.005, 0.005
    lines = ["solid plate"]
    for i in range(nx):
        xa, xb = width * i / nx, width * (i + 1) / nx
        for j in range(nz):
            za, zb = z0 + (z1 - z0) * j / nz, z0 + (z1 - z0) * (j + 1) / nz
            for tri in (((xa, za), (xb, za), (xb, zb)), ((xa, za), (xb, zb), (xa, zb))):
                lines.append("facet normal 0 -1 0\n outer loop")
                lines += [f"  vertex {x:.9g} {y0:.9g} {z:.9g}" for x, z in tri]
                lines.append(" endloop\nendfacet")
    lines.append("endsolid plate")
    path.write_text("\n".join(lines) + "\n")


def deck(folder: Path, build: str, **variables):
    folder.mkdir(parents=True, exist_ok=True)
    variables = {"libdir": ROOT / "decks" / "lib", **variables}
    res = run_deck(HERE / "in.bench_servo", folder, np=1, build=build, timeout=7200, variables=variables)
    (folder / "screen.txt").write_text(res.output)
    return folder


def overhead(out: Path, build: str, quick: bool) -> list[str]:
    rows = []
    steps, reps = (500, 2) if quick else (2000, 5)
    for nx, ny in (SMALL, LARGE):
        for plate, mode in ((0, "servo target v_name"), (2, "servo program")):
            folder = deck(out / f"overhead_{nx}_{plate}", build, nx=nx, ny=ny, plate=plate, prog=0,
                          warm=4000 if quick else 15000, steps=steps, reps=reps)
            bl = [b for b in blocks(folder / "log.liggghts") if b["label"] == "with"]
            share = [b["fix"]["top"] / b["loop"] for b in bl]
            floor = [b["fix"]["floor"] / b["loop"] for b in bl]
            natoms = int(re.search(r"Created (\d+) atoms", (folder / "screen.txt").read_text()).group(1))
            per_step = [b["fix"]["top"] / b["steps"] * 1e6 for b in bl]
            loop = [b["loop"] / (b["steps"] * natoms) * 1e9 for b in bl]
            rows.append(f"| {natoms} | {mode} | {100 * median(share):.2f} % | {median(per_step):.2f} | "
                        f"{100 * median(floor):.2f} % | {median(loop):.1f} | {len(bl)} |")
    return ["### Overhead (1 rank)\n",
            "| disks | mode | fix share of loop | fix time [us/step] | floor wall/gran share "
            "| loop [ns/atom-step] | blocks |",
            "|---|---|---|---|---|---|---|", *rows, ""]


def tracking(table: dict[str, np.ndarray], t0: float, rate: float, fmin: float, fmax: float,
             hold: float) -> tuple[float, float, float, float]:
    """Plateau mean/max error (relative to the target), ramp max (relative to
    F_max) and the error at the end of the preload hold (relative to F_min) of
    a run of the variable program."""
    t, f, target = table["t[s]"], table["F[N]"], table["target[N]"]
    t1 = (fmax - fmin) / rate
    u = t - t0
    ramp = ((u > 0) & (u < t1)) | ((u > t1 + hold) & (u < 2 * t1 + hold))
    plateau = ((u >= t1) & (u < t1 + hold)) | (u >= 2 * t1 + hold)
    err = np.abs(f - target)
    rel = err[plateau] / target[plateau]
    pre = (u > -0.05) & (u < 0)
    return rel.mean(), rel.max(), err[ramp].max() / fmax, err[pre].max() / fmin


def program_tracking(table: dict[str, np.ndarray], fmax: float) -> tuple[float, float, float]:
    f, target, phase = table["F[N]"], table["target[N]"], table["phase[-]"]
    plateau = (phase == 3) | (phase == 5)
    ramp = (phase == 2) | (phase == 4)
    rel = np.abs(f[plateau] - target[plateau]) / target[plateau]
    return rel.mean(), rel.max(), np.abs(f[ramp] - target[ramp]).max() / fmax


def side_by_side(out: Path, build: str, quick: bool) -> list[str]:
    nx, ny = SMALL
    width, y0, scale = geometry(nx, ny)
    fmin, fmax, rate, hold, t0 = 800 * scale, 24000 * scale, 2.4e4 * scale, 0.05, 0.8
    total = round((t0 + 2 * (fmax - fmin) / rate + 2 * hold + 0.05) / 2e-5)
    gains = [(0.005, 5.0)] if quick else [(0.005, 5.0), (0.05, 0.0), (0.05, 0.5), (0.5, 0.0)]
    runs = [("fix wall/servo, servo target v_prog", 0, None)] + \
           [(f"fix mesh/surface/stress/servo kp {kp:g} ki {ki:g}", 1, (kp, ki)) for kp, ki in gains]
    rows = []
    for label, plate, gain in runs:
        folder = out / ("compare_wall_servo" if plate == 0 else f"compare_mesh_{gain[0]:g}_{gain[1]:g}")
        folder.mkdir(parents=True, exist_ok=True)
        extra = {}
        if plate == 1:
            write_plate_stl(folder / "plate.stl", width, y0)
            extra = {"kp": gain[0], "ki": gain[1]}
        deck(folder, build, nx=nx, ny=ny, plate=plate, prog=1, t0=t0, warm=100, total=total, **extra)
        bl = [b for b in blocks(folder / "log.liggghts") if b["label"] == "program"][0]
        servo_time = bl["fix"].get("top", 0.0) + bl["fix"].get("wtop", 0.0)
        mean, worst, ramp, pre = tracking(read_table(folder / "plate.txt"), t0, rate, fmin, fmax, hold)
        rows.append(f"| {label} | {100 * mean:.2f} % | {100 * worst:.2f} % | {100 * ramp:.2f} % | {100 * pre:.1f} % "
                    f"| {bl['loop']:.1f} | {100 * servo_time / bl['loop']:.1f} % |")
    # the built-in program on the same packing (its own preload detection and smoothed ramps)
    # its preload waits until the force stays within 1 % for 0.05 s (the loose packing creeps: about 1.2 s)
    folder = deck(out / "compare_program", build, nx=nx, ny=ny, plate=2, prog=1, warm=100, total=total + 40000)
    bl = [b for b in blocks(folder / "log.liggghts") if b["label"] == "program"][0]
    table = read_table(folder / "plate.txt")
    mean, worst, ramp = program_tracking(table, fmax)
    done = bool(np.any(table["phase[-]"] == PHASE_DONE))
    rows.append(f"| fix wall/servo, servo program (built-in){'' if done else ' (not finished)'} | {100 * mean:.2f} % "
                f"| {100 * worst:.2f} % | {100 * ramp:.2f} % | (waits) | {bl['loop']:.1f} "
                f"| {100 * bl['fix']['top'] / bl['loop']:.1f} % |")
    return ["### Side by side with fix mesh/surface/stress/servo (690 disks, 1 rank, same variable program)\n",
            f"Program: hold {fmin:.0f} N until t = {t0} s, then {fmin:.0f} -> {fmax:.0f} -> {fmin:.0f} N at "
            f"{rate:.0f} N/s, holds {hold} s ({total} steps of 2e-5 s).  vel_max / vmax 1 m/s for both.\n",
            "| servo | plateau mean | plateau max | ramp max (of F_max) | preload error at t0 (of F_min) "
            "| loop time [s] | servo share |",
            "|---|---|---|---|---|---|---|", *rows, ""]


def rate_study(out: Path, build: str, quick: bool) -> list[str]:
    nx, ny = SMALL
    width, _, scale = geometry(nx, ny)
    fmin, fmax = 800 * scale, 24000 * scale
    rates = (4.8e4, 2.4e4) if quick else (4.8e4, 2.4e4, 1.2e4)
    rows, ends = [], {}
    for rate in rates:
        r = rate * scale
        total = round((1.6 + 2 * (fmax - fmin) / r + 0.1 + 0.1) / 2e-5)  # the preload takes about 1.2 s
        folder = deck(out / f"rate_{rate:g}", build, nx=nx, ny=ny, plate=2, prog=1, rate=rate, warm=100,
                      total=total)
        d = read_table(folder / "plate.txt")
        phase, y, t, f = d["phase[-]"], d["y[m]"], d["t[s]"], d["F[N]"]
        y_peak = y[phase == 3][-1]
        y_trough = y[phase == 5][-1] if np.any(phase == 5) else float("nan")
        # inertial number during the ramps, H the sample height (plate position), d 9.5 mm, rho 2650,
        # p the plate stress
        ramps = (phase == 2) | (phase == 4)
        v = np.gradient(y, t)
        inertial = np.abs(v[ramps]) / y[ramps] * 0.0095 * np.sqrt(2650 / (f[ramps] / width))
        ends[rate] = (y_peak, y_trough)
        rows.append((rate, y_peak, y_trough, float(np.max(inertial)), float(np.median(inertial))))
    slow = rates[-1]
    amplitude = ends[slow][1] - ends[slow][0]
    text = ["### Loading rate (built-in program, 690 disks, one cycle 800 -> 24000 -> 800 N per 0.4 m)\n",
            f"Plate positions at the end of the peak and trough holds; differences against the slowest rate "
            f"({slow:g} N/s) relative to the cyclic amplitude y_trough - y_peak = {1e3 * amplitude:.3f} mm.\n",
            "| rate [N/s per 0.4 m] | y_peak [m] | y_trough [m] | peak diff | trough diff | I max | I median |",
            "|---|---|---|---|---|---|---|"]
    for rate, yp, yt, imax, imed in rows:
        text.append(f"| {rate:g} | {yp:.6f} | {yt:.6f} | {100 * (yp - ends[slow][0]) / amplitude:.2f} % | "
                    f"{100 * (yt - ends[slow][1]) / amplitude:.2f} % | {imax:.1e} | {imed:.1e} |")
    return text + [""]


def run(out: Path, build: str, quick: bool) -> str:
    parts = ["## fix wall/servo\n",
             "Command: `make bench` (or `bench/run_benchmarks.py --only wall_servo`); fix share goal <= 2 %.\n"]
    parts += overhead(out, build, quick)
    parts += side_by_side(out, build, quick)
    parts += rate_study(out, build, quick)
    return "\n".join(parts) + "\n"

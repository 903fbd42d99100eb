"""The reduced paper test in LIGGGHTS and in LAMMPS over generated samples, paired by
sample, with an in-engine twin as the control (issue 16, docs/lammps.md)::

    python3 -m soilbag engines --out runs/engines --seeds 3 4 ... 22      (make engines)

Every seed is one sample of the reduced soilbag of the test suite (B 0.2 m, H 0.06 m,
100 soil disks: ``python3 -m soilbag generate --B 0.2 --H 0.06 --count 100 --seed S``),
generated once and then prepared (decks/sample_prep) and tested (decks/soilbag_cyclic,
one cycle 400 -> 6000 -> 400 N/m at 6e4 N/s per m, the settings of
tests/styles/test_soilbag_paper.py) three times:

* ``liggghts``  in LIGGGHTS at --np ranks,
* ``lammps``    in LAMMPS at --np ranks,
* ``twin``      in LIGGGHTS again at --twin-np ranks (default 2): the same sample in the
                same engine, whose round-off differs (the rank count changes the order
                of the sums), so another draw of the same chaotic system.

Per output (strain at the start, at the peak, residual; mean bond tension at the peak;
the floor/top balance over the peak hold's last 5 outputs; soil outside the bag) the study
gives each variant's mean and standard deviation over the seeds, and two paired
differences with the 95 % interval of their mean (Student's t): lammps - liggghts (the
engines) and twin - liggghts (the control).  The engines agree within the scatter where
the engine difference's interval contains 0; the control shows how far two draws of the
same sample part with no change of physics at all.

Each finished run is a restart point (its folder's run record): the study run again keeps
it.  Results: <out>/results.json, results.md and engines.png.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import shutil
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from ..analysis.statistics import interval, verdict

# The reduced paper test of the suite (tests/styles/reduced_bag.py and test_soilbag_paper.py use these)
REDUCED_BAG = {"B": 0.2, "H": 0.06, "count": 100}
REDUCED_PREP = {"stages_rigid": 3, "stages": 3, "stage_steps": 2000, "tol": 1e-4, "relax_max": 150}
REDUCED_TEST = {"preload": 400, "fmin": 400, "fmax": 6000, "cycles": 1, "rate": 6e4, "hold_peak": 0.05,
                "every": 1000, "r_dom": 0.012, "x_side": 0.05}

VARIANTS = ("liggghts", "lammps", "twin")
# output key, label, unit, format
OUTPUTS = (("strain_start", "strain at the start", "-", ".4f"),
           ("strain_peak", "strain at the peak", "-", ".4f"),
           ("strain_residual", "residual strain", "-", ".4f"),
           ("T_peak", "mean bond tension at the peak", "N/m", ".1f"),
           ("imbalance_hold", "floor/top imbalance, peak hold", "-", ".4f"),
           ("outside_end", "soil disks outside the bag at the end", "-", ".1f"))


def generator_args(seed: int) -> list[str]:
    """The generator's options of the reduced bag of seed `seed`."""
    return ["--B", f"{REDUCED_BAG['B']:g}", "--H", f"{REDUCED_BAG['H']:g}", "--count", str(REDUCED_BAG["count"]),
            "--seed", str(seed)]


def run_metrics(folder: Path) -> dict:
    """The outputs of one finished reduced test (its folder)."""
    from ..analysis import cyclic as an
    from ..analysis.metrics import HOLD_PEAK
    run = an.Run.load(folder)
    (m,) = an.cycles(run)
    tc = an.tension_at_peaks(run)[0]
    d = run.data
    hold = np.nonzero(run.phase == HOLD_PEAK)[0][-5:]
    imb = float(d["F_floor[N/m]"][hold].mean() / d["F_top[N/m]"][hold].mean() - 1) if len(hold) else float("nan")
    outside = float(run.leaks.outside_end) if run.leaks.recorded else float("nan")
    return {"strain_start": m.strain_start, "strain_peak": m.strain_peak, "strain_residual": m.strain_residual,
            "T_peak": tc.T_dem, "imbalance_hold": imb, "outside_end": outside}


def finished(folder: Path, np_: int, engine: str) -> bool:
    """The folder holds a finished test run by `engine` at `np_` ranks (a run of other
    options is not kept: the study would report it under these)."""
    rec = folder / "run_soilbag_cyclic.json"
    if not (rec.exists() and (folder / "cyclic.txt").exists()):
        return False
    try:
        r = json.loads(rec.read_text())
    except json.JSONDecodeError:
        return False
    return r.get("returncode") == 0 and r.get("np") == np_ and r.get("engine") == engine


def paired(per_seed: dict, a: str, b: str, key: str) -> dict:
    """b - a over the seeds both finished: the interval of the mean and its verdict
    against 0 ('not decided' = 0 inside the interval: within the scatter)."""
    seeds = sorted(s for s in per_seed if a in per_seed[s] and b in per_seed[s])
    diff = [per_seed[s][b][key] - per_seed[s][a][key] for s in seeds]
    iv = interval(diff)
    above, below = verdict(iv, 0.0, "above"), verdict(iv, 0.0, "below")
    judged = "above 0" if above == "reproduced" else "below 0" if below == "reproduced" else "within the scatter"
    return {**iv.as_dict(), "seeds": seeds, "verdict": judged}


def aggregate(per_seed: dict) -> list[dict]:
    rows = []
    for key, label, unit, fmt in OUTPUTS:
        row = {"output": key, "label": label, "unit": unit, "fmt": fmt}
        for v in VARIANTS:
            row[v] = interval([per_seed[s][v][key] for s in per_seed if v in per_seed[s]]).as_dict()
        row["lammps-liggghts"] = paired(per_seed, "liggghts", "lammps", key)
        row["twin-liggghts"] = paired(per_seed, "liggghts", "twin", key)
        rows.append(row)
    return rows


def _pm(iv: dict, fmt: str, key: str = "sd", sign: bool = False) -> str:
    if iv["n"] == 0:
        return "-"
    mean = f"{iv['mean']:{'+' if sign else ''}{fmt}}"
    spread = iv[key]
    return f"{mean} ± {spread:{fmt}}" if np.isfinite(spread) else mean


def markdown(rows: list[dict], provenance: dict) -> list[str]:
    lines = [f"Reduced paper test (B {REDUCED_BAG['B']:g} m, H {REDUCED_BAG['H']:g} m, {REDUCED_BAG['count']} soil "
             f"disks, one cycle {REDUCED_TEST['fmin']:g} -> {REDUCED_TEST['fmax']:g} -> {REDUCED_TEST['fmin']:g} N/m) "
             f"over {provenance['seeds_finished']} samples (seeds {provenance['seeds_text']}), each prepared and "
             f"tested in LIGGGHTS ({provenance['np']} rank(s)), in LAMMPS ({provenance['np']} rank(s)) and in LIGGGHTS "
             f"again at {provenance['twin_np']} ranks (the twin: another draw of the same sample).", "",
             "| output | LIGGGHTS (mean ± sd) | LAMMPS (mean ± sd) | twin (mean ± sd) | LAMMPS - LIGGGHTS, paired "
             "(mean ± 95 %; sd) | verdict | twin - LIGGGHTS, paired (mean ± 95 %; sd) |", "|" + "---|" * 7]
    for r in rows:
        f = r["fmt"]
        e, t = r["lammps-liggghts"], r["twin-liggghts"]
        unit = "" if r["unit"] == "-" else f" [{r['unit']}]"
        lines.append(f"| {r['label']}{unit} | {_pm(r['liggghts'], f)} | {_pm(r['lammps'], f)} | {_pm(r['twin'], f)} | "
                     f"{_pm(e, f, 'ci95', True)}; {e['sd']:{f}} | {e['verdict']} | "
                     f"{_pm(t, f, 'ci95', True)}; {t['sd']:{f}} |")
    lines += ["", "Paired: per seed, one variant minus the other; ± the half-width of the 95 % interval of the mean "
              "(Student's t), then the standard deviation of the differences.  'within the scatter': the interval "
              "contains 0.  The twin column is the control: two draws of the same sample in the same engine.", "",
              f"`{provenance['command']}`, {provenance['date']}, {provenance['machine']}; the runs' wall times sum to "
              f"{provenance['runs_wall_s_sum']:.0f} s."]
    return lines


def figure(out: Path, per_seed: dict, rows: list[dict]) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    keys = [("strain_peak", "strain at the peak [-]"), ("strain_residual", "residual strain [-]"),
            ("T_peak", "mean bond tension at the peak [N/m]")]
    fig, axes = plt.subplots(1, 3, figsize=(15, 5))
    for ax, (key, label) in zip(axes, keys):
        seeds = sorted(s for s in per_seed if "liggghts" in per_seed[s])
        x = np.array([per_seed[s]["liggghts"][key] for s in seeds])
        row = next(r for r in rows if r["output"] == key)
        values = [x]
        for v, mark, name in (("lammps", "o", "LAMMPS"), ("twin", "x", "twin: LIGGGHTS again, other ranks")):
            y = np.array([per_seed[s].get(v, {}).get(key, np.nan) for s in seeds])
            values.append(y)
            pr = row[f"{v}-liggghts"]
            ax.plot(x, y, mark, ms=6, label=f"{name}: paired diff. {pr['mean']:+.3g} ± {np.nan_to_num(pr['ci95']):.2g}")
        lo, hi = np.nanmin(np.concatenate(values)), np.nanmax(np.concatenate(values))
        pad = 0.05 * (hi - lo)
        ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], "k-", lw=0.8, label="1:1")
        ax.set_xlabel(f"LIGGGHTS: {label}")
        ax.set_ylabel(f"the same sample again: {label}")
        ax.set_title(label)
        ax.legend(fontsize=8, loc="best")
        ax.grid(alpha=0.3)
    fig.suptitle(f"The reduced paper test, {len(per_seed)} samples: each dot is one sample, prepared and tested in "
                 "LIGGGHTS (x) and again (y)")
    fig.tight_layout()
    path = out / "engines.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


class Slots:
    """Cores as slots: a run of n ranks takes n of them (so runs at 1 rank go side by side
    and a 2-rank run waits for two free cores)."""

    def __init__(self, n: int):
        self.free, self.cond = n, threading.Condition()

    def take(self, n: int) -> None:
        with self.cond:
            self.cond.wait_for(lambda: self.free >= n)
            self.free -= n

    def give(self, n: int) -> None:
        with self.cond:
            self.free += n
            self.cond.notify_all()


def run_study(out: Path, a, argv: list[str]) -> int:
    from ..io.runner import ROOT, run_deck
    out.mkdir(parents=True, exist_ok=True)
    lib = ROOT / "decks" / "lib"
    plan = [(s, v) for s in a.seeds for v in VARIANTS]
    ranks = {"liggghts": a.np, "lammps": a.np, "twin": a.twin_np}
    engine = {"liggghts": "liggghts", "lammps": "lammps", "twin": "liggghts"}
    slots = Slots(max(a.jobs, max(ranks.values())))
    start = time.monotonic()
    walls, done, lock = {}, [0], threading.Lock()

    def one(seed: int, v: str) -> None:
        folder = out / f"seed_{seed}" / v
        if finished(folder, ranks[v], engine[v]):
            rec = json.loads((folder / "run_soilbag_cyclic.json").read_text())
            walls[(seed, v)] = rec.get("wall_s", 0.0) + _prep_wall(folder)
            return
        if folder.exists():
            shutil.rmtree(folder)
        folder.mkdir(parents=True)
        gen = subprocess.run([sys.executable, "-m", "soilbag", "generate", "--out", str(folder / "bag.data"),
                              *generator_args(seed)], capture_output=True, text=True)
        if gen.returncode != 0:
            raise RuntimeError(f"seed {seed} {v}: the generator failed: {gen.stderr.strip()[-500:]}")
        slots.take(ranks[v])
        try:
            common = {"np": ranks[v], "build": a.build, "check": False, "engine": engine[v]}
            res = run_deck(ROOT / "decks/sample_prep/in.sample_prep", folder, timeout=3600,
                           variables={"libdir": lib, "out": folder, **REDUCED_PREP}, **common)
            if res.returncode != 0:
                raise RuntimeError(f"seed {seed} {v}: preparation failed: " + "; ".join(res.errors()[:3]))
            res2 = run_deck(ROOT / "decks/soilbag_cyclic/in.soilbag_cyclic", folder, timeout=7200,
                            variables={"libdir": lib, "out": folder, **REDUCED_TEST}, **common)
            if res2.returncode != 0:
                raise RuntimeError(f"seed {seed} {v}: cyclic test failed: " + "; ".join(res2.errors()[:3]))
        finally:
            slots.give(ranks[v])
        with lock:
            walls[(seed, v)] = res.wall_time + res2.wall_time
            done[0] += 1
            m = run_metrics(folder)
            print(f"[{done[0]}] seed {seed} {v}: strain at the peak {m['strain_peak']:.4f}, residual "
                  f"{m['strain_residual']:.4f}, T at the peak {m['T_peak']:.0f} N/m ({walls[(seed, v)]:.0f} s)",
                  flush=True)

    print(f"engines study: {len(a.seeds)} samples x {len(VARIANTS)} variants ({', '.join(VARIANTS)}), "
          f"{a.jobs} core(s) used at a time; finished runs in {out} are kept", flush=True)
    with ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
        for f in [pool.submit(one, s, v) for s, v in plan]:
            f.result()
    elapsed = time.monotonic() - start
    per_seed = {s: {v: run_metrics(out / f"seed_{s}" / v) for v in VARIANTS} for s in a.seeds}
    rows = aggregate(per_seed)
    provenance = {"command": "python3 -m soilbag engines " + " ".join(argv),
                  "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
                  "machine": f"{platform.node()} ({platform.machine()}, {os.cpu_count()} cores)",
                  "run_time_s": round(elapsed, 1), "runs_wall_s_sum": round(sum(walls.values()), 1),
                  "np": a.np, "twin_np": a.twin_np, "jobs": a.jobs, "seeds_finished": len(per_seed),
                  "seeds_text": _seeds_text(sorted(per_seed)), "bag": REDUCED_BAG, "prep": REDUCED_PREP,
                  "test": REDUCED_TEST}
    fig = figure(out, per_seed, rows)
    results = {"provenance": provenance, "table": rows,
               "per_seed": {str(s): per_seed[s] for s in sorted(per_seed)}, "figure": str(fig)}
    (out / "results.json").write_text(json.dumps(results, indent=1, default=float) + "\n")
    md = markdown(rows, provenance)
    (out / "results.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))
    print(f"\nrun time {elapsed:.0f} s; results: {out / 'results.json'}, {out / 'results.md'}; figure: {fig}")
    differ = [r["label"] for r in rows if r["lammps-liggghts"]["verdict"] != "within the scatter"
              and r["output"] != "outside_end"]
    if differ:
        print("the engines differ beyond the scatter in: " + ", ".join(differ))
    return 0


def _prep_wall(folder: Path) -> float:
    rec = folder / "run_sample_prep.json"
    try:
        return float(json.loads(rec.read_text()).get("wall_s", 0.0))
    except (OSError, json.JSONDecodeError, TypeError, ValueError):
        return 0.0


def _seeds_text(seeds: list[int]) -> str:
    if seeds and seeds == list(range(seeds[0], seeds[-1] + 1)) and len(seeds) > 2:
        return f"{seeds[0]}-{seeds[-1]}"
    return " ".join(map(str, seeds))


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    from ..io.options import Parser, check_build, folder_to_write, nonnegative_int, positive_int
    p = Parser(prog="python3 -m soilbag engines", description=__doc__,
               formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=folder_to_write, default=Path("runs/engines"), help="study folder")
    p.add_argument("--seeds", type=nonnegative_int, nargs="+", default=list(range(3, 23)),
                   help="generator seeds, one sample each (default 3 to 22: 20 samples)")
    p.add_argument("--np", type=positive_int, default=1, help="MPI ranks of the LIGGGHTS and LAMMPS runs (default 1)")
    p.add_argument("--twin-np", type=positive_int, default=2,
                   help="MPI ranks of the twin, LIGGGHTS again (default 2; it must differ from --np, or the twin is "
                        "the same run to the last bit)")
    p.add_argument("--jobs", type=positive_int, default=os.cpu_count() or 1,
                   help="cores used at a time (a run takes as many as its ranks; default: the machine's cores)")
    p.add_argument("--build", default=None, help="build folder holding liggghts-soilbag and lmp-soilbag")
    a = p.parse_args(argv)
    if len(set(a.seeds)) < 2 or len(set(a.seeds)) != len(a.seeds):
        p.error(f"--seeds: at least two, each once (the scatter needs two samples), got {' '.join(map(str, a.seeds))}")
    if a.twin_np == a.np:
        p.error(f"--twin-np {a.twin_np} equals --np: the twin would repeat the LIGGGHTS run bit for bit "
                "(one engine, one rank count, one result); give another rank count")
    check_build(p, a.build)
    check_build(p, a.build, engine="lammps")
    try:
        return run_study(a.out.resolve(), a, argv)
    except RuntimeError as e:
        print(f"python3 -m soilbag engines: {e}\n(the finished runs are kept: fix the cause and run the same command "
              "again)", file=sys.stderr)
        return 1


if __name__ == "__main__":
    from ..io.options import guarded
    sys.exit(guarded(main, prog="python3 -m soilbag engines"))

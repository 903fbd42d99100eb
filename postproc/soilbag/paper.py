"""The paper's cyclic soilbag test, end to end (the main job, `make run`).

1. geometry (soilbag.geometry) and sample preparation (decks/sample_prep),
   regenerated with the next seed while the prepared sample's contact fabric
   is more anisotropic than the paper's acceptance criterion (|F_xx - F_yy| /
   mean < 5 %, paper §3.3), at most `tries` times;
2. the cyclic test (decks/soilbag_cyclic) with smooth plates (Fig. 9) and with
   plate-bag friction 0.2 (Fig. 12);
3. figures and a report comparing the runs with the paper's formulas.

    python3 -m soilbag.paper --np 2 --out runs/main
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from . import analysis as an
from . import figures
from .prep import PrepSummary, summarize
from .progress import Progress
from .report import write_report
from .runner import ENGINES, ROOT, run_deck

DECKS = ROOT / "decks"
PHASES = {0: "-", 1: "preload", 2: "loading", 3: "hold at peak", 4: "unloading", 5: "hold at trough", 6: "done"}
ANISOTROPY_LIMIT = 0.05
FRICTION_CASE = {"mu_bw": 0.2, "kt_bw": 9.9e5}   # paper Fig. 12; kt: docs/fix_wall_servo.md
STRENGTH_FILE = Path(__file__).resolve().parent / "data" / "soil_strength.json"


@dataclass
class Prepared:
    folder: Path
    seed: int
    summary: PrepSummary
    rejected: list[tuple[int, float]]   # (seed, anisotropy) of samples that failed the criterion
    wall_time: float


def _fail(result, what: str) -> None:
    msg = "\n".join(result.errors()) or result.output[-3000:]
    raise SystemExit(f"{what} failed (exit {result.returncode}):\n{msg}")


def prepare(out: Path, seed: int, np_ranks: int, build: str | None, tries: int, extra: dict,
            geometry_args: list[str] = (), engine: str = "liggghts") -> Prepared:
    """Generates (soilbag.geometry with `geometry_args`) and prepares samples from
    `seed` on until one passes the fabric criterion (at most `tries`)."""
    rejected = []
    start = time.monotonic()
    for attempt in range(tries):
        s = seed + attempt
        folder = out / f"prep_seed{s}"
        folder.mkdir(parents=True, exist_ok=True)
        subprocess.run([sys.executable, "-m", "soilbag.geometry", "--out", str(folder / "bag.data"), "--seed", str(s), *geometry_args],
                       check=True, capture_output=True, env={**os.environ, "PYTHONPATH": str(ROOT / "postproc")})
        first = []

        def parse(v, first=first):
            if not first:
                first.append(v[0])
            done = v[0] - first[0]
            return min(done / 4.0e5, 0.99), f"seed {s}: step {int(done)}, force ratio {v[3]:.1e}, p_soil {v[4]:.0f} Pa"
        prog = Progress(parse, label="sample preparation ")
        res = run_deck(DECKS / "sample_prep" / "in.sample_prep", folder, np=np_ranks, build=build, check=False,
                       timeout=3600, engine=engine, variables={"libdir": DECKS / "lib", "out": folder, **extra}, on_line=prog.feed)
        prog.close()
        if res.returncode != 0:
            _fail(res, "sample preparation")
        summary = summarize(folder)
        if abs(summary.anisotropy) < ANISOTROPY_LIMIT:
            print(f"sample of seed {s}: fabric anisotropy {summary.anisotropy:+.1%}, accepted")
            return Prepared(folder, s, summary, rejected, time.monotonic() - start)
        print(f"sample of seed {s}: fabric anisotropy {summary.anisotropy:+.1%} > {ANISOTROPY_LIMIT:.0%}, "
              "regenerating with the next seed")
        rejected.append((s, summary.anisotropy))
    print(f"no sample within {ANISOTROPY_LIMIT:.0%} in {tries} tries: using the last one")
    return Prepared(folder, s, summary, rejected, time.monotonic() - start)


def cyclic(folder: Path, prep: Prepared, np_ranks: int, build: str | None, variables: dict, label: str,
           engine: str = "liggghts") -> float:
    folder.mkdir(parents=True, exist_ok=True)

    def parse(v):
        c, ph, pr, target, strain = int(v[1]), int(v[2]), v[3], v[4], v[6]
        return pr, (f"cycle {c}, {PHASES.get(ph, ph)}, target {target / 1e3:.1f} kN/m, strain {strain:.3f}")
    prog = Progress(parse, label=label)
    res = run_deck(DECKS / "soilbag_cyclic" / "in.soilbag_cyclic", folder, np=np_ranks, build=build, check=False,
                   timeout=7200, on_line=prog.feed, engine=engine,
                   variables={"libdir": DECKS / "lib", "out": folder, "restart": prep.folder / "soil_packed.restart",
                              "chainfile": prep.folder / "bag.chains", **variables})
    prog.close()
    if res.returncode != 0:
        _fail(res, f"cyclic test ({label.strip()})")
    return res.wall_time


def soil_strength() -> dict | None:
    if STRENGTH_FILE.exists():
        return json.loads(STRENGTH_FILE.read_text())
    return None


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--np", type=int, default=2, help="MPI ranks (default 2)")
    p.add_argument("--out", default=str(ROOT / "runs" / "main"), help="output folder")
    p.add_argument("--build", default=None, help="build folder holding liggghts-soilbag (and lmp-soilbag)")
    p.add_argument("--engine", choices=ENGINES, default="liggghts",
                   help="the engine that runs the decks: liggghts (liggghts-soilbag) or lammps (lmp-soilbag)")
    p.add_argument("--seed", type=int, default=1, help="first seed of the sample generator")
    p.add_argument("--tries", type=int, default=5, help="samples to try for the fabric criterion")
    p.add_argument("--cycles", type=int, default=3)
    p.add_argument("--rate", type=float, default=None, help="loading rate, N/s per metre (deck default)")
    p.add_argument("--no-friction", action="store_true", help="skip the plate-friction case (Fig. 12)")
    p.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                   help="extra deck variable for both decks (e.g. --var dt 1e-6)")
    a = p.parse_args(argv)
    out = Path(a.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    extra = dict(a.var)
    t0 = time.monotonic()

    prep = prepare(out, a.seed, a.np, a.build, a.tries, extra, engine=a.engine)
    test_vars = {"cycles": a.cycles, **extra}
    if a.rate:
        test_vars["rate"] = a.rate
    walls = {}
    walls["smooth"] = cyclic(out / "cyclic_smooth", prep, a.np, a.build, test_vars, "cyclic test, smooth plates ",
                             engine=a.engine)
    if not a.no_friction:
        walls["friction"] = cyclic(out / "cyclic_friction", prep, a.np, a.build, {**test_vars, **FRICTION_CASE},
                                   "cyclic test, plate friction 0.2 ", engine=a.engine)

    runs = {k: an.Run.load(out / f"cyclic_{k}") for k in walls}
    figs = {
        "fig5_force_chains": figures.force_chains(runs["smooth"], out / "fig5_force_chains.png"),
        "fig6_displacements": figures.displacement_vectors(runs["smooth"], out / "fig6_displacements.png"),
        "fig7_tension_strain": figures.tension_strain(runs["smooth"], out / "fig7_tension_strain.png"),
        "fig8_soil_stress": figures.soil_stresses(runs["smooth"], out / "fig8_soil_stress.png"),
        "fig9_12_hysteresis": figures.hysteresis(
            [("smooth plates (Fig. 9)", runs["smooth"])] +
            ([("plate-bag friction 0.2 (Fig. 12)", runs["friction"])] if "friction" in runs else []),
            out / "fig9_12_hysteresis.png"),
        "area_strain": figures.area_strain(runs["smooth"], out / "area_strain.png"),
    }
    total = time.monotonic() - t0
    machine = f"{platform.node()}, {os.cpu_count()} cores"
    report = write_report(out / "report.md", prep, runs, walls, figs, soil_strength(), np_ranks=a.np,
                          wall_total=total, machine=machine, variables=test_vars, engine=a.engine)
    print(f"\nreport:  {report}")
    for name, path in figs.items():
        print(f"figure:  {path}")
    print(f"runs:    {out}  (total wall time {total / 60:.1f} min at {a.np} ranks)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

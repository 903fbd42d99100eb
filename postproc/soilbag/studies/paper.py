"""The paper's cyclic soilbag test, end to end (the main job, `make run`), for the
paper's bag or any other the generator makes (`--B 0.3 --H 0.12`, ...).

1. geometry (soilbag.io.generator: the data file and its scene description) and
   sample preparation (decks/sample_prep),
   regenerated with the next seed while the prepared sample's contact fabric
   is more anisotropic than the paper's acceptance criterion (|F_xx - F_yy| /
   mean < 5 %, paper §3.3), at most `tries` times;
2. the cyclic test (decks/soilbag_cyclic) with smooth plates (Fig. 9) and with
   plate-bag friction 0.2 (Fig. 12);
3. figures, a report comparing the runs with the paper's formulas and the
   machine-readable summary.json (soilbag.presentation.post: the same as
   `python3 -m soilbag post runs/main` afterwards).

    python3 -m soilbag run --np 2 --out runs/main
    make run RUN_ARGS="--B 0.3 --H 0.12 --out runs/b03"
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

from ..analysis.prep import PrepSummary, summarize
from ..io.runner import ROOT, DeckError, run_deck, variables_from_pairs
from ..model.calibration import soil_strength
from ..presentation.post import MAIN_FILE, post_main
from ..presentation.progress import Progress

DECKS = ROOT / "decks"
PHASES = {0: "-", 1: "preload", 2: "loading", 3: "hold at peak", 4: "unloading", 5: "hold at trough", 6: "done"}
ANISOTROPY_LIMIT = 0.05
FRICTION_CASE = {"mu_bw": 0.2, "kt_bw": 9.9e5}   # paper Fig. 12; kt: docs/fix_wall_servo.md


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
            geometry_args: list[str] = ()) -> Prepared:
    """Generates (soilbag.io.generator with `geometry_args`) and prepares samples from
    `seed` on until one passes the fabric criterion (at most `tries`)."""
    rejected = []
    start = time.monotonic()
    for attempt in range(tries):
        s = seed + attempt
        folder = out / f"prep_seed{s}"
        folder.mkdir(parents=True, exist_ok=True)
        gen = subprocess.run([sys.executable, "-m", "soilbag", "generate", "--out", str(folder / "bag.data"),
                              "--seed", str(s), *geometry_args],
                             capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT / "postproc")})
        if gen.returncode != 0:
            raise SystemExit(f"the generator failed (exit {gen.returncode}):\n{gen.stderr.strip()}")
        first = []

        def parse(v, first=first):
            if not first:
                first.append(v[0])
            done = v[0] - first[0]
            return min(done / 4.0e5, 0.99), f"seed {s}: step {int(done)}, force ratio {v[3]:.1e}, p_soil {v[4]:.0f} Pa"
        prog = Progress(parse, label="sample preparation ")
        res = run_deck(DECKS / "sample_prep" / "in.sample_prep", folder, np=np_ranks, build=build, check=False,
                       timeout=3600, variables={"libdir": DECKS / "lib", "out": folder, **extra}, on_line=prog.feed)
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


def cyclic(folder: Path, prep: Prepared, np_ranks: int, build: str | None, variables: dict, label: str) -> float:
    folder.mkdir(parents=True, exist_ok=True)

    def parse(v):
        c, ph, pr, target, strain = int(v[1]), int(v[2]), v[3], v[4], v[6]
        return pr, (f"cycle {c}, {PHASES.get(ph, ph)}, target {target / 1e3:.1f} kN/m, strain {strain:.3f}")
    prog = Progress(parse, label=label)
    res = run_deck(DECKS / "soilbag_cyclic" / "in.soilbag_cyclic", folder, np=np_ranks, build=build, check=False,
                   timeout=7200, on_line=prog.feed,
                   variables={"libdir": DECKS / "lib", "out": folder, "scenedir": prep.folder, **variables})
    prog.close()
    if res.returncode != 0:
        _fail(res, f"cyclic test ({label.strip()})")
    return res.wall_time


# the generator's options that the main job passes on (soilbag.io.generator --help)
GENERATOR_OPTIONS = [("--B", float, "bag width (centreline), m (default: the paper's 0.40)"),
                     ("--H", float, "bag height (centreline), m (default: the paper's 0.10)"),
                     ("--d-bag", float, "bag particle diameter, m (0.005)"),
                     ("--n-bag", int, "bag particles per bag (default: the paper's spacing ratio)"),
                     ("--count", int, "soil disks per bag (479)"),
                     ("--d-min", float, "smallest soil diameter before scaling, m (0.004)"),
                     ("--d-max", float, "largest soil diameter before scaling, m (0.016)"),
                     ("--porosity", float, "target 2D porosity of the soil in the bag (0.18)"),
                     ("--bags", int, "bags stacked vertically, touching (1)"),
                     ("--materials", str, "contact and bond parameters include (decks/lib/materials_paper.in)")]


def split_variables(extra: dict[str, str]) -> tuple[dict, dict]:
    """--var NAME VALUE given to the main job: to the decks that declare NAME
    (the preparation, the cyclic test or both); SystemExit when neither does."""
    from ..io.decks import read_deck
    prep_names = set(read_deck(DECKS / "sample_prep" / "in.sample_prep", {"libdir": DECKS / "lib"}).declared)
    test_names = set(read_deck(DECKS / "soilbag_cyclic" / "in.soilbag_cyclic", {"libdir": DECKS / "lib"}).declared)
    geometry = {"B", "H", "d_bag", "yc", "nbags"}
    bad = [n for n in extra if n in geometry]
    if bad:
        raise SystemExit(f"--var {bad[0]}: the geometry comes from the generator, give --{bad[0].replace('_', '-')} "
                         "instead (python3 -m soilbag run --help)")
    unknown = [n for n in extra if n not in prep_names | test_names]
    if unknown:
        raise SystemExit(f"--var {unknown[0]}: neither decks/sample_prep nor decks/soilbag_cyclic (nor their "
                         "includes) declare it; their variables are listed in the deck headers")
    return ({k: v for k, v in extra.items() if k in prep_names}, {k: v for k, v in extra.items() if k in test_names})


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--np", type=int, default=2, help="MPI ranks (default 2)")
    p.add_argument("--out", default=str(ROOT / "runs" / "main"), help="output folder")
    p.add_argument("--build", default=None, help="build folder holding liggghts-soilbag")
    p.add_argument("--seed", type=int, default=1, help="first seed of the sample generator")
    p.add_argument("--tries", type=int, default=5, help="samples to try for the fabric criterion")
    p.add_argument("--cycles", type=int, default=3)
    p.add_argument("--rate", type=float, default=None, help="loading rate, N/s per metre (deck default)")
    p.add_argument("--no-friction", action="store_true", help="skip the plate-friction case (Fig. 12)")
    p.add_argument("--var", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"),
                   help="deck variable, given to the deck(s) that declare it (e.g. --var dt 1e-6, --var mu_ss 0.3); "
                        "each name once")
    g = p.add_argument_group("the sample (soilbag.io.generator; the decks take the geometry from its scene)")
    for flag, typ, what in GENERATOR_OPTIONS:
        g.add_argument(flag, type=typ, default=None, help=what)
    a = p.parse_args(argv)
    out = Path(a.out).resolve()
    try:
        extra = variables_from_pairs(a.var, "--var")
    except DeckError as e:
        p.error(str(e))
    prep_vars, test_extra = split_variables(extra)
    geometry_args = []
    for flag, _, _ in GENERATOR_OPTIONS:
        value = getattr(a, flag[2:].replace("-", "_"))
        if value is not None:
            geometry_args += [flag, str(value)]
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    command = "python3 -m soilbag run " + " ".join(sys.argv[1:] if argv is None else argv)

    prep = prepare(out, a.seed, a.np, a.build, a.tries, prep_vars, geometry_args)
    test_vars = {"cycles": a.cycles, **test_extra}
    if a.rate:
        test_vars["rate"] = a.rate
    walls = {"sample preparation": prep.wall_time}
    cases = {"smooth": "cyclic_smooth"}
    walls["smooth"] = cyclic(out / "cyclic_smooth", prep, a.np, a.build, test_vars, "cyclic test, smooth plates ")
    if not a.no_friction:
        friction = {**test_vars, **{k: v for k, v in FRICTION_CASE.items() if k not in test_extra}}
        cases["friction"] = "cyclic_friction"
        walls["friction"] = cyclic(out / "cyclic_friction", prep, a.np, a.build, friction,
                                   f"cyclic test, plate friction {friction['mu_bw']} ")
    total = time.monotonic() - t0
    main_record = {"kind": "soilbag main job", "command": command, "date": time.strftime("%Y-%m-%d %H:%M"),
                   "machine": f"{platform.node()}, {os.cpu_count()} cores", "np": a.np,
                   "generator_args": geometry_args, "test_variables": {k: str(v) for k, v in test_vars.items()},
                   "prep": {"folder": prep.folder.name, "seed": prep.seed, "rejected": prep.rejected},
                   "cases": cases, "walls": walls, "wall_total_s": total}
    (out / MAIN_FILE).write_text(json.dumps(main_record, indent=1) + "\n")
    paths = post_main(out, soil_strength())
    print(f"\n{'report:':<20} {paths['report']}")
    for name, path in paths.items():
        if name != "report":
            print(f"{name + ':':<20} {path}")
    print(f"runs:    {out}  (total wall time {total / 60:.1f} min at {a.np} ranks)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

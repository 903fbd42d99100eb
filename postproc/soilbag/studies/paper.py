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
import shutil
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from ..analysis.prep import PrepSummary, summarize
from ..io.options import (Parser, check_build, existing_file, folder_to_write, fraction, guarded,
                          nonnegative_int, positive_float, positive_int)
from ..io.runner import ENGINES, ROOT, DeckError, run_deck, variables_from_pairs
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


STATE_FILE = "run_state.json"
STATE_FORMAT = "soilbag main job restart points 1"


@dataclass
class RunState:
    """The restart points of a job (the main job; the biaxial study), in
    <out>/run_state.json: the options that define the results and the blocks
    finished (the main job: the accepted sample and the cyclic cases).  Each save
    writes a temporary file and renames it over the old one, so a kill in the
    middle of a save leaves the previous restart point intact."""
    path: Path | None
    data: dict

    @classmethod
    def open(cls, out: Path, options: dict, fresh: bool, kind: str = "main job",
             reuse_finished: bool = False) -> "RunState":
        fmt = f"soilbag {kind} restart points 1"
        path = out / STATE_FILE
        if path.exists() and not fresh:
            try:
                data = json.loads(path.read_text())
            except json.JSONDecodeError as e:
                raise SystemExit(f"{path}: not readable as JSON ({e}): remove it, or give --fresh to start again")
            if data.get("format") != fmt:
                raise SystemExit(f"{path}: not a restart point of the {kind} (format {data.get('format')!r}): "
                                 "give --fresh to start again")
            if data.get("finished") and reuse_finished and data.get("options") == options:
                print(f"{out}: holds a finished {kind} with these options: its runs are kept and its results "
                      "written again (--fresh runs it again)")
                data["finished"] = False
            elif data.get("finished"):
                print(f"{out}: holds a finished {kind}; running it again")
                data = {}
            elif data.get("options") != options:
                diff = sorted(k for k in set(options) | set(data.get("options", {}))
                              if options.get(k) != data.get("options", {}).get(k))
                raise SystemExit(f"{out} holds an interrupted {kind} started with other options ({', '.join(diff)} "
                                 "differ): run it again with the same options to continue it, give --fresh to "
                                 "start again, or choose another --out")
            else:
                done = [k for k in ("prep",) if k in data] + list(data.get("cases", {})) + list(data.get("tests", {}))
                print(f"continuing the interrupted {kind} in {out} from its restart point "
                      f"({', '.join(done) if done else 'nothing finished yet'})")
                data["resumed"] = data.get("resumed", 0) + 1
        else:
            data = {}
        state = cls(path, data or {"format": fmt, "options": options})
        state.save()
        return state

    def save(self, **changes) -> None:
        with _SAVE_LOCK:            # cases that run side by side save from their threads
            self.data.update(changes)
            if self.path is None:
                return
            tmp = self.path.with_name(self.path.name + ".tmp")
            with open(tmp, "w") as f:
                f.write(json.dumps(self.data, indent=1) + "\n")
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, self.path)


_SAVE_LOCK = threading.Lock()


class _Lines:
    """A stream for a Progress among several at once: never a terminal (one line per
    step of progress instead of a line redrawn in place), one writer at a time."""
    lock = threading.Lock()

    def __init__(self, stream=sys.stdout):
        self.stream = stream

    def isatty(self) -> bool:
        return False

    def write(self, text: str) -> None:
        with self.lock:
            self.stream.write(text)

    def flush(self) -> None:
        self.stream.flush()


def _fail(result, what: str) -> None:
    msg = "\n".join(result.errors()) or result.output[-3000:]
    raise SystemExit(f"{what} failed (exit {result.returncode}):\n{msg}")


# the engine of this job's decks (--engine; the run records name it too)
ENGINE = {"name": "liggghts"}


def prepare(out: Path, seed: int, np_ranks: int, build: str | None, tries: int, extra: dict,
            geometry_args: list[str] = (), state: "RunState | None" = None) -> Prepared:
    """Generates (soilbag.io.generator with `geometry_args`) and prepares samples from
    `seed` on until one passes the fabric criterion (at most `tries`).  With a
    `state`, each finished attempt is a restart point: a run started again after
    a kill skips the samples already judged and the accepted one."""
    state = state or RunState(None, {})
    rejected = [tuple(r) for r in state.data.get("prep_rejected", [])]
    done = state.data.get("prep")
    if done is not None:
        folder = out / done["folder"]
        print(f"sample of seed {done['seed']}: prepared before (restart point in {state.path.name}), kept")
        return Prepared(folder, done["seed"], summarize(folder), rejected, done["wall_time"])
    start = time.monotonic() - state.data.get("prep_wall", 0.0)
    for attempt in range(len(rejected), tries):
        s = seed + attempt
        folder = out / f"prep_seed{s}"
        if folder.exists():
            shutil.rmtree(folder)        # a sample interrupted half-way: made again from the start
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
                       engine=ENGINE["name"],
                       timeout=3600, variables={"libdir": DECKS / "lib", "out": folder, **extra}, on_line=prog.feed)
        prog.close()
        if res.returncode != 0:
            _fail(res, "sample preparation")
        summary = summarize(folder)
        accepted = abs(summary.anisotropy) < ANISOTROPY_LIMIT
        if accepted:
            print(f"sample of seed {s}: fabric anisotropy {summary.anisotropy:+.1%}, accepted")
        elif attempt + 1 < tries:
            print(f"sample of seed {s}: fabric anisotropy {summary.anisotropy:+.1%} > {ANISOTROPY_LIMIT:.0%}, "
                  "regenerating with the next seed")
        else:
            print(f"sample of seed {s}: fabric anisotropy {summary.anisotropy:+.1%} > {ANISOTROPY_LIMIT:.0%}; "
                  f"no sample within {ANISOTROPY_LIMIT:.0%} in {tries} tries: using the last one")
        if not accepted:
            rejected.append((s, summary.anisotropy))
        wall = time.monotonic() - start
        if accepted or attempt + 1 == tries:
            state.save(prep={"folder": folder.name, "seed": s, "wall_time": wall},
                       prep_rejected=rejected[:-1] if not accepted else rejected)
            return Prepared(folder, s, summary, rejected[:-1] if not accepted else rejected, wall)
        state.save(prep_rejected=rejected, prep_wall=wall)
    raise AssertionError("unreachable")


def cyclic(folder: Path, prep: Prepared, np_ranks: int, build: str | None, variables: dict, label: str,
           state: RunState | None = None, case: str = "", stream=None) -> float:
    """One cyclic test in `folder`; with a `state`, a case finished before (a restart
    point) is kept, and one interrupted half-way is run again from its start
    (its folder emptied first, so no output of the interrupted run remains)."""
    finished = (state.data.get("cases", {}) if state else {}).get(case)
    if finished is not None and (folder / "cyclic.txt").exists():
        print(f"{label.strip()}: finished before (restart point), kept")
        return finished
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True, exist_ok=True)

    def parse(v):
        c, ph, pr, target, strain = int(v[1]), int(v[2]), v[3], v[4], v[6]
        return pr, (f"cycle {c}, {PHASES.get(ph, ph)}, target {target / 1e3:.1f} kN/m, strain {strain:.3f}")
    prog = Progress(parse, label=label, stream=stream or sys.stdout)
    res = run_deck(DECKS / "soilbag_cyclic" / "in.soilbag_cyclic", folder, np=np_ranks, build=build, check=False,
                   engine=ENGINE["name"],
                   timeout=7200, on_line=prog.feed,
                   variables={"libdir": DECKS / "lib", "out": folder, "scenedir": prep.folder, **variables})
    prog.close()
    if res.returncode != 0:
        _fail(res, f"cyclic test ({label.strip()})")
    if state is not None:
        state.save(cases={**state.data.get("cases", {}), case: res.wall_time})
    return res.wall_time


# the generator's options that the main job passes on (soilbag.io.generator --help)
GENERATOR_OPTIONS = [("--B", positive_float, "bag width (centreline), m (default: the paper's 0.40)"),
                     ("--H", positive_float, "bag height (centreline), m (default: the paper's 0.10)"),
                     ("--d-bag", positive_float, "bag particle diameter, m (0.005)"),
                     ("--n-bag", positive_int, "bag particles per bag (default: the paper's spacing ratio)"),
                     ("--count", positive_int, "soil disks per bag (479)"),
                     ("--d-min", positive_float, "smallest soil diameter before scaling, m (0.004)"),
                     ("--d-max", positive_float, "largest soil diameter before scaling, m (0.016)"),
                     ("--porosity", fraction, "target 2D porosity of the soil in the bag (0.18)"),
                     ("--bags", positive_int, "bags stacked vertically, touching (1)"),
                     ("--materials", existing_file, "contact and bond parameters include (decks/lib/materials_paper.in)")]


PREP_DECK = DECKS / "sample_prep" / "in.sample_prep"
TEST_DECK = DECKS / "soilbag_cyclic" / "in.soilbag_cyclic"


def side_by_side(choice: str, np_ranks: int, ncases: int) -> bool:
    """Whether the cyclic cases run at the same time, each on np/ncases ranks:
    `yes` when the ranks divide among the cases, `auto` likewise (the cases are
    independent and their cost is not divided evenly by more ranks: two cases at 1
    rank each on 2 cores beat them one after the other at 2 ranks), never `no`."""
    if choice == "no" or ncases < 2:
        return False
    fits = np_ranks % ncases == 0
    if choice == "yes" and not fits:
        raise SystemExit(f"--side-by-side yes: {np_ranks} rank(s) do not divide among {ncases} cases; "
                         f"give --np {ncases * max(1, np_ranks // ncases)}")
    return fits


def split_variables(extra: dict[str, str], materials: str | os.PathLike | None = None) -> tuple[dict, dict]:
    """--var NAME VALUE given to the main job: to the decks that declare NAME
    (the preparation, the cyclic test or both, with their includes: the scene's
    materials include is `materials`, the generator's default unless given);
    SystemExit when neither does."""
    from ..io.decks import read_deck
    from ..io.generator import MATERIALS
    given = {"libdir": DECKS / "lib", "scene_materials": Path(materials or MATERIALS).resolve()}
    prep_names = set(read_deck(PREP_DECK, given).declared)
    test_names = set(read_deck(TEST_DECK, given).declared)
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


def option_errors(a, geometry_args: list[str], prep_vars: dict, test_vars: dict) -> list[str]:
    """Everything the main job can check before it starts: the generator's options
    (soilbag.io.generator.option_errors) and the decks' range checks
    (decks/lib/check_vars.sh rules in their headers) on the variables it will give them."""
    from ..io import generator
    from ..io.decks import range_errors
    g = generator.parser().parse_args([*geometry_args, "--out", str(Path(a.out) / "prep_seed0" / "bag.data")])
    errors = generator.option_errors(g)
    lib = {"libdir": DECKS / "lib", "scene_materials": Path(a.materials or generator.MATERIALS).resolve()}
    errors += [e for e in range_errors(PREP_DECK, {**lib, **prep_vars})]
    errors += [e for e in range_errors(TEST_DECK, {**lib, **test_vars})]
    return errors


def main(argv: list[str] | None = None) -> int:
    p = Parser(prog="python3 -m soilbag run", description=__doc__,
               formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--np", type=positive_int, default=2, help="MPI ranks (default 2)")
    p.add_argument("--out", type=folder_to_write, default=str(ROOT / "runs" / "main"), help="output folder")
    p.add_argument("--build", default=None, help="build folder holding liggghts-soilbag (and lmp-soilbag)")
    p.add_argument("--engine", choices=ENGINES, default="liggghts",
                   help="the engine that runs the decks: liggghts (liggghts-soilbag, default) or lammps (lmp-soilbag)")
    p.add_argument("--seed", type=nonnegative_int, default=1, help="first seed of the sample generator")
    p.add_argument("--tries", type=positive_int, default=5, help="samples to try for the fabric criterion")
    p.add_argument("--cycles", type=positive_int, default=3)
    p.add_argument("--rate", type=positive_float, default=None, help="loading rate, N/s per metre (deck default)")
    p.add_argument("--no-friction", action="store_true", help="skip the plate-friction case (Fig. 12)")
    p.add_argument("--side-by-side", choices=("auto", "yes", "no"), default="auto",
                   help="run the two cyclic cases at the same time, each on half the ranks (auto: when --np is "
                        "even and both cases run; docs/paper_test.md has the measured gain)")
    p.add_argument("--fresh", action="store_true",
                   help="start again from scratch: ignore the restart points of an interrupted run in --out")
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
        prep_vars, test_extra = split_variables(extra, a.materials)
    except DeckError as e:
        p.error(str(e))
    except SystemExit as e:
        p.error(str(e))
    geometry_args = []
    for flag, _, _ in GENERATOR_OPTIONS:
        value = getattr(a, flag[2:].replace("-", "_"))
        if value is not None:
            geometry_args += [flag, str(value)]
    test_vars = {"cycles": a.cycles, **test_extra}
    if a.rate:
        test_vars["rate"] = a.rate
    friction = {**test_vars, **{k: v for k, v in FRICTION_CASE.items() if k not in test_extra}}
    errors = option_errors(a, geometry_args, prep_vars, test_vars)
    if errors:
        p.error("; ".join(errors))
    check_build(p, a.build, a.engine)
    ENGINE["name"] = a.engine
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    command = "python3 -m soilbag run " + " ".join(sys.argv[1:] if argv is None else argv)

    # restart points: the options that define the results (not --build, --out, --fresh)
    options = {"np": a.np, "engine": a.engine, "seed": a.seed, "tries": a.tries, "no_friction": a.no_friction,
               "side_by_side": a.side_by_side,
               "generator_args": geometry_args, "prep_variables": {k: str(v) for k, v in prep_vars.items()},
               "test_variables": {k: str(v) for k, v in test_vars.items()}}
    state = RunState.open(out, options, a.fresh)
    prep = prepare(out, a.seed, a.np, a.build, a.tries, prep_vars, geometry_args, state)
    walls = {"sample preparation": prep.wall_time}
    cases = {"smooth": "cyclic_smooth"}
    runs = [("smooth", test_vars, "cyclic test, smooth plates ")]
    if not a.no_friction:
        cases["friction"] = "cyclic_friction"
        runs.append(("friction", friction, f"cyclic test, plate friction {friction['mu_bw']} "))
    together = side_by_side(a.side_by_side, a.np, len(runs))
    case_np = a.np // len(runs) if together else a.np
    if together:
        print(f"the {len(runs)} cyclic cases side by side, {case_np} rank(s) each (--side-by-side {a.side_by_side})")
        with ThreadPoolExecutor(max_workers=len(runs)) as pool:
            futures = {name: pool.submit(cyclic, out / cases[name], prep, case_np, a.build, v, label, state, name,
                                         _Lines()) for name, v, label in runs}
            for name, fut in futures.items():
                walls[name] = fut.result()
    else:
        for name, v, label in runs:
            walls[name] = cyclic(out / cases[name], prep, a.np, a.build, v, label, state, name)
    total = time.monotonic() - t0
    if state.data.get("resumed"):
        total = sum(walls.values())     # the blocks' own wall times, over the sessions
    main_record = {"kind": "soilbag main job", "command": command, "date": time.strftime("%Y-%m-%d %H:%M"),
                   "machine": f"{platform.node()}, {os.cpu_count()} cores", "np": a.np, "engine": a.engine,
                   "generator_args": geometry_args, "test_variables": {k: str(v) for k, v in test_vars.items()},
                   "prep": {"folder": prep.folder.name, "seed": prep.seed, "rejected": prep.rejected},
                   "cases": cases, "walls": walls, "wall_total_s": total, "side_by_side": together,
                   "case_np": case_np,
                   "resumed": state.data.get("resumed", 0)}
    (out / MAIN_FILE).write_text(json.dumps(main_record, indent=1) + "\n")
    paths = post_main(out, soil_strength())
    print(f"\n{'report:':<20} {paths['report']}")
    for name, path in paths.items():
        if name != "report":
            print(f"{name + ':':<20} {path}")
    state.save(finished=True)
    print(f"runs:    {out}  (total wall time {total / 60:.1f} min at {a.np} ranks)")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main, prog="python3 -m soilbag run"))

"""Bad input to the package's styles, as users make it (issue 12): every case
stops with a message that names the style, the fix ID, the keyword or variable
and the value (or, where the run may go on, warns saying exactly what is
reset), at 1 and 2 ranks where the ranks matter; none exits 0 in silence,
crashes or hangs.

Classes: non-finite numbers in every numeric keyword class; integers that
would wrap; variables that evaluate to NaN or inf during a run; the run-time
guard (fix check/finite) catching a NaN or inf injected mid-run; duplicate and
conflicting definitions; restart files read with other IDs, motions or walls;
damaged and truncated restart files; chains whose atoms were renumbered or
deleted.  Each case is its own engine run; the runs of a table go 4 at a time
(they mostly wait for MPI start-up).
"""
from __future__ import annotations

import struct
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from conftest import run
from soilbag.io.runner import engine_available
from wall_servo_helpers import failures_of

MAGIC = 1936681324.0                   # src_fix/core/restart_record.h: kRecordMagic
STYLE = {"damping/cundall": 1, "wall/servo": 2, "bag/chain": 3, "energy/balance": 4}
MAXINT = 2147483647
WRAP = "4294967297"                    # 2^32 + 1: 1 once cast to a 32-bit int


@dataclass(frozen=True)
class Case:
    """One bad input: `deck` with `variables`; the first ERROR line (or, with
    `warning`, some WARNING line of a run that succeeds) must contain every
    string of `expect`; `ranks` the rank counts it runs at."""
    name: str
    deck: str
    variables: dict
    expect: tuple
    ranks: tuple = (1,)
    warning: bool = False
    files: dict = field(default_factory=dict)   # name -> bytes, written into the run folder first


def case(name, deck, expect, ranks=(1,), warning=False, files=None, **variables):
    return Case(name, deck, variables, (expect,) if isinstance(expect, str) else tuple(expect), ranks, warning,
                files or {})


def outcome(c: Case, np_: int, folder: Path, engine: str = "liggghts") -> str | None:
    """None if the case behaves, else one line saying how it did not."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in c.files.items():
        (folder / name).write_bytes(data)
    label = f"{c.name} [{np_} rank(s)]" + ("" if engine == "liggghts" else f" [{engine}]")
    try:
        res = run(c.deck, folder, np=np_, check=False, timeout=60, engine=engine, **c.variables)
    except subprocess.TimeoutExpired:
        return f"{label}: hung (no exit within 60 s)"
    text = res.output
    if res.returncode < 0 or "exited on signal" in text or "Segmentation fault" in text:
        return f"{label}: crashed (exit {res.returncode})"
    if c.warning:
        if res.returncode != 0:
            return f"{label}: expected a warning and a finished run, got exit {res.returncode}: {res.errors()[:1]}"
        lines = [w for w in res.warnings() if all(e in w for e in c.expect)]
        return None if lines else f"{label}: no warning with {c.expect!r}; warnings: {res.warnings()}"
    if res.returncode == 0:
        return f"{label}: exited 0, expected an error with {c.expect!r}"
    errors = res.errors()
    if not errors:
        return f"{label}: failed without an ERROR line: {text[-500:]!r}"
    return None if all(e in errors[0] for e in c.expect) else f"{label}: expected {c.expect!r}, got {errors[0]!r}"


def check_all(cases, tmp_path: Path, engine: str = "liggghts"):
    runs = [(c, n) for c in cases for n in c.ranks]
    names = [c.name for c in cases]
    assert len(names) == len(set(names)), "case names must be unique"
    bad = failures_of([(c, n, tmp_path / f"{k}_np{n}") for k, (c, n) in enumerate(runs)],
                      lambda c, n, folder: outcome(c, n, folder, engine))
    print(f"{len(cases)} cases, {len(runs)} runs, {len(runs) - len(bad)} as expected")
    assert not bad, "\n".join(bad)


# --------------------------------------------------------------------------------------
# Non-finite numbers: every numeric keyword class of every style (parse time)

W = "wall_servo_errors.in"
WP = "y 0.04 below kn 1e6 servo program max 1000"
WS = "y 0.04 below kn 1e6 servo target v_f"
B = "bag_chain_errors.in"
CHAIN = "1e8 1e7 chain ids 1 2 open"
SCENE = "bad_input_scene.in"


def fin(style_id, key, value):
    return f"{style_id}: {key} must be a finite number, got '{value}'"


NON_FINITE = [
    case("wall position inf", W, fin("Fix wall/servo w", "position", "inf"), args="y inf below kn 1e6 fixed"),
    case("wall kn nan", W, fin("Fix wall/servo w", "kn", "nan"), args="y 0.04 below kn nan fixed"),
    case("wall kt inf", W, fin("Fix wall/servo w", "kt", "inf"), args="y 0.04 below kn 1e6 kt inf fixed"),
    case("wall mu -nan", W, fin("Fix wall/servo w", "mu", "-nan"), args="y 0.04 below kn 1e6 mu -nan fixed"),
    case("wall beta overflow", W, fin("Fix wall/servo w", "beta", "1e999"), args="y 0.04 below kn 1e6 beta 1e999 fixed"),
    case("wall type kn inf", W, fin("Fix wall/servo w", "kn for type 2", "inf"),
         args="y 0.04 below kn 1e6 type 2 kn inf fixed"),
    case("wall alpha nan", W, fin("Fix wall/servo w", "alpha", "nan"), args=WS + " alpha nan"),
    case("wall vmax inf", W, fin("Fix wall/servo w", "vmax", "inf"), args=WS + " vmax inf"),
    case("wall approach infinity", W, fin("Fix wall/servo w", "approach", "infinity"), args=WS + " approach infinity"),
    case("wall length inf", W, fin("Fix wall/servo w", "length", "inf"), args="y 0.04 below kn 1e6 fixed length inf"),
    case("wall program max inf", W, fin("Fix wall/servo w", "max", "inf"),
         args="y 0.04 below kn 1e6 servo program max inf"),
    case("wall program min -inf", W, fin("Fix wall/servo w", "min", "-inf"), args=WP + " min -inf"),
    case("wall program preload nan", W, fin("Fix wall/servo w", "preload", "nan"), args=WP + " preload nan"),
    case("wall program rate nan", W, fin("Fix wall/servo w", "rate", "nan"), args=WP + " rate nan"),
    case("wall program smooth inf", W, fin("Fix wall/servo w", "smooth", "inf"), args=WP + " smooth inf"),
    case("wall program hold_peak nan", W, fin("Fix wall/servo w", "hold_peak", "nan"), args=WP + " hold_peak nan"),
    case("wall program hold_trough inf", W, fin("Fix wall/servo w", "hold_trough", "inf"),
         args=WP + " hold_trough inf"),
    case("wall program hold_preload NaN", W, fin("Fix wall/servo w", "hold_preload", "NaN"),
         args=WP + " hold_preload NaN"),
    case("wall program tolerance inf", W, fin("Fix wall/servo w", "tolerance", "inf"), args=WP + " tolerance inf"),
    case("wall program eq_ratio nan", W, fin("Fix wall/servo w", "eq_ratio", "nan"), args=WP + " eq_ratio nan"),
    case("wall program eq_speed inf", W, fin("Fix wall/servo w", "eq_speed", "inf"), args=WP + " eq_speed inf"),
    case("wall program eq_max nan", W, fin("Fix wall/servo w", "eq_max", "nan"),
         args=WP + " eq_ratio 1e-5 eq_max nan"),
    case("wall fix_modify alpha inf", W, fin("Fix wall/servo w", "alpha", "inf"), args=WS,
         extra="fix_modify w alpha inf"),
    case("damping gamma_l nan", "damping_errors.in", fin("Fix damping/cundall d", "gamma_l", "nan"), args="nan 0.3"),
    case("damping gamma_a inf", "damping_errors.in", fin("Fix damping/cundall d", "gamma_a", "inf"), args="0.3 inf"),
    case("damping scale ratio inf", "damping_errors.in",
         "Fix damping/cundall d: keyword 'scale': ratio for type 1 must be a finite number >= 0, got 'inf'",
         args="0.3 0.3 scale 1 inf"),
    case("bag kn inf", B, fin("Fix bag/chain bag", "kn", "inf"), args="inf 1e7 chain ids 1 2 open"),
    case("bag ks nan", B, fin("Fix bag/chain bag", "ks", "nan"), args="1e8 nan chain ids 1 2 open"),
    case("bag lambda inf", B, fin("Fix bag/chain bag", "keyword 'lambda'", "inf"), args=CHAIN + " lambda inf"),
    case("bag thickness nan", B, fin("Fix bag/chain bag", "keyword 'thickness'", "nan"), args=CHAIN + " thickness nan"),
    case("bag strength sigma_c inf", B, fin("Fix bag/chain bag", "keyword 'strength sigma_c'", "inf"),
         args=CHAIN + " strength inf 1e6"),
    case("bag strength tau_c nan", B, fin("Fix bag/chain bag", "keyword 'strength tau_c'", "nan"),
         args=CHAIN + " strength 1e6 nan"),
    case("bag strength none none", B, "Fix bag/chain bag: keyword 'strength none none' gives no strength: drop the "
         "keyword for unbreakable bonds", args=CHAIN + " strength none none"),
    case("bag damping inf", B, fin("Fix bag/chain bag", "keyword 'damping'", "inf"), args=CHAIN + " damping inf"),
    case("bag dtcheck nan", B, "Fix bag/chain bag: keyword 'dtcheck' needs a fraction in (0,1] or 'off', got 'nan'",
         args=CHAIN + " dtcheck nan"),
    case("bag chain length inf", B, fin("Fix bag/chain bag", "chain 1: length", "inf"), args=CHAIN + " length inf"),
    case("bag leak_stretch nan", B, fin("Fix bag/chain bag", "keyword 'leak_stretch'", "nan"),
         args=CHAIN + " leak 10 none leak_stretch nan"),
    case("stress volume inf", "stress_errors.in",
         "Fix stress/region s: keyword 'volume': the volume of region 'r1' must be a finite number > 0 or v_name, "
         "got 'inf'", args="1 r1 volume r1 inf"),
    case("stress volume nan", "stress_errors.in",
         "Fix stress/region s: keyword 'volume': the volume of region 'r1' must be a finite number > 0 or v_name, "
         "got 'nan'", args="1 r1 volume r1 nan"),
    case("timestep fraction nan", SCENE, fin("Fix timestep/critical t", "keyword 'fraction'", "nan"),
         c1="fix t all timestep/critical fraction nan"),
    case("timestep warn inf", SCENE, fin("Fix timestep/critical t", "keyword 'warn'", "inf"),
         c1="fix t all timestep/critical warn inf"),
    case("timestep reach inf", SCENE, fin("Fix timestep/critical t", "keyword 'reach'", "inf"),
         c1="fix t all timestep/critical reach inf"),
]

# --------------------------------------------------------------------------------------
# Integers that would wrap (2^32 + 1 as an int is 1)

WRAPS = [
    case("wall cycles 2^32+1", W, f"Fix wall/servo w: cycles must be <= {MAXINT}, got {WRAP}", args=WP + f" cycles {WRAP}"),
    case("wall cycles beyond long", W, f"Fix wall/servo w: cycles must be <= {MAXINT}, got 99999999999999999999",
         args=WP + " cycles 99999999999999999999"),
    case("wall stages 2^32+1", W, f"Fix wall/servo w: stages must be <= {MAXINT}, got {WRAP}",
         args=WP + f" eq_ratio 1e-5 eq_max 1 stages {WRAP}"),
    case("wall eq_every 2^32+1", W, f"Fix wall/servo w: eq_every must be <= {MAXINT}, got {WRAP}",
         args=WP + f" eq_ratio 1e-5 eq_max 1 eq_every {WRAP}"),
    case("wall type 2^32+1", W, f"Fix wall/servo w: keyword 'type': atom type must be an integer in 1..2, got '{WRAP}'",
         args=f"y 0.04 below kn 1e6 type {WRAP} kn 1e6 fixed"),
    case("damping scale type 2^32+1", "damping_errors.in",
         f"Fix damping/cundall d: keyword 'scale': atom type must be an integer in 1..2, got '{WRAP}'",
         args=f"0.3 0.3 scale {WRAP} 0.5"),
    case("bag local 2^32+1", B, f"Fix bag/chain bag: keyword 'local' must be <= {MAXINT}, got {WRAP}",
         args=CHAIN + f" local {WRAP}"),
    case("bag leak 2^32+1", B, f"Fix bag/chain bag: keyword 'leak' must be <= {MAXINT}, got {WRAP}",
         args=CHAIN + f" leak {WRAP} none leak_stretch 0.1"),
    case("bag chain ID 2^32+1", B, f"Fix bag/chain bag: chain 1: atom ID {WRAP} is beyond the largest atom ID {MAXINT}",
         args=f"1e8 1e7 chain ids {WRAP} 1 open"),
    case("stress N 2^32+1", "stress_errors.in", f"Fix stress/region s: N must be <= {MAXINT}, got {WRAP}",
         args=f"{WRAP} r1"),
    case("stress Nevery 2^32+1", "stress_errors.in",
         f"Fix stress/region s: keyword 'average': Nevery must be <= {MAXINT}, got {WRAP}",
         args=f"10 r1 average {WRAP} 2"),
    case("stress Nrepeat 2^32+1", "stress_errors.in",
         f"Fix stress/region s: keyword 'average': Nrepeat must be <= {MAXINT}, got {WRAP}",
         args=f"10 r1 average 2 {WRAP}"),
    case("timestep every 2^32+1", SCENE, f"Fix timestep/critical t: keyword 'every' must be <= {MAXINT}, got {WRAP}",
         c1=f"fix t all timestep/critical every {WRAP}"),
]

# --------------------------------------------------------------------------------------
# Variables that become NaN or inf during a run (from step 5; `at 0`: from the start)

R12 = (1, 2)
VARIABLES = [
    case("wall velocity variable nan", SCENE,
         "Fix wall/servo w: variable 'nan' for motion 'velocity' gives nan at step 5 (must be a finite number)",
         ranks=R12, c1="fix w all wall/servo y 0.3 below kn 1e6 velocity v_nan"),
    case("wall position variable inf", SCENE,
         "Fix wall/servo w: variable 'inf' for motion 'position' gives inf at step 5 (must be a finite number)",
         ranks=R12, c1="fix w all wall/servo y 0 above kn 1e6 position v_inf"),
    case("servo target variable nan", SCENE,
         "Fix wall/servo w: variable 'nan' for motion 'servo target' gives nan at step 5 (must be a finite number)",
         ranks=R12, c1="fix w all wall/servo y 0.3 below kn 1e6 servo target v_nan"),
    case("servo target variable inf", SCENE,
         "Fix wall/servo w: variable 'inf' for motion 'servo target' gives inf at step 5 (must be a finite number)",
         ranks=R12, c1="fix w all wall/servo y 0.3 below kn 1e6 servo target v_inf"),
    case("damping scale variable nan", SCENE,
         ("Fix damping/cundall d: variable 'nanatom' for keyword 'scale' gives nan for atom ID ",
          "at step 5 (must be a finite number)"), ranks=R12, c1="fix d all damping/cundall 0.3 0.3 scale v_nanatom"),
    case("stress volume variable nan", SCENE,
         "Fix stress/region s: variable 'nan' for the volume of region 'r1' gives nan at step 0 (must be a finite "
         "number > 0)", ranks=R12, at=0, c1="fix s all stress/region 1 r1 volume r1 v_nan"),
    case("stress volume variable inf", SCENE,
         "Fix stress/region s: variable 'inf' for the volume of region 'r1' gives inf at step 0 (must be a finite "
         "number > 0)", ranks=R12, at=0, c1="fix s all stress/region 1 r1 volume r1 v_inf"),
]

# --------------------------------------------------------------------------------------
# The run-time guard: a NaN or inf injected mid-run (fix addforce), on the atom of
# rank 0 (atom 1) and of rank 1 (atom 2 at 2 ranks)

GUARD = "fix finite all check/finite"
GUARDS = [
    case("guard nan force atom 1", SCENE,
         "Fix check/finite finite: atom ID 1 (type 1) has a non-finite velocity and force at step 5, at the end of "
         "the step: position (0.25, 0.1, 0), velocity (nan, 0, 0), force (nan, 0, 0)",
         ranks=R12, c1=GUARD, c2="fix inj one addforce v_nan 0 0"),
    case("guard nan force atom 2", SCENE,
         "Fix check/finite finite: atom ID 2 (type 2) has a non-finite velocity and force at step 5, at the end of "
         "the step: position (0.75, 0.1, 0), velocity (0, nan, 0), force (0, nan, 0)",
         ranks=R12, c1=GUARD, c2="fix inj two addforce 0 v_nan 0"),
    case("guard inf force", SCENE,
         "Fix check/finite finite: atom ID 2 (type 2) has a non-finite velocity and force at step 5, at the end of "
         "the step: position (0.75, 0.1, 0), velocity (inf, 0, 0), force (inf, 0, 0)",
         ranks=R12, c1=GUARD, c2="fix inj two addforce v_inf 0 0"),
    case("guard nan velocity before the run", SCENE,
         "Fix check/finite finite: atom ID 1 (type 1) has a non-finite velocity at step 0, before the run (a value "
         "set between runs)", ranks=R12, at=0, c1=GUARD, c2="velocity one set v_nan 0 0"),
    case("guard on a group", SCENE,
         "Fix check/finite finite: atom ID 2 (type 2) has a non-finite velocity and force at step 5",
         ranks=R12, c1="fix finite two check/finite", c2="fix inj two addforce v_nan 0 0"),
    case("guard arguments", SCENE,
         "Fix check/finite finite: takes no arguments after the style name ('fix ID group check/finite'), got "
         "'every'", c1=GUARD + " every 10"),
]

# --------------------------------------------------------------------------------------
# Duplicate and conflicting definitions

EB = "energy_balance_errors.in"
DUPLICATES = [
    case("two bag/chain on the same atoms", B,
         "Fix bag/chain bag2: atom ID 1 is in chain 1 of this fix and in chain 1 of fix bag/chain bag; a particle "
         "may belong to one chain of one fix bag/chain only (two fixes on the same atoms bond them twice)",
         extra="fix bag2 all bag/chain 1e8 1e7 chain ids 2 1 open"),
    case("energy/balance with a wall twice", EB,
         "Fix energy/balance eb: keyword 'wall': fix 'floor' is given twice (its work would be booked twice)",
         args="wall floor wall floor"),
    case("two timestep/critical", SCENE,
         "Fix timestep/critical t2: fix timestep/critical t1 is already defined; one fix timestep/critical per "
         "scene", c1="fix t1 all timestep/critical", c2="fix t2 two timestep/critical"),
    case("two damping/cundall on one atom", SCENE,
         "Fix damping/cundall d2: atom ID 2 is also damped by fix damping/cundall d1: a particle may be damped by "
         "one fix damping/cundall only", ranks=R12,
         c1="fix d1 all damping/cundall 0.3 0.3", c2="fix d2 two damping/cundall 0.1 0.1"),
    case("stress region outside the box", SCENE,
         "Fix stress/region s: region 'out' lies outside the box along x (region 1.5..2, box 0..1): it holds no "
         "particle and its volume would be negative", c1="fix s all stress/region 1 out"),
    case("stress region across the box edge", SCENE,
         "Fix stress/region s: region 'half' (style sphere) reaches outside the box along x (region 0.85..1.05, "
         "box 0..1): its volume would count space that no particle can fill", c1="fix s all stress/region 1 half"),
    case("stress volume larger than the box", SCENE,
         "Fix stress/region s: keyword 'volume': the volume 0.6 of region 'r1' is larger than the box's 0.5 "
         "(2D: area x 1 m)", c1="fix s all stress/region 1 r1 volume r1 0.6"),
    case("negative pair stiffness for timestep/critical", SCENE,
         "Fix timestep/critical t: fix property/global kn holds -1 for types 1-1 (must be a finite number >= 0)",
         kn11=-1, c1="fix t all timestep/critical"),
    case("negative pair stiffness for energy/balance", SCENE,
         "Fix energy/balance eb: fix property/global kn holds -1 for types 1-1 (must be a finite number >= 0)",
         kn11=-1, c1="fix eb all energy/balance"),
]

# --------------------------------------------------------------------------------------
# Chains whose atoms were renumbered (delete_atoms ... compress yes gives new IDs by
# rank: at 1 rank the ring's IDs happen to survive, at 2 they do not) or deleted

RING = "bad_input_ring.in"
COMPRESS = "delete_atoms group first compress yes"
RENUMBERED = [
    case("renumbered before the fix (group all)", RING,
         ("consecutive in the chain, are", "so they are not neighbours: were atoms renumbered (delete_atoms ... "
          "compress yes) or deleted after the chain's IDs were chosen?"), ranks=(2,), before=COMPRESS),
    case("renumbered before the fix (group bag)", RING,
         ("is not in group 'bag' (if atoms were deleted with 'delete_atoms ... compress yes' after the chain's IDs "
          "were chosen, the IDs now name other particles)",), ranks=(2,), before=COMPRESS, group="bag"),
    case("renumbered after the fix", RING,
         "Fix bag/chain bag: the atoms were renumbered since the fix was defined (delete_atoms ... compress yes "
         "gives new IDs)", ranks=(2,), after=COMPRESS),
    case("chain atom deleted after the fix", RING,
         "Fix bag/chain bag: atom ID 5 of a chain no longer exists (deleted, e.g. by delete_atoms, or lost: left "
         "the box); the bag cannot continue without it", ranks=R12, after="delete_atoms group ring5 compress no"),
]


# The keywords of the structures (issue 15): the footing's extent, the bonds' reference lengths
# from a file, the per-chain table
STRUCTURES = [
    case("wall extent lo = hi", W, "Fix wall/servo w: extent needs lo < hi, got 0.1 0.1",
         args="y 0.04 below kn 1e6 fixed extent 0.1 0.1"),
    case("wall extent hi inf", W, fin("Fix wall/servo w", "extent hi", "inf"),
         args="y 0.04 below kn 1e6 fixed extent -0.1 inf"),
    case("wall extent one value", W, "Fix wall/servo w: keyword 'extent' needs two values: lo hi (m)",
         args="y 0.04 below kn 1e6 fixed extent 0.1"),
    case("bag lengths no file", B, "Fix bag/chain bag: keyword 'lengths': cannot read the reference lengths file "
         "'nosuch.r0'", args=CHAIN + " lengths nosuch.r0"),
    case("bag lengths count", B, ("Fix bag/chain bag: keyword 'lengths': the file 'two.r0' gives 2 reference "
         "length(s), but the chains have 1 bonds",), args=CHAIN + " lengths two.r0",
         files={"two.r0": b"# r0\n0.005\n0.005\n"}),
    case("bag lengths negative", B, "Fix bag/chain bag: keyword 'lengths': reference lengths file 'neg.r0', line 2: "
         "'-0.005' is not a finite length > 0", args=CHAIN + " lengths neg.r0", files={"neg.r0": b"# r0\n-0.005\n"}),
    case("bag lengths nan", B, "line 1: 'nan' is not a finite length > 0", args=CHAIN + " lengths nan.r0",
         files={"nan.r0": b"nan\n"}),
    case("bag length and lengths", B, "Fix bag/chain bag: chain 1 has 'length' and keyword 'lengths' gives every "
         "bond's: give one", args="1e8 1e7 chain ids 1 2 open length 0.005 lengths one.r0",
         files={"one.r0": b"0.005\n"}),
    case("bag chains_file 0", B, ("Fix bag/chain bag", "keyword 'chains_file'", "0"), args=CHAIN + " chains_file 0 c.txt"),
    case("bag chains_file unwritable", B, "Fix bag/chain bag: keyword 'chains_file': cannot open "
         "'/nonexistent/c.txt' for writing", args=CHAIN + " chains_file 100 /nonexistent/c.txt", ranks=(1, 2)),
]


TABLES = {"non-finite numbers": NON_FINITE, "integer wrap": WRAPS, "variables": VARIABLES, "guard": GUARDS,
          "duplicates and conflicts": DUPLICATES, "renumbered chains": RENUMBERED, "structures": STRUCTURES}


def test_every_bad_input_stops_with_its_message(tmp_path, restart_file):
    """All tables in one pool of runs (the suite's wall time), each case judged
    alone; the summary lists the cases and runs of every class."""
    tables = dict(TABLES, **{"restart files": restart_cases(restart_file)})
    for name, cases in tables.items():
        print(f"{name}: {len(cases)} cases, {sum(len(c.ranks) for c in cases)} runs")
    check_all([c for cases in tables.values() for c in cases], tmp_path)


# The tables whose decks run in both engines (the style decks and bad_input_scene.in), through
# LAMMPS: the styles parse and check in shared code, and the same message must come out of
# LAMMPS' error path, at 1 and 2 ranks where the case says.  Left out: the cases of LIGGGHTS-only
# style (fix energy/balance) and of LIGGGHTS' words.
LAMMPS_TABLES = ("non-finite numbers", "integer wrap", "variables", "guard")
LAMMPS_DECK_DEFAULTS = {B: {"comm": "comm_modify cutoff 0.02 vel yes"}}
LIGGGHTS_ONLY_WORDS = ("energy/balance", "property/global", "communicate")


def lammps_cases():
    out = []
    for table in LAMMPS_TABLES:
        for c in TABLES[table]:
            text = " ".join(str(v) for v in c.variables.values())
            if any(w in text for w in LIGGGHTS_ONLY_WORDS):
                continue
            out.append(Case(c.name, c.deck, {**LAMMPS_DECK_DEFAULTS.get(c.deck, {}), **c.variables}, c.expect,
                            c.ranks, c.warning, c.files))
    return out


def test_every_bad_input_of_the_shared_decks_stops_with_its_message_in_lammps(tmp_path):
    if not engine_available("lammps"):
        pytest.skip("lammps driver not built")
    cases = lammps_cases()
    assert len(cases) > 60
    check_all(cases, tmp_path, engine="lammps")


def test_renumbering_that_keeps_the_ring_ids_runs_on(tmp_path):
    """At 1 rank delete_atoms ... compress yes of a soil atom gives the ring its
    old IDs back (new IDs follow the local order): nothing is wrong and the bag
    runs on, with its bonds intact (no false alarm)."""
    res = run(RING, tmp_path, np=1, after=COMPRESS, check=False, timeout=60)
    assert res.returncode == 0, res.errors()


# --------------------------------------------------------------------------------------
# Restart files: read with other IDs, motions, walls; damaged; truncated

RST = "bad_input_restart.in"


@pytest.fixture(scope="module")
def restart_file(tmp_path_factory) -> bytes:
    """The state of the scene of bad_input_restart.in after 200 steps, written at 2 ranks."""
    folder = tmp_path_factory.mktemp("restart_writer")
    run(RST, folder, np=2, timeout=120)
    return (folder / "state.restart").read_bytes()


def record_offset(data: bytes, style: str, nth: int = 0) -> int:
    """Offset of the nth global record of `style` (its header's magic)."""
    head = struct.pack("<2d", MAGIC, STYLE[style])
    at = -1
    for _ in range(nth + 1):
        at = data.find(head, at + 1)
        assert at >= 0, f"no record {nth} of {style}"
    return at


def peratom_offset(data: bytes, style: str) -> int:
    """Offset of the first per-atom record tag of `style` (version 1)."""
    at = data.find(struct.pack("<d", MAGIC + 64 * STYLE[style] + 1))
    assert at >= 0, f"no per-atom record of {style}"
    return at


def patched(data: bytes, at: int, new: bytes) -> bytes:
    return data[:at] + new + data[at + len(new):]


def restart_cases(data: bytes) -> list[Case]:
    read = dict(read=1)
    bag = record_offset(data, "bag/chain")
    floor = record_offset(data, "wall/servo", 0)
    eb = record_offset(data, "energy/balance")
    damp = record_offset(data, "damping/cundall")
    flipped = bytearray(data)
    flipped[damp + 8 * 5 + 3] ^= 0x40                                   # a byte of the damping record's payload
    bag_atom = peratom_offset(data, "bag/chain")
    wall_atom = peratom_offset(data, "wall/servo")
    wall_atom_last = data.rfind(struct.pack("<d", MAGIC + 64 * STYLE["wall/servo"] + 1)) + 8
    damaged = {
        "payload": bytes(flipped),
        "magic": patched(data, bag, struct.pack("<d", 1.0)),
        "version": patched(data, floor + 16, struct.pack("<d", 7.0)),
        "count": patched(data, eb + 24, struct.pack("<d", 1000.0)),
        "bond index": patched(data, bag_atom + 16, struct.pack("<d", 99.0)),   # [tag, used, index ...]
        "wall tag": patched(data, wall_atom, struct.pack("<d", 3.0)),
    }

    def with_file(name, expect, blob, ranks=R12, **v):
        return case(name, RST, expect, ranks=ranks, files={"state.restart": blob}, **read, **v)

    def warn(name, expect, **v):
        return case(name, RST, expect, warning=True, files={"state.restart": data}, **read, **v)

    return [
        with_file("restart: bag under another ID",
                  "Fix bag/chain bag2: the restart file holds the bond state (reference lengths, shear forces and "
                  "moments, broken bonds) of fix bag/chain 'bag', none for 'bag2': with this ID the bonds would "
                  "restart unloaded at their current lengths; define the fix with ID 'bag' to continue the bag",
                  data, bag_id="bag2"),
        warn("restart: wall under another ID",
             "Fix wall/servo plate: the restart file holds the state of fix wall/servo 'floor', 'top', none for "
             "'plate'; this wall starts from its command (at 0.0598, at rest, the load program from its start, no "
             "tangential contact history", top_id="plate", eb_walls="wall floor wall plate"),
        warn("restart: damping under another ID",
             "Fix damping/cundall damp2: the restart file holds the dissipated energy of fix damping/cundall 'damp', "
             "none for 'damp2'; f_damp2 counts the dissipated energy from zero", damp_id="damp2"),
        warn("restart: energy/balance under another ID",
             "Fix energy/balance eb2: the restart file holds the accumulated terms of fix energy/balance 'eb', none "
             "for 'eb2'; the dissipation and wall work terms of f_eb2 count from zero", eb_id="eb2"),
        warn("restart: energy/balance with other walls",
             "Fix energy/balance eb: the restart file's wall work was booked for other walls than this fix's; the "
             "wall work (f_eb[7]) counts from zero, the dissipation terms continue", eb_walls="wall top"),
        warn("restart: servo wall continued as a fixed one",
             ("Fix wall/servo top: the restart file holds a wall moved by 'servo target', this fix has motion "
              "'fixed': the position ", " and the tangential contact histories continue; the wall's velocity, the "
              "servo's last target and the load program's state are reset"), top_motion="fixed"),
        warn("restart: wall on another axis",
             "Fix wall/servo top: the restart file holds a wall normal to y with the particles below it, this fix a "
             "wall normal to x with them below: nothing is restored (the wall starts at 0.09 from its command",
             top_args="x 0.09 below"),
        warn("restart: fixed wall at another position",
             "Fix wall/servo floor: the wall continues at the restart file's position -0.0598, not at its command's "
             "-0.07", floor_args="y -0.07 above"),
        warn("restart: a fix not defined again",
             "Fix check/finite finite: the restart file holds the state of fix damping/cundall 'damp', and no fix of "
             "that style and ID is defined at this first run: that state is not continued",
             damp=0),
        warn("restart: another style under the ID",
             "Fix damping/cundall top: the restart file holds the state of a fix wall/servo with this ID, not of a "
             "fix damping/cundall", damp_id="top", top_id="plate", eb_walls="wall floor wall plate"),
        with_file("damaged: damping payload byte", "Fix damping/cundall damp: the restart file's record of this fix "
                  "is damaged: its checksum does not match its values", damaged["payload"]),
        with_file("damaged: bag record header", "Fix bag/chain bag: the restart file's record of this fix does not "
                  "start with the package's record header (written by an older version of the package, or "
                  "damaged)", damaged["magic"]),
        with_file("damaged: wall record version", "Fix wall/servo floor: the restart file's record of this fix is in "
                  "format version 7; this build reads versions 1 and 2", damaged["version"]),
        with_file("damaged: energy record count", ("Fix energy/balance eb: the restart file's record of this fix "
                  "declares 1000 values but holds", "(truncated or damaged)"), damaged["count"]),
        with_file("damaged: bag per-atom bond index", ("Fix bag/chain bag: the restart file's per-atom record of atom "
                  "ID ", " is not bag/chain bond state of format version 1 for this atom"), damaged["bond index"]),
        with_file("damaged: wall per-atom tag", ("Fix wall/servo floor: the restart file's per-atom record of atom "
                  "ID ", " is not a wall/servo record of format version 1"), damaged["wall tag"]),
        # cut and damaged files: check_restart before read_restart (the engine's own read_restart crashes, hangs
        # at 2 ranks, or reads some of these without complaint: docs/check_restart.md), at 1 and 2 ranks
        with_file("truncated in the fix records", ("check_restart: state.restart is not a complete LIGGGHTS 3.8 "
                  "restart file", f"fix record 'eb' (energy/balance) declares"), data[:eb + 20]),
        with_file("truncated in the first atoms", (f"is not a complete LIGGGHTS 3.8 restart file ({len(data) // 3} "
                  "bytes): at byte ", "the atom chunk of processor 0 of 2 declares"), data[:len(data) // 3]),
        with_file("truncated in the last atom", ("the atom chunk of processor 1 of 2 declares", "the file is "
                  "truncated or the length damaged"), data[:wall_atom_last]),
        with_file("truncated in the header", "at byte 98: expected a header flag (4 bytes), but the file ends at "
                  "byte 100: it is truncated", data[:100]),
        with_file("restart: empty file", "at byte 0: expected a restart file, found an empty file", b""),
        with_file("restart: LAMMPS magic in front", "found LAMMPS' magic string 'LammpS RestartT' (written by LAMMPS; "
                  "LIGGGHTS cannot read it)", b"LammpS RestartT\0" + data),
        with_file("restart: version string damaged", "at byte 8: expected the version string of a LIGGGHTS restart "
                  "file ('Version LIGGGHTS...'), found 'Version liggghts", patched(data, 8, b"Version liggghts")),
        with_file("restart: bigint size", "expected the header field BIGINT of this build's engine, 8 bytes, found 4 "
                  "(written by an engine built with other integer sizes)",
                  patched(data, data.find(struct.pack("<2i", 3, 8), 8) + 4, struct.pack("<i", 4))),
        with_file("restart: garbage appended", f"at byte {len(data)}: expected the end of the file after the last "
                  "atom chunk, found 7 more bytes (appended or damaged)", data + b"garbage"),
    ]




def fnv1a(data: bytes) -> float:
    """src_fix/core/restart_record.cpp: record_checksum."""
    h = 2166136261
    for b in data:
        h = ((h ^ b) * 16777619) & 0xFFFFFFFF
    return float(h)


def as_version_1(data: bytes) -> bytes:
    """The restart file with both wall/servo records rewritten in format version 1
    (before the equilibrium control): 10 values, header and checksum to match."""
    for nth in (0, 1):
        at = record_offset(data, "wall/servo", nth)
        version, count = struct.unpack_from("<2d", data, at + 16)
        assert (version, count) == (2.0, 19.0)
        payload = data[at + 40:at + 40 + 80]
        data = patched(data, at + 16, struct.pack("<3d", 1.0, 10.0, fnv1a(payload)))
    return data


def test_restart_record_of_format_version_1_still_reads(tmp_path, restart_file):
    """A wall/servo record of format version 1 (written before the equilibrium
    control) continues the walls exactly as the version-2 record it was cut from,
    without a restart message."""
    outputs = {}
    for name, blob in (("v2", restart_file), ("v1", as_version_1(restart_file))):
        folder = tmp_path / name
        folder.mkdir()
        (folder / "state.restart").write_bytes(blob)
        res = run(RST, folder, np=2, read=1, steps=200, timeout=120)
        assert not [w for w in res.warnings() if "restart file" in w], res.warnings()
        outputs[name] = [line for line in res.output.splitlines() if line.split()[:1] and
                         line.split()[0].isdigit() and len(line.split()) == 5]
    assert len(outputs["v2"]) >= 3 and outputs["v1"] == outputs["v2"]


def test_restart_read_back_as_written_draws_no_restart_message(tmp_path, restart_file):
    """The same fixes, IDs, motions and walls: every record is restored and no
    restart warning is printed (the checks raise no false alarm)."""
    (tmp_path / "state.restart").write_bytes(restart_file)
    res = run(RST, tmp_path, np=2, read=1, timeout=120)
    assert not [w for w in res.warnings() if "restart file holds" in w or "restart file's" in w], res.warnings()
    restored = {(w[1], w[5]) for w in (line.split() for line in res.output.splitlines()) if w[:1] == ["Resetting"]}
    ours = {("global", f) for f in ("bag", "floor", "top", "eb", "damp")} | {("per-atom", f) for f in ("bag", "floor", "top")}
    assert ours <= restored, restored

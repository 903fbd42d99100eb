"""Bad variables of the shipped decks (issue 12, item 4), as users give them: each
deck stops in its header, before any run, with one ERROR line per bad value naming
the deck, the variable, its value and the allowed range (decks/lib/check_vars.sh),
at 1 and 2 ranks (the verdict is read on rank 0 and every rank quits: no hang).
The first ERROR line must be the whole expected message.  Each case is one engine
run that stops in the header (well under a second of work); 4 at a time.

The values that LIGGGHTS' own `if` cannot judge (inf, nan, 0.1x: "Invalid
Boolean syntax in if command", naming nothing) are among them."""
from __future__ import annotations

import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest

from soilbag.io import generator
from soilbag.io.runner import ROOT, run_deck
from wall_servo_helpers import failures_of

DECKS = ROOT / "decks"
LIB = DECKS / "lib"


@dataclass(frozen=True)
class DeckCase:
    name: str
    deck: str                  # folder/in.file under decks/
    variables: dict
    expect: str                # the first ERROR line, after "ERROR: "
    ranks: tuple = (1,)
    scene: bool = False        # the deck needs the generated scene (scenedir) and a restart/data file
    more: tuple = ()           # further ERROR lines that must follow (several bad values)


def c(name, deck, expect, ranks=(1,), scene=False, more=(), **variables):
    return DeckCase(name, deck, variables, expect, ranks, scene, more)


def must(deck, var, value, allowed):
    return f"{deck}: variable {var} = {value}, but it must be {allowed}"


CYC, PREP, THR = "soilbag_cyclic/in.soilbag_cyclic", "sample_prep/in.sample_prep", "extreme/in.threshold"
BAG, DAMP = "bag_demo/in.bag_demo", "damping_demo/in.damping_demo"
SERVO, STRESS, BIAX = "servo_compression/in.servo_compression", "stress_region/in.stress_region", "biaxial/in.biaxial"
FAIL = "soilbag_failure/in.soilbag_failure"
R12 = (1, 2)

CASES = [
    # the cyclic test (scene of the fixture: B 0.2 m, H 0.06 m; fmax default 60 kPa x B = 12000 N/m)
    c("cyclic cycles 0", CYC, must("soilbag_cyclic", "cycles", "0", "an integer >= 1"), R12, True, cycles=0),
    c("cyclic cycles wraps", CYC, must("soilbag_cyclic", "cycles", "4294967297",
                                       "an integer >= 1 and within 32 bits (-2147483648 .. 2147483647)"),
      scene=True, cycles=4294967297),
    c("cyclic cycles 2.5", CYC, must("soilbag_cyclic", "cycles", "2.5", "an integer >= 1"), scene=True, cycles=2.5),
    c("cyclic rate inf", CYC, must("soilbag_cyclic", "rate", "inf", "a finite number > 0"), R12, True, rate="inf"),
    c("cyclic rate negative", CYC, must("soilbag_cyclic", "rate", "-2e4", "a finite number > 0"), scene=True,
      rate="-2e4"),
    c("cyclic alpha nan", CYC, must("soilbag_cyclic", "alpha", "nan", "a finite number >= 0 and < 1"), scene=True,
      alpha="nan"),
    c("cyclic fmin above fmax", CYC, must("soilbag_cyclic", "fmin", "30000", "a finite number >= 0 and < fmax = 12000"),
      scene=True, fmin=30000),
    c("cyclic preload above fmax", CYC,
      must("soilbag_cyclic", "preload", "5e4", "a finite number >= 0 and <= fmax = 12000"), scene=True, preload="5e4"),
    c("cyclic every not dividing the block", CYC,
      must("soilbag_cyclic", "every", "3000", "an integer >= 10 and a divisor of 10000 and a multiple of 10"),
      scene=True, every=3000),
    c("cyclic every 0", CYC,
      must("soilbag_cyclic", "every", "0", "an integer >= 10 and a divisor of 10000 and a multiple of 10"),
      scene=True, every=0),
    c("cyclic r_dom beyond the bag", CYC, must("soilbag_cyclic", "r_dom", "0.05", "a finite number > 0 and < H/2 = 0.03"),
      scene=True, r_dom=0.05),
    c("cyclic snapshots 2", CYC, must("soilbag_cyclic", "snapshots", "2", "one of 0, 1"), scene=True, snapshots=2),
    c("cyclic restart missing", CYC, must("soilbag_cyclic", "restart", "no/such.restart",
                                          "an existing, readable file"), R12, True, restart="no/such.restart"),
    c("cyclic eq_ratio 1", CYC, must("soilbag_cyclic", "eq_ratio", "1", "a finite number >= 0 and < 1"), scene=True,
      eq_ratio=1),
    c("cyclic eq_ratio nan", CYC, must("soilbag_cyclic", "eq_ratio", "nan", "a finite number >= 0 and < 1"), R12, True,
      eq_ratio="nan"),
    c("cyclic eq_rate negative", CYC, must("soilbag_cyclic", "eq_rate", "-1e-3", "a finite number >= 0"), scene=True,
      eq_rate="-1e-3"),
    c("cyclic eq_every 0", CYC, must("soilbag_cyclic", "eq_every", "0", "an integer >= 1"), scene=True, eq_every=0),
    c("cyclic eq_max inf", CYC, must("soilbag_cyclic", "eq_max", "inf", "a finite number > 0"), scene=True,
      eq_max="inf"),
    c("cyclic eq_stages 1.5", CYC, must("soilbag_cyclic", "eq_stages", "1.5", "an integer >= 1"), scene=True,
      eq_stages=1.5),
    c("cyclic increments shorter than smooth", CYC, "soilbag_cyclic: eq_stages = 4 load increments from fmin = 400 "
      "to fmax = 6000 N/m at rate = 1e6 N/s per m are shorter than the ramps smoothing smooth = 0.02 s: lower rate or "
      "eq_stages, or shorten smooth", R12, True, rate="1e6", fmin=400, fmax=6000, preload=400),
    c("cyclic strips 2", CYC, must("soilbag_cyclic", "strips", "2", "one of 0, 1"), scene=True, strips=2),
    c("cyclic restart_every negative", CYC, must("soilbag_cyclic", "restart_every", "-1", "an integer >= 0"),
      scene=True, restart_every=-1),
    c("cyclic resume not a restart point", CYC, "soilbag_cyclic: resume = no/such/resume.in: not a restart point of "
      "this deck (the file resume.in that a test with restart_every > 0 writes in its folder out)", R12, True,
      resume="no/such/resume.in"),
    c("cyclic dt negative", CYC, must("soilbag_cyclic", "dt", "-1e-6", "a finite number >= 0"), scene=True, dt="-1e-6"),
    # the includes' variables (decks/lib: materials, plates), checked where the deck includes them
    # (after reading the data file; the cyclic test's after its restart file)
    c("prep plate friction negative", PREP, must("sample_prep", "mu_bw", "-0.2", "a finite number >= 0"), R12, True,
      mu_bw=-0.2),
    c("prep soil friction negative", PREP, must("sample_prep", "mu_ss", "-0.3", "a finite number >= 0"),
      scene=True, mu_ss=-0.3),
    c("prep bond stiffness 0", PREP, must("sample_prep", "pb_kn", "0", "a finite number > 0"), scene=True, pb_kn=0),
    c("prep tension_only maybe", PREP, must("sample_prep", "bag_tension_only", "maybe", "one of yes, no"),
      scene=True, bag_tension_only="maybe"),
    c("cyclic two bad values", CYC, must("soilbag_cyclic", "cycles", "0", "an integer >= 1"), scene=True,
      more=(must("soilbag_cyclic", "vmax", "0", "a finite number > 0"),), cycles=0, vmax=0),
    # the preparation and the threshold deck
    c("prep tol 0", PREP, must("sample_prep", "tol", "0", "a finite number > 0"), R12, True, tol=0),
    c("prep f_rigid 0.4", PREP, must("sample_prep", "f_rigid", "0.4", "a finite number > 0.5 and <= 1"), scene=True,
      f_rigid=0.4),
    c("prep stages 0", PREP, must("sample_prep", "stages", "0", "an integer >= 1"), scene=True, stages=0),
    c("prep plate stiffness 0", PREP, must("sample_prep", "kn_bw", "0", "a finite number > 0"), scene=True, kn_bw=0),
    c("bag_demo soil friction inf", BAG, must("bag_demo", "mu_ss", "inf", "a finite number >= 0"), mu_ss="inf"),
    c("threshold steps below one output", THR, must("threshold", "steps", "100", "an integer >= 500"), scene=True,
      steps=100),
    # decks without a scene
    c("bag_demo H-sized soil", BAG, must("bag_demo", "soil_d", "0.06", "a finite number > 0 and < 0.05"), soil_d=0.06),
    c("bag_demo run shorter than one output", BAG, must("bag_demo", "steps", "200", "an integer >= 1000"),
      time=0.001),
    c("bag_demo time 0", BAG, must("bag_demo", "time", "0", "a finite number > 0"), R12, time=0),
    c("damping_demo alpha 1", DAMP, must("damping_demo", "alpha", "1", "a finite number >= 0 and < 1"), alpha=1),
    c("damping_demo rows 0", DAMP, must("damping_demo", "rows", "0", "an integer >= 1"), rows=0),
    c("servo_compression every beyond the block", SERVO,
      must("servo_compression", "every", "50000", "an integer >= 1 and <= 20000"), every=50000),
    c("servo_compression kn_soil 0.1x", SERVO, must("servo_compression", "kn_soil", "0.1x", "a finite number > 0"),
      R12, kn_soil="0.1x"),
    c("stress_region every beyond the run", STRESS,
      must("stress_region", "every", "9000", "an integer >= 1 and <= steps = 8000"), every=9000),
    c("stress_region rule", STRESS, must("stress_region", "rule", "center", "one of contact, centres, pfc"),
      rule="center"),
    # the failure test: the fabric strength is the user's (the paper gives none): missing is an error
    c("failure T_f missing", FAIL, must("soilbag_failure", "T_f", "none", "a finite number > 0"), R12, True),
    c("failure T_f inf", FAIL, must("soilbag_failure", "T_f", "inf", "a finite number > 0"), scene=True, T_f="inf"),
    c("failure eps_max 1", FAIL, must("soilbag_failure", "eps_max", "1", "a finite number > 0 and < 1"), scene=True,
      T_f=1000, eps_max=1),
    c("failure every not dividing the block", FAIL,
      must("soilbag_failure", "every", "3000", "an integer >= 1 and a divisor of 10000"), scene=True, T_f=1000,
      every=3000),
    # decks/soilbag_structure takes only an assembly of prepared bags (python3 -m soilbag assemble)
    c("structure on a generated bag", "soilbag_structure/in.soilbag_structure",
      "soilbag_structure: the scene {scene}/scene.json is not an assembly of prepared bags; make one with python3 -m "
      "soilbag assemble --from PREPARED_BAG ... (a generated sample is grown by decks/sample_prep first)", R12, True),
    c("biaxial sigma3 0", BIAX, must("biaxial", "sigma3", "0", "a finite number > 0"), R12, True, sigma3=0),
    c("biaxial every not dividing the block", BIAX,
      must("biaxial", "every", "300", "an integer and a divisor of block = 2000 and a divisor of stage_steps = 1000"),
      scene=True, every=300),
]


@pytest.fixture(scope="module")
def scene(tmp_path_factory) -> Path:
    """A small generated bag (B 0.2 m, H 0.06 m) with a stand-in restart file: the
    checks come before the deck reads it."""
    folder = tmp_path_factory.mktemp("scene")
    assert generator.main(["--out", str(folder / "bag.data"), "--B", "0.2", "--H", "0.06", "--count", "60"]) == 0
    (folder / "soil_packed.restart").write_text("stand-in: the checks stop the deck before read_restart\n")
    for name in ("biaxial.data", "biaxial.growth", "biaxial.walls"):
        (folder / name).write_text("stand-in\n")
    return folder


def outcome(case: DeckCase, np_: int, folder: Path, scene: Path) -> str | None:
    label = f"{case.name} [{np_} rank(s)]"
    variables = {"libdir": LIB, "out": folder, **case.variables}
    if case.scene and "biaxial" in case.deck:
        for key, name in (("data", "biaxial.data"), ("growth", "biaxial.growth"), ("wallfile", "biaxial.walls")):
            variables.setdefault(key, scene / name)
    elif case.scene:
        variables.setdefault("scenedir", scene)
    try:
        res = run_deck(DECKS / case.deck, folder, np=np_, variables=variables, check=False, timeout=60, record=False)
    except subprocess.TimeoutExpired:
        return f"{label}: hung (no exit within 60 s)"
    if res.returncode == 0:
        return f"{label}: exited 0, expected ERROR: {case.expect}"
    if "Loop time" in res.output:
        return f"{label}: stopped only after a run, not in the header"
    errors = [e for e in res.errors() if not e.startswith("ERROR on proc")]
    want = [f"ERROR: {e}".replace("{scene}", str(scene)) for e in (case.expect, *case.more)]
    return None if errors[:len(want)] == want else f"{label}: expected {want!r}, got {res.errors()!r}"


def test_every_bad_deck_variable_stops_the_deck_in_its_header(tmp_path, scene):
    names = [k.name for k in CASES]
    assert len(names) == len(set(names))
    runs = [(k, n, tmp_path / f"{i}_np{n}", scene) for i, k in enumerate(CASES) for n in k.ranks]
    bad = failures_of(runs, outcome)
    print(f"{len(CASES)} deck cases, {len(runs)} runs, {len(runs) - len(bad)} as expected")
    assert not bad, "\n".join(bad)


def test_good_values_pass_the_checks(tmp_path):
    """The shipped defaults and values at the edges of the ranges pass: the
    checks refuse nothing a deck can run (a short stress_region run to its end)."""
    res = run_deck(DECKS / STRESS, tmp_path, variables={"libdir": LIB, "out": tmp_path, "steps": 200, "every": 200,
                                                        "rdom": 0.05, "rule": "pfc"}, check=False, timeout=120)
    assert res.returncode == 0, res.errors()
    assert len((tmp_path / "stress.txt").read_text().splitlines()) == 2     # title + the row of step 200
    assert not list(tmp_path.glob(".check_vars_*")), "the verdict files remove themselves"


@pytest.mark.parametrize("name", ["stress_region rule", "damping_demo alpha 1", "servo_compression kn_soil 0.1x"])
def test_a_bad_variable_fails_the_run_in_lammps_too(tmp_path, scene, name):
    """LAMMPS' plain `quit` exits 0: the decks end with the driver's ${quit_error} (`quit 1`
    there), so a deck stopped on bad input fails in both engines (a script or a batch
    scheduler sees the failure)."""
    from soilbag.io.runner import engine_available
    if not engine_available("lammps"):
        pytest.skip("lammps driver not built (CMake found no LAMMPS: apt-get install lammps liblammps-dev libfmt-dev)")
    case = next(k for k in CASES if k.name == name)
    res = run_deck(DECKS / case.deck, tmp_path, np=1, variables={"libdir": LIB, "out": tmp_path, **case.variables},
                   check=False, timeout=60, record=False, engine="lammps")
    assert res.returncode != 0, f"{name}: exited 0 in LAMMPS"
    assert "Loop time" not in res.output
    assert res.errors()[0] == f"ERROR: {case.expect}"

"""Bad options and files given to the Python commands (issue 12, item 5): every
entry point of `python3 -m soilbag ...` (and bench/run_benchmarks.py) refuses them
before doing any work with one line on stderr, `prog: error: ...`, exit status 2,
no traceback; the readers raise an error naming the path and what they expected
(never an empty result).  In-process (each case a function call, no engine run);
one case through `python3 -m soilbag` as users call it."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from soilbag.__main__ import main as soilbag
from soilbag.io.readers import ReaderError, read_dump, read_table, read_thermo
from soilbag.io.runner import ROOT
from soilbag.io.scene import SceneError, load

CYC = str(ROOT / "decks/soilbag_cyclic/in.soilbag_cyclic")
BAG = str(ROOT / "decks/bag_demo/in.bag_demo")

# (name, argv of python3 -m soilbag, the message the one line must contain)
OPTIONS = [
    ("run --np 0", ["run", "--np", "0"], "run: error: argument --np: must be an integer >= 1, got 0"),
    ("ensemble seeds twice", ["ensemble", "--seeds", "1", "1"], "ensemble: error: --seeds: each seed once, got 1 1"),
    ("ensemble --seed for a job", ["ensemble", "--", "--seed", "3"], "error: --seed is the ensemble's own"),
    ("failure --aspect 0", ["failure", "--aspect", "0"], "argument --aspect: must be a finite number > 0, got 0"),
    ("failure --strengths nan", ["failure", "--strengths", "nan"], "argument --strengths: must be a finite number"),
    ("run --np -2", ["run", "--np", "-2"], "argument --np: must be an integer >= 1, got -2"),
    ("run --np two", ["run", "--np", "two"], "argument --np: expected an integer, got 'two'"),
    ("run --cycles 0", ["run", "--cycles", "0"], "argument --cycles: must be an integer >= 1, got 0"),
    ("run --cycles wraps", ["run", "--cycles", "4294967297"],
     "argument --cycles: 4294967297 does not fit in 32 bits (at most 2147483647)"),
    ("run --rate inf", ["run", "--rate", "inf"], "argument --rate: must be a finite number, got 'inf'"),
    ("run --rate 0", ["run", "--rate", "0"], "argument --rate: must be a finite number > 0, got 0"),
    ("run --tries 0", ["run", "--tries", "0"], "argument --tries: must be an integer >= 1, got 0"),
    ("run --seed -1", ["run", "--seed", "-1"], "argument --seed: must be an integer >= 0, got -1"),
    ("run --B nan", ["run", "--B", "nan"], "argument --B: must be a finite number, got 'nan'"),
    ("run --H -0.1", ["run", "--H", "-0.1"], "argument --H: must be a finite number > 0, got -0.1"),
    ("run B < H", ["run", "--B", "0.1", "--H", "0.2"], "--B 0.1 must be >= --H 0.2"),
    ("run --count 0", ["run", "--count", "0"], "argument --count: must be an integer >= 1, got 0"),
    ("run --porosity 1", ["run", "--porosity", "1"], "argument --porosity: must be a number > 0 and < 1, got 1"),
    ("run --materials missing", ["run", "--materials", "no/such.in"], "argument --materials: no/such.in: no such file"),
    ("run --out a file", ["run", "--out", str(ROOT / "README.md")], "is a file, expected an output folder"),
    ("run --build missing", ["run", "--build", "/no/such/build"],
     "--build /no/such/build: no such folder (the build folder holding liggghts-soilbag)"),
    ("run --var every 25", ["run", "--var", "every", "25"],
     "soilbag_cyclic: variable every = 25, but it must be an integer >= 10 and a divisor of 10000 and a multiple of 10"),
    ("run --var mu_ss -1", ["run", "--var", "mu_ss", "-1"],
     "sample_prep: variable mu_ss = -1, but it must be a finite number >= 0"),
    ("run --var mu_ss of the materials include", ["run", "--var", "mu_ss", "-1", "--materials",
                                                  str(ROOT / "decks/lib/materials_paper.in")],
     "sample_prep: variable mu_ss = -1, but it must be a finite number >= 0"),
    ("run --var tol nan", ["run", "--var", "tol", "nan"], "sample_prep: variable tol = nan, but it must be a finite "
                                                          "number > 0"),
    ("run --var fmin above fmax", ["run", "--var", "fmin", "900", "--var", "fmax", "800"],
     "soilbag_cyclic: variable fmin = 900, but it must be a finite number >= 0 and < fmax = 800"),
    ("generate --count 0", ["generate", "--out", "{tmp}/g/bag.data", "--count", "0"],
     "generate: error: --count must be an integer >= 1 (and < 2^31), got 0"),
    ("generate --count -3", ["generate", "--out", "{tmp}/g/bag.data", "--count", "-3"],
     "--count must be an integer >= 1 (and < 2^31), got -3"),
    ("generate --n-bag 2", ["generate", "--out", "{tmp}/g/bag.data", "--n-bag", "2"],
     "--n-bag must be an integer >= 3 (and < 2^31), got 2"),
    ("generate --d-min 0", ["generate", "--out", "{tmp}/g/bag.data", "--d-min", "0"],
     "--d-min must be a finite number > 0, got 0.0"),
    ("generate d-min > d-max", ["generate", "--out", "{tmp}/g/bag.data", "--d-min", "0.02"],
     "--d-min 0.02 must be <= --d-max 0.016"),
    ("generate --porosity -0.1", ["generate", "--out", "{tmp}/g/bag.data", "--porosity", "-0.1"],
     "--porosity must be a number > 0 and < 1, got -0.1"),
    ("generate --d-bag too large", ["generate", "--out", "{tmp}/g/bag.data", "--d-bag", "0.06"],
     "--d-bag 0.06 must be < H/2 = 0.05"),
    ("generate --aspect inf", ["generate", "--out", "{tmp}/g/bag.data", "--rectangle", "--aspect", "inf"],
     "--aspect must be a finite number > 0, got inf"),
    ("generate --out a folder", ["generate", "--out", "{tmp}"], "is a folder, expected the data file to write"),
    ("generate --seed -1", ["generate", "--out", "{tmp}/g/bag.data", "--seed", "-1"],
     "--seed must be an integer >= 0 (and < 2^31), got -1"),
    ("post missing folder", ["post", "{tmp}/nothing"], "post: error: argument folder: {tmp}/nothing: no such folder"),
    ("post a file", ["post", str(ROOT / "README.md")], "is a file, expected a folder"),
    ("post a folder without outputs", ["post", "{tmp}"], "post: error: {tmp}: no outputs to post-process"),
    ("compare one folder", ["compare", "{tmp}"], "compare: error: compare needs at least two run folders, got 1"),
    ("compare a missing folder", ["compare", "{tmp}", "{tmp}/nothing"], "argument folders: {tmp}/nothing: no such folder"),
    ("compare labels", ["compare", "{tmp}", "{tmp}", "--label", "a"],
     "--label given 1 time(s) for 2 folder(s): one label per folder"),
    ("deck missing", ["deck", "{tmp}/in.nothing"], "deck: error: argument deck: {tmp}/in.nothing: no such file"),
    ("deck -np 0", ["deck", BAG, "-np", "0"], "argument -np: must be an integer >= 1, got 0"),
    ("deck unknown variable", ["deck", BAG, "tim=0.1"], "no variable 'tim' in the deck or its includes"),
    ("deck bad value", ["deck", BAG, "time=0"], "bag_demo: variable time = 0, but it must be a finite number > 0"),
    ("deck not name=value", ["deck", BAG, "=3"], "variables are name=value, got =3"),
    ("deck --build missing", ["deck", BAG, "--build", "/no/such/build"], "--build /no/such/build: no such folder"),
    ("biaxial --np 0", ["biaxial", "--np", "0"], "biaxial: error: argument --np: must be an integer >= 1, got 0"),
    ("biaxial --sigma3 negative", ["biaxial", "--sigma3", "5e3", "-1"],
     "argument --sigma3: must be a finite number > 0, got -1"),
    ("biaxial --strain 1.5", ["biaxial", "--strain", "1.5"], "argument --strain: must be a number > 0 and < 1, got 1.5"),
    ("biaxial --count 0", ["biaxial", "--count", "0"], "argument --count: must be an integer >= 1, got 0"),
    ("biaxial --set unknown", ["biaxial", "--set", "evry=500"], "no variable 'evry' in the deck or its includes"),
    ("biaxial --set bad value", ["biaxial", "--set", "tol=-1"], "biaxial: variable tol = -1, but it must be a finite "
                                                                 "number > 0"),
    ("stability --np 0", ["stability", "--np", "0"], "stability: error: argument --np: must be an integer >= 1, got 0"),
    ("stability --build missing", ["stability", "--build", "/no/such/build"], "--build /no/such/build: no such folder"),
    ("study --jobs 0", ["study", "run", "--jobs", "0"], "study: error: argument --jobs: must be an integer >= 1, got 0"),
    ("study --only unknown", ["study", "report", "--only", "dt_0.3"], "--only dt_0.3: no such run in the plan (its "
                                                                      "runs: ref, base, "),
    ("study --build missing", ["study", "run", "--build", "/no/such/build"], "--build /no/such/build: no such folder"),
    ("study --part unknown", ["study", "run", "--part", "fast"], "argument --part: invalid choice: 'fast'"),
    ("study --quick quasistatic", ["study", "run", "--quick", "--part", "quasistatic"],
     "--quick checks the accuracy part's machinery only; it cannot be given with --part quasistatic"),
    ("study --only unknown quasistatic", ["study", "report", "--part", "quasistatic", "--only", "ref"],
     "--only ref: no such run in the plan (its runs: qs_ref, qs_today, "),
]


@pytest.mark.parametrize("name,argv,message", OPTIONS, ids=[o[0] for o in OPTIONS])
def test_a_bad_option_is_one_line_and_exit_2(tmp_path, capsys, name, argv, message):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    message = message.replace("{tmp}", str(tmp_path))
    before = sorted(tmp_path.rglob("*"))
    try:
        code = soilbag(argv)
    except SystemExit as e:
        code = e.code
    err = capsys.readouterr().err
    assert code == 2, (code, err)
    assert message in err, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert sorted(tmp_path.rglob("*")) == before, "the command did work before refusing"


def test_the_benchmarks_refuse_an_unknown_name(capsys):
    r = subprocess.run([sys.executable, str(ROOT / "bench/run_benchmarks.py"), "--only", "no_such_bench"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "--only no_such_bench: no such benchmark (the benchmarks: bag_chain_cost," in r.stderr


def test_as_users_call_it_no_traceback():
    r = subprocess.run([sys.executable, "-m", "soilbag", "run", "--np", "0"], capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr == ("python3 -m soilbag run: error: argument --np: must be an integer >= 1, got 0 "
                        "(--help lists the options)\n")


# ---- readers: the path and what was expected, never an empty result -----------------------

def test_readers_name_a_missing_path(tmp_path):
    for reader, what in ((read_table, "a table with a '# name ...' header line (fix print, fix ave/time)"),
                         (read_dump, "a LIGGGHTS 'dump custom' or 'dump local' text file"),
                         (read_thermo, "a LIGGGHTS log or screen output with thermo output")):
        with pytest.raises(ReaderError) as e:
            reader(str(tmp_path / "cyclic.txt"))
        assert str(e.value) == f"{tmp_path / 'cyclic.txt'}: no such file (expected {what})"
        with pytest.raises(ReaderError, match="is a folder, expected"):
            reader(tmp_path)


def test_readers_refuse_a_file_of_the_wrong_kind(tmp_path):
    table = tmp_path / "cyclic.txt"
    table.write_text("# t[s] F[N]\n0 1\n1 2\n")
    dump = tmp_path / "atoms.dump"
    dump.write_text("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff pp\n0 1\n0 1\n0 1\n"
                    "ITEM: ATOMS id x\n1 0.5\n")
    with pytest.raises(ReaderError, match=f"{dump}: no '# name ...' header line, expected a table"):
        read_table(dump)
    with pytest.raises(ReaderError, match=f"{table}: no 'ITEM: TIMESTEP' line, expected a LIGGGHTS 'dump custom'"):
        read_dump(table)
    with pytest.raises(ReaderError, match=f"{table}: no thermo block"):
        read_thermo(table)
    binary = tmp_path / "soil_packed.restart"
    binary.write_bytes(bytes(range(256)) * 8)
    with pytest.raises(ReaderError, match=f"{binary}: no '# name ...' header line"):
        read_table(binary)


def test_readers_refuse_truncated_and_ragged_files(tmp_path):
    dump = tmp_path / "atoms.dump"
    dump.write_text("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS ff ff pp\n0 1\n0 1\n0 1\n"
                    "ITEM: ATOMS id x\n1 0.5\n")
    with pytest.raises(ReaderError, match=r"frame 1 \(line 1\) is not readable \(3 rows announced, 1 present"):
        read_dump(dump)
    table = tmp_path / "cyclic.txt"
    table.write_text("# t[s] F[N]\n0 1\n1 2 3\n")
    with pytest.raises(ReaderError, match=f"{table}: line 3 has 3 columns, the header names 2"):
        read_table(table)
    # a table with its header and no rows yet is a true empty result (a leak file without events)
    (tmp_path / "leaks.txt").write_text("# step[-] id[-]\n")
    assert len(read_table(tmp_path / "leaks.txt")["step[-]"]) == 0


def test_scene_reader_names_the_path(tmp_path):
    (tmp_path / "scene.json").write_text("{ not json")
    with pytest.raises(SceneError, match=f"{tmp_path / 'scene.json'}: not readable as JSON"):
        load(tmp_path)


# ---- the main job's restart points -------------------------------------------------------

def test_restart_points_of_other_options_are_refused(tmp_path, capsys):
    from soilbag.studies.paper import STATE_FILE, STATE_FORMAT, RunState
    options = {"np": 1, "seed": 1, "tries": 1, "no_friction": True, "generator_args": [], "prep_variables": {},
               "test_variables": {"cycles": "1"}}
    RunState.open(tmp_path, options, fresh=False)
    state = json.loads((tmp_path / STATE_FILE).read_text())
    assert state == {"format": STATE_FORMAT, "options": options}
    with pytest.raises(SystemExit, match=r"holds an interrupted main job started with other options \(np, "
                                         r"test_variables differ\)"):
        RunState.open(tmp_path, {**options, "np": 2, "test_variables": {"cycles": "3"}}, fresh=False)
    assert RunState.open(tmp_path, {**options, "np": 2}, fresh=True).data["options"]["np"] == 2
    (tmp_path / STATE_FILE).write_text("{ half written")
    with pytest.raises(SystemExit, match="not readable as JSON"):
        RunState.open(tmp_path, options, fresh=False)
    assert not (tmp_path / (STATE_FILE + ".tmp")).exists()

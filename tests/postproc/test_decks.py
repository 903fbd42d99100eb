"""The runner's variable checks (soilbag.io.runner, soilbag.io.decks): every
-var name must be declared by the deck or its includes, and given once; the
values a run uses are resolved from the deck's declarations.  LIGGGHTS 3.8
itself ignores an unknown -var and keeps the first of two with one name, so
these checks are the only guard.  No engine runs here: the checks come first."""
from __future__ import annotations

import subprocess
import sys

import pytest

from soilbag.io.decks import read_deck
from soilbag.io.runner import ROOT, DeckError, run_deck, variables_from_pairs

CYCLIC = ROOT / "decks/soilbag_cyclic/in.soilbag_cyclic"
PREP = ROOT / "decks/sample_prep/in.sample_prep"


def test_an_unknown_variable_stops_before_the_run(tmp_path):
    with pytest.raises(DeckError) as e:
        run_deck(CYCLIC, tmp_path, variables={"libdir": ROOT / "decks/lib", "cylces": 2})
    msg = str(e.value)
    assert "deck in.soilbag_cyclic: no variable 'cylces' in the deck or its includes" in msg
    assert "LIGGGHTS would ignore it without a word" in msg and "cycles" in msg
    assert not (tmp_path / "log.liggghts").exists()            # nothing ran


def test_a_repeated_variable_stops_before_the_run(tmp_path):
    with pytest.raises(DeckError, match="-var rate given twice"):
        run_deck(CYCLIC, tmp_path, variables={"rate": 1e4}, extra=["-var", "rate", "2e4"])
    with pytest.raises(DeckError, match="--var dt given twice"):
        variables_from_pairs([("dt", "1e-6"), ("dt", "2e-6")], "--var")


def test_the_declarations_of_the_deck_and_its_includes():
    d = read_deck(PREP, {"libdir": ROOT / "decks/lib"}, ROOT)
    names = set(d.declared)
    # the deck's own and the plates' include; the geometry and the materials only through the scene include
    assert {"stages", "tol", "mu_prep", "kn_bw", "mu_sw", "scenedir"} <= names
    assert not {"B", "H", "d_bag", "chainfile", "data", "pb_kn"} & names
    # without a generated scene its include is missing, and with it the materials: said, not guessed
    assert d.missing_includes == ["./scene.in", "${scene_materials}"]


def test_the_main_job_and_the_deck_command_refuse_bad_variables(capsys):
    from soilbag.io.runner import main as deck
    from soilbag.studies.paper import main as run

    def refused(main, argv, message):
        with pytest.raises(SystemExit) as e:
            main(argv)
        err = capsys.readouterr().err
        assert e.value.code == 2 and message in err and len(err.strip().splitlines()) == 1, err

    refused(run, ["--var", "dt", "1e-6", "--var", "dt", "2e-6"], "--var dt given twice (1e-6 and 2e-6)")
    refused(run, ["--var", "B", "0.3"], "--var B: the geometry comes from the generator, give --B instead")
    refused(run, ["--var", "no_such_variable", "1"], "--var no_such_variable: neither decks/sample_prep nor "
            "decks/soilbag_cyclic")
    refused(deck, [str(CYCLIC), "rate=1", "rate=2"], "variable rate given twice (1 and 2)")


def test_the_deck_command_as_a_module():
    r = subprocess.run([sys.executable, "-m", "soilbag", "deck", str(CYCLIC), "cylces=2"], capture_output=True,
                       text=True)
    assert r.returncode == 2 and "no variable 'cylces'" in r.stderr


def test_bench_wrappers_declare_the_deck_they_include():
    """The benchmark wrappers of the shipped decks include ${deck}: the runner refuses
    a -var the deck does not declare, so each must declare it (make bench failed
    on this before)."""
    from soilbag.io.runner import ROOT, check_variables
    wrappers = [p for p in (ROOT / "bench").glob("*/in.*") if "include ${deck}" in p.read_text()]
    assert len(wrappers) >= 4
    for w in wrappers:
        text = w.read_text()
        target = next(l.split()[-1] for l in text.splitlines() if l.startswith("variable deck index"))
        check_variables(w, {"deck": ROOT / target, "libdir": ROOT / "decks" / "lib", "out": "/tmp/x"}, ROOT)

"""A restart of the cyclic deck mid-cycle matches the uninterrupted run at 1 rank
(issue 12, item 9; decks/soilbag_cyclic restart_every / resume, docs/check_restart.md).

The reduced bag (tests/styles/reduced_bag.py), one cycle at 16 times the paper's rate
(7 blocks of 10000 steps), a restart point every 2 blocks.  The stopped test: run for 3
blocks (its last restart point at the end of block 2, so the tables hold a block of rows
beyond it, as after a kill), then continued with -var resume.

What "matches" can mean: read_restart rebuilds the neighbour lists and the atom order, so
the forces are summed in another order and the run departs from the uninterrupted one by
round-off, which the chaotic packing then amplifies: not bit identity.  So
* the bookkeeping is identical: the same rows (no row lost or doubled), the rows up to the
  restart point byte for byte, and the clock, step, cycle, phase, progress and target of
  every row (the load program continues at the right segment and time); the leak events
  before the restart point byte for byte, none reported twice; the snapshot table's
  clock and targets;
* the physical outputs after the restart differ from the uninterrupted run's by no more
  than a round-off twin's do (the uninterrupted test with the time step changed by
  1e-9, from the start): in the first block after the restart, and over the rest."""
from __future__ import annotations

import shutil

import numpy as np
import pytest

from reduced_bag import prepare
from soilbag.io.readers import read_table
from soilbag.io.runner import ROOT, run_deck

DECK = ROOT / "decks/soilbag_cyclic/in.soilbag_cyclic"
# continuous loading (no equilibrium holds): the bookkeeping compared row by row below assumes a
# program on time; under the deck's default equilibrium control a hold ends where the resumed run's
# own (round-off-different) equilibrium is reached, so its later rows shift in time as a twin's do
TEST = {"cycles": 1, "rate": 3.84e5, "restart_every": 2, "snapshots": 1, "eq_ratio": 0, "eq_stages": 1}
BOOKKEEPING = ["t[s]", "step[-]", "cycle[-]", "phase[-]", "progress[-]", "target[N/m]"]
PHYSICS = ["F_top[N/m]", "F_floor[N/m]", "strain[-]", "T_mean[N/m]", "L[m]", "area[m^2]", "syy_M[Pa]",
           "E_diss[J/m]"]


def cyclic(folder, scene, **extra):
    return run_deck(DECK, folder, np=1, timeout=300,
                    variables={"out": folder, "scenedir": scene, "libdir": ROOT / "decks/lib", **TEST, **extra})


def state(folder):
    out = {}
    for line in (folder / "resume.in").read_text().splitlines():
        w = line.split()
        if w[:1] == ["variable"]:
            out[w[1]] = w[3]
    return out


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("cyclic_resume")
    scene = base / "scene"
    prepare(scene, 1)
    whole = cyclic(base / "whole", scene)
    dt = float(state(base / "whole")["resume_dt"])
    twin = cyclic(base / "twin", scene, dt=repr(dt * (1 + 1e-9)))
    stopped = base / "stopped"
    first = cyclic(stopped, scene, max_blocks=3)
    point = state(stopped)
    kept = {name: (stopped / name).read_bytes() for name in ("cyclic.txt", "leaks.txt", "snapshots.txt")}
    resumed = cyclic(stopped, scene, resume=stopped / "resume.in")
    return {"whole": base / "whole", "twin": base / "twin", "resumed": stopped, "point": point, "kept": kept,
            "outputs": {"whole": whole.output, "first": first.output, "resumed": resumed.output}}


def test_resumed_test_keeps_the_bookkeeping(runs):
    whole, resumed, point = runs["whole"], runs["resumed"], runs["point"]
    assert point["resume_blk"] == "2" and "DONE load program finished" in runs["outputs"]["resumed"]
    assert "the load program did not finish in 3 blocks" in runs["outputs"]["first"]
    assert f"check_restart: {point['resume_restart']}: a complete" in runs["outputs"]["resumed"]
    a, b = read_table(whole / "cyclic.txt"), read_table(resumed / "cyclic.txt")
    step = int(point["resume_step"])
    assert len(b["step[-]"]) == len(a["step[-]"]) and len(set(b["step[-]"])) == len(b["step[-]"])
    assert runs["kept"]["cyclic.txt"].count(b"\n") - 1 > np.count_nonzero(a["step[-]"] <= step), \
        "the stopped test had no rows beyond its restart point: nothing to cut back"
    for col in BOOKKEEPING:
        np.testing.assert_array_equal(b[col], a[col], err_msg=col)
    text_a, text_b = (f.read_text().splitlines() for f in (whole / "cyclic.txt", resumed / "cyclic.txt"))
    upto = 1 + np.count_nonzero(a["step[-]"] <= step)
    assert text_b[:upto] == text_a[:upto]
    assert sum(line.startswith("#") for line in text_b) == 1                  # one title line
    # leak events: those before the restart point byte for byte, none twice
    la, lb = ((f.read_text().splitlines()) for f in (whole / "leaks.txt", resumed / "leaks.txt"))
    before = [l for l in la if l.startswith("#") or int(l.split()[0]) <= step]
    assert lb[:len(before)] == before
    events = [tuple(l.split()[1:3]) for l in lb if not l.startswith("#")]
    assert len(events) == len(set(events)), lb
    # snapshots: the same states of the load program at the same times
    sa, sb = read_table(whole / "snapshots.txt"), read_table(resumed / "snapshots.txt")
    for col in ("snapshot[-]", "t[s]", "step[-]", "target[N/m]"):
        np.testing.assert_array_equal(sb[col], sa[col], err_msg=col)
    # the central strips' table (soil_strips.txt) the same way: one title, every step of the whole run once
    if (whole / "soil_strips.txt").exists():
        ta, tb = (f.read_text().splitlines() for f in (whole / "soil_strips.txt", resumed / "soil_strips.txt"))
        assert sum(line.startswith("#") for line in tb) == 1
        assert [l.split()[1] for l in tb if not l.startswith("#")] == [l.split()[1] for l in ta if not l.startswith("#")]
    assert not list(resumed.glob(".*_part.txt")) and len(list(resumed.glob("resume_*.restart"))) == 1


def test_resumed_test_matches_within_the_round_off_twin(runs):
    a, b, t = (read_table(runs[k] / "cyclic.txt") for k in ("whole", "resumed", "twin"))
    post = a["step[-]"] > int(runs["point"]["resume_step"])
    first = post & (a["step[-]"] <= int(runs["point"]["resume_step"]) + 10000)
    lines = []
    for col in PHYSICS:
        scale = np.abs(a[col]).max()
        d_res = np.abs(b[col] - a[col]) / scale
        d_twin = np.abs(t[col] - a[col]) / scale
        lines.append(f"{col}: resumed {d_res[first].max():.2g} / {d_res[post].max():.2g}, twin "
                     f"{d_twin[first].max():.2g} / {d_twin[post].max():.2g}")
        assert d_res[first].max() <= d_twin[first].max(), lines[-1]      # the block right after the restart
        assert d_res[post].max() <= 3 * d_twin[post].max() + 1e-12, lines[-1]   # the rest: chaotic growth
    print("largest difference from the uninterrupted run / its largest value (first block after the restart / "
          "the rest):\n" + "\n".join(lines))

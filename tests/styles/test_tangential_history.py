"""What the engines do with a contact's tangential spring when two disks separate by less
than the neighbour skin and touch again (tests/styles/decks/tangential_history.in; issue 16).

Independent answer: the linear law's spring, kt * slide = 5e5 N/m * 1e-5 m = 5 N, while the
disks stay in contact, and 0 once it is reset.  Measured in both engines: a pair that stays in
contact keeps its spring; a pair that separates by 1 um to 0.2 mm (no neighbour rebuild: the
pair stays in the list) or 0.9 mm (three rebuilds) comes back with no spring, in LIGGGHTS 3.8
as in LAMMPS.  (This package's documents said for a while that LIGGGHTS keeps the spring of a
separated pair while it stays in the neighbour list, and offered that as the cause of the
engines' different peak strain in the reduced paper test: this test refutes it.)"""
from __future__ import annotations

import numpy as np
import pytest

from conftest import run
from soilbag.io.readers import read_table

KT, SLIDE = 5e5, 1e-5


@pytest.mark.parametrize("gap,kept", [(-5e-5, True), (1e-6, False), (2e-4, False), (9e-4, False)],
                         ids=["in_contact", "apart_1um", "apart_0.2mm", "apart_0.9mm_rebuilds"])
def test_a_separated_pair_comes_back_without_its_tangential_spring(tmp_path, engine, gap, kept):
    res = run("tangential_history.in", tmp_path, engine=engine, gap=gap, slide=SLIDE)
    d = read_table(tmp_path / "history.txt")
    slid = d["phase[-]"] == 1
    # the spring built by the slide (just before it ends), then the force after the return
    assert d["fy[N]"][slid][-1] == pytest.approx(-KT * SLIDE * (np.count_nonzero(slid) - 1) / np.count_nonzero(slid),
                                               rel=0.03)
    apart = d["r[m]"] > 0.02
    assert apart.any() == (gap > 0)
    if gap > 0:
        assert np.all(d["fy[N]"][apart] == 0) and np.all(d["fx[N]"][apart] == 0)
    end = d["fy[N]"][-1]
    assert d["fx[N]"][-1] == pytest.approx(100, rel=1e-3)          # the same overlap, kn * 1e-4
    if kept:
        assert end == pytest.approx(-KT * SLIDE, rel=0.02)
    else:
        assert abs(end) < 0.01 * KT * SLIDE
    builds = int(res.output.split("Neighbor list builds =")[-1].split()[0])
    assert (builds > 0) == (gap > 5e-4)

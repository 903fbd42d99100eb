"""Readers against small fixture files stored beside this test (a real LIGGGHTS
log with two runs and a warning inside, a dump, a fix print table)."""
from pathlib import Path

import numpy as np
import pytest

from soilbag.io.readers import read_dump, read_table, read_thermo, split_unit, thermo_table

DATA = Path(__file__).parent / "data"


def test_thermo_blocks_one_per_run():
    blocks = read_thermo(DATA / "log.two_runs")
    assert len(blocks) == 2
    assert list(blocks[0]) == ["Step", "Atoms", "ke", "damp"]
    assert blocks[0]["Step"].tolist() == [0, 100, 200, 300, 400]
    assert blocks[1]["Step"].tolist() == [400, 500, 600]
    assert np.all(blocks[0]["Atoms"] == 2)
    assert blocks[0]["ke"][0] == 0.0  # both disks start at rest


def test_thermo_table_joins_runs_without_repeating_the_seam():
    t = thermo_table(DATA / "log.two_runs")
    assert t["Step"].tolist() == [0, 100, 200, 300, 400, 500, 600]
    assert np.all(np.diff(t["damp"]) >= 0)  # dissipated energy never decreases


def test_thermo_from_screen_text():
    text = (DATA / "log.two_runs").read_text()
    assert len(read_thermo(text)) == 2


def test_dump_frames():
    frames = read_dump(DATA / "dump.two_disks")
    assert [f.step for f in frames] == [0, 200, 400, 600]
    f0 = frames[0]
    assert f0["id"].tolist() == [1, 2]
    assert f0["x"].tolist() == [0.5, 0.56]
    assert f0.box.shape == (3, 2)
    # the two disks start overlapping and push apart; reverse order sorts back
    last = frames[-1]
    assert abs(last["x"][1] - last["x"][0]) > 0.1
    flipped = type(last)(last.step, last.box, {k: v[::-1] for k, v in last.columns.items()})
    assert flipped.sorted_by("id")["id"].tolist() == [1, 2]


def test_table_with_units_in_header():
    t = read_table(DATA / "table.txt")
    assert list(t) == ["t[s]", "x[m]", "E_kin[J]"]
    assert t["E_kin[J]"][1] == pytest.approx(1.5e-3)
    assert split_unit("E_kin[J]") == ("E_kin", "J")
    assert split_unit("cycle") == ("cycle", "")


def test_table_without_header_is_an_error(tmp_path):
    p = tmp_path / "bad.txt"
    p.write_text("1 2 3\n")
    with pytest.raises(ValueError, match="header"):
        read_table(p)


def test_state_table_keeps_the_first_row_of_a_step_that_lammps_printed_twice(tmp_path):
    """LAMMPS' fix print prints again at the set-up of a run whose first step is a multiple of
    its interval (LIGGGHTS 3.8 does not): one_row_per_step keeps the end of the earlier run."""
    p = tmp_path / "t.txt"
    p.write_text("# s[-] step[-] x[m]\n0 0 0.5\n1 1000 1.0\n1 1000 9.0\n2 2000 2.0\n")
    t = read_table(p, one_row_per_step=True)
    assert list(t["step[-]"]) == [0, 1000, 2000] and list(t["x[m]"]) == [0.5, 1.0, 2.0]
    # event tables keep every row (several events at one step)
    assert list(read_table(p)["x[m]"]) == [0.5, 1.0, 9.0, 2.0]
    # a table with a time column: LAMMPS' set-up row at t = 0 goes too
    p.write_text("# t[s] step[-] x[m]\n0 7000 0.5\n0.1 8000 1.0\n0.1 8000 9.0\n0.2 9000 2.0\n")
    t = read_table(p, one_row_per_step=True)
    assert list(t["step[-]"]) == [8000, 9000] and list(t["x[m]"]) == [1.0, 2.0]

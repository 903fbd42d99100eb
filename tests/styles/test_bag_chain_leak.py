"""The leak check of fix bag/chain (keywords leak, leak_stretch, leak_action),
at 1 and 2 ranks, on prescribed motions whose leak step is known exactly.

The paper's bag (180 disks of 5 mm on the stadium B = 0.4 m, H = 0.1 m: its top
side is the straight line y = 0.05 m through the bag particle centres) holds
9 mm soil disks on a hexagonal lattice; every particle is frozen (it keeps its
velocity), so positions are known at every step: the step of each leak event, the
position and strain in its record (keyword leak_file) and the largest bond strain
(entry 17) follow in closed form.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from bag_chain_helpers import BOX2D, D, RHO, SPACING, thermo_blocks
from conftest import error_message, run
from soilbag.io.bagdata import hex_fill, outline, write_data
from soilbag.model.geometry import Stadium
from soilbag.io.readers import read_table, read_thermo

DT, EVERY = 1e-5, 100
BAG = Stadium(0.40, 0.10)


def scene(path, moving=None, v=(0.0, 0.0)):
    """Bag + soil; `moving`: 'soil' (a soil disk at (0, 1e-4) with velocity v)
    or an atom ID of the bag given velocity v.  Returns the moving atom's ID."""
    bag = outline(180, BAG)
    soil = hex_fill(BAG, 0.0093, 0.0025 + 0.0045 + 0.0005)
    soil = soil[np.hypot(soil[:, 0], soil[:, 1]) > 0.012]  # room for the mover at the centre
    x = np.vstack([bag, soil, [(0.0, 1e-4)]])
    vel = np.zeros((len(x), 2))
    mover = len(x) if moving == "soil" else moving
    if mover:
        vel[mover - 1] = v
    write_data(path, x, [D] * 180 + [0.009] * (len(soil) + 1), [RHO] * 180 + [2650.0] * (len(soil) + 1), BOX2D,
               types=[1] * 180 + [2] * (len(soil) + 1), velocities=vel, ntypes=2)
    return mover


def first_check_after(t):
    return EVERY * math.ceil(t / DT / EVERY)


def test_particle_leaving_the_bag_is_reported_once_with_its_id_and_step(tmp_path, engine, ranks):
    tmp_path.mkdir(parents=True, exist_ok=True)
    v = 1.0
    mover = scene(tmp_path / "leak.data", "soil", (0.0, v))
    res = run("bag_chain_leak.in", tmp_path, np=ranks, engine=engine, opts="leak 100 soil leak_file leaks.txt", steps=6000)
    step = first_check_after((0.05 - 1e-4) / v)
    warnings = [w for w in res.warnings() if "left the bag" in w]
    print(warnings)
    assert len(warnings) == 1
    assert f"at step {step}: 1 particle(s) left the bag (centre outside every closed chain): atom ID {mover} of " \
           f"group 'soil' at (0, " in warnings[0]
    th = thermo_blocks(tmp_path)[-1]
    steps, out = th["Step"], th["bag[15]"]
    assert np.all(out[steps < step] == 0) and np.all(out[steps >= step] == 1)
    assert np.all(th["bag[16]"] == 0)
    assert np.all(np.abs(th["bag[17]"]) < 1e-12)          # no bag particle moves: every bond at its length
    # one record, the first detection: step, kind 1, the atom ID, its centre at that step
    rec = read_table(tmp_path / "leaks.txt")
    assert len(rec["step[-]"]) == 1
    assert (rec["step[-]"][0], rec["kind[-]"][0], rec["id[-]"][0], rec["id1[-]"][0]) == (step, 1, mover, 0)
    assert rec["x[m]"][0] == pytest.approx(0.0, abs=1e-12)
    assert rec["y[m]"][0] == pytest.approx(1e-4 + v * step * DT, rel=1e-8)
    assert np.isnan(rec["strain[-]"][0])


def test_leak_as_an_error_stops_the_run(tmp_path, ranks):
    tmp_path.mkdir(parents=True, exist_ok=True)
    mover = scene(tmp_path / "leak.data", "soil", (0.0, 1.0))
    res = run("bag_chain_leak.in", tmp_path, np=ranks, check=False, opts="leak 100 soil leak_action error", steps=6000)
    msg = error_message(res)
    assert msg.startswith(f"ERROR: Fix bag/chain bag: at step {first_check_after(0.0499)}: 1 particle(s) left the "
                          f"bag (centre outside every closed chain): atom ID {mover} of group 'soil'"), msg


def test_bond_beyond_the_default_limit_admits_the_smallest_particle(tmp_path, engine, ranks):
    """Bag atom 1 (middle of the bottom side) moves down: bonds 180-1 and 1-2
    stretch to sqrt(s^2 + (v t)^2).  The default limit is the length at which the
    gap between the two bag particles equals the smallest soil diameter (9 mm):
    r = 2 R + 9 mm."""
    tmp_path.mkdir(parents=True, exist_ok=True)
    v = 1.0
    scene(tmp_path / "leak.data", 1, (0.0, -v))
    res = run("bag_chain_leak.in", tmp_path, np=ranks, engine=engine, opts="leak 100 soil leak_file leaks.txt")
    s = BAG.perimeter / 180
    limit = D + 0.009
    step = first_check_after(math.sqrt(limit ** 2 - s ** 2) / v)
    warnings = [w for w in res.warnings() if "leak limit" in w]
    print(warnings)
    assert len(warnings) == 1
    w = warnings[0]
    assert f"at step {step}: 2 bond(s) stretched beyond the leak limit: bond 1 of chain 1 (atoms 1-2) at strain " in w
    assert f"(limit {limit / s - 1:.6g})" in w and "bond 180 of chain 1 (atoms 180-1)" in w
    strain = math.hypot(s, v * step * DT) / s - 1
    assert f"at strain {strain:.6g} " in w
    # the largest bond strain at every check: the two stretched bonds, hypot(s, v t)/s - 1
    th = thermo_blocks(tmp_path)[-1]  # either engine's log
    expected = np.hypot(s, v * th["Step"] * DT) / s - 1
    np.testing.assert_allclose(th["bag[17]"], expected, rtol=1e-9, atol=1e-12)
    # two records at the step of the warning: bond 1 (atoms 1-2) and bond 180 (atoms 180-1), midpoints
    # between atom 1 at (0, -H/2 - v t) and its neighbours at (+-s', -H/2) (s' = the chord along the bottom)
    rec = read_table(tmp_path / "leaks.txt")
    assert list(rec["step[-]"]) == [step, step] and list(rec["kind[-]"]) == [2, 2]
    assert list(rec["id[-]"]) == [1, 180]
    assert list(zip(rec["id1[-]"], rec["id2[-]"])) == [(1, 2), (180, 1)]
    np.testing.assert_allclose(rec["strain[-]"], [strain, strain], rtol=1e-9)
    np.testing.assert_allclose(rec["limit[-]"], [limit / s - 1] * 2, rtol=1e-10)
    np.testing.assert_allclose(rec["x[m]"], [0.5 * s, -0.5 * s], rtol=1e-9)
    np.testing.assert_allclose(rec["y[m]"], [-0.05 - 0.5 * v * step * DT] * 2, rtol=1e-9)


def test_bonds_only_with_a_strain_limit(tmp_path):
    tmp_path.mkdir(parents=True, exist_ok=True)
    scene(tmp_path / "leak.data", 1, (0.0, -1.0))
    res = run("bag_chain_leak.in", tmp_path, np=1, opts="leak 100 none leak_stretch 0.5")
    s = BAG.perimeter / 180
    step = first_check_after(math.sqrt((1.5 * s) ** 2 - s ** 2))
    assert any(f"at step {step}: 2 bond(s) stretched beyond the leak limit" in w and "(limit 0.5)" in w
               for w in res.warnings()), res.warnings()


def test_no_report_without_a_leak(tmp_path):
    tmp_path.mkdir(parents=True, exist_ok=True)
    scene(tmp_path / "leak.data")
    res = run("bag_chain_leak.in", tmp_path, np=2, opts="leak 100 soil")
    assert not [w for w in res.warnings() if "bag/chain" in w]
    th = read_thermo(tmp_path / "log.liggghts")[-1]
    assert np.all(th["bag[15]"] == 0) and np.all(th["bag[16]"] == 0)


ERRORS = [
    ("leak 0 soil", "keyword 'leak' needs N >= 1 steps, got 0"),
    ("leak 100", "keyword 'leak' needs 'N group-ID' (group-ID 'none': bonds only)"),
    ("leak 100 nogroup", "keyword 'leak': group 'nogroup' does not exist"),
    ("leak 100 none", "keyword 'leak N none' checks the bonds only and needs 'leak_stretch' (the strain limit)"),
    ("leak 100 soil leak_stretch -1", "keyword 'leak_stretch' must be > 0, got -1"),
    ("leak 100 soil leak_action maybe", "keyword 'leak_action' needs 'warn' or 'error', got 'maybe'"),
    ("leak_file leaks.txt", "keyword 'leak_file' needs the leak check (keyword 'leak N group-ID')"),
    ("leak 100 soil leak_file no/such/folder/leaks.txt",
     "keyword 'leak_file': cannot open 'no/such/folder/leaks.txt' for writing"),
]


@pytest.mark.parametrize("opts,message", ERRORS, ids=[e[0] for e in ERRORS])
def test_leak_argument_errors(tmp_path, ranks, opts, message):
    tmp_path.mkdir(parents=True, exist_ok=True)
    scene(tmp_path / "leak.data")
    msg = error_message(run("bag_chain_leak.in", tmp_path, np=ranks, check=False, opts=opts, steps=0))
    assert msg.startswith("ERROR: Fix bag/chain bag: " + message), msg

"""fix timestep/critical through the driver, at 1 and 2 ranks, against exact answers.

Exact answers: one spring to a fixed support (a disk on a plate) and two equal
disks on one spring, where the Gershgorin bound is exact (2 sqrt(m/k), 2
sqrt(mu/k), reduced by sqrt(1 + beta^2) - beta for a dashpot); for clusters of
disks with contacts, plates and bonds, the exact linearised limit from the
largest eigenvalue of the scene's stiffness matrix (soilbag.model.stiffness, numpy):
the estimate must never exceed it and should not be far below it.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from bag_chain_helpers import thermo_blocks
from conftest import error_message, run
from soilbag.io.bagdata import write_data
from soilbag.io.readers import read_dump, read_thermo
from soilbag.model import stiffness as st

RHO = 2650.0
BOX = ((-0.1, 0.1), (-0.05, 0.1), (-0.005, 0.005))
SKIN = 0.001  # the neighbor skin of units si (the default reach)
OUT = ["dtc[1]", "dtc[2]", "dtc[3]", "dtc[4]", "dtc[5]", "dtc[6]", "dtc[7]", "dtc[8]", "dtc[9]", "dtc[10]", "dtc[11]"]


def disks(path, xy, d, types=None, rho=RHO, velocities=None):
    write_data(path, np.asarray(xy, float), d, rho, BOX, types=types, velocities=velocities, ntypes=2)


def outputs(folder):
    """The fix's outputs at the last thermo line, by name."""
    th = thermo_blocks(folder)[-1]
    names = ["dt_crit", "dt", "fraction", "atom", "dof", "kind", "partner", "damping", "contacts", "walls", "bonds"]
    return {n: th[k][-1] for n, k in zip(names, OUT)} | {"step_dt": th["Dt"][-1] if "Dt" in th else th["dt"][-1]}


def run_deck(folder, ranks, rho1=RHO, rho2=RHO, **variables):
    """Runs timestep_critical_disks.in on folder/disks.data, whose types 1 and
    2 have the densities rho1 and rho2."""
    return run("timestep_critical_disks.in", folder, np=ranks, rho1=rho1, rho2=rho2, **variables)


def run_disks(tmp_path, ranks, xy, d, types=None, check=True, engine="liggghts", **variables):
    tmp_path.mkdir(parents=True, exist_ok=True)
    disks(tmp_path / "disks.data", xy, d, types)
    res = run_deck(tmp_path, ranks, check=check, engine=engine, **variables)
    return res


def test_disk_on_a_plate_is_the_exact_spring_limit(tmp_path, engine, ranks):
    """One disk resting on a plate: kn on the mass, dashpot ratio beta; the
    Gershgorin row of a spring to a fixed support is exact."""
    r, kn, beta = 0.004, 1e7, 0.2
    res = run_disks(tmp_path, ranks, [(0.0, r)], 2 * r, engine=engine, types=[1], wall=1, kn_w=kn, beta_w=beta, kn11=0)
    o = outputs(tmp_path)
    m = math.pi * r * r * RHO
    want = 2 * math.sqrt(m / kn) * (math.sqrt(1 + beta ** 2) - beta)
    print(f"disk on a plate: estimate {o['dt_crit']:.12g} s, exact {want:.12g} s")
    assert o["dt_crit"] == pytest.approx(want, rel=1e-12)
    assert o["damping"] == pytest.approx(math.sqrt(1 + beta ** 2) - beta, rel=1e-12)
    assert (o["atom"], o["dof"], o["kind"], o["partner"]) == (1, 1, 2, 0)
    assert (o["contacts"], o["walls"], o["bonds"]) == (0, 1, 0)
    assert "largest spring: its contact with the wall of fix wall/servo floor" in res.output


def test_two_equal_disks_are_the_exact_pair_limit(tmp_path, engine, ranks):
    """Two equal disks touching across x = 0 (one per rank at 2 ranks): the
    normal spring on the reduced mass m/2, counted once."""
    r, kn = 0.003, 5e8
    run_disks(tmp_path, ranks, [(-r, 0.0), (r, 0.0)], 2 * r, engine=engine, types=[1, 1], kn11=kn)
    o = outputs(tmp_path)
    m = math.pi * r * r * RHO
    want = 2 * math.sqrt(0.5 * m / kn)
    print(f"two disks: estimate {o['dt_crit']:.12g} s, exact {want:.12g} s")
    assert o["dt_crit"] == pytest.approx(want, rel=1e-12)
    assert o["kind"] == 1 and {o["atom"], o["partner"]} == {1, 2}
    assert o["contacts"] == 1


def cluster(seed, n=30):
    """A dense random cluster of two types of disks (diameters 3.4-13.4 mm, the
    paper's soil) resting on a plate at y = 0: each disk touches two others."""
    rng = np.random.default_rng(seed)
    xs, ys, rs = [], [], []
    while len(xs) < n:
        r = rng.uniform(0.0017, 0.0067)
        if len(xs) < 4:  # a row on the plate
            x = (xs[-1] + rs[-1] + r) if xs else 0.0
            xs.append(x), ys.append(r), rs.append(r)
            continue
        i, j = rng.choice(len(xs), 2, replace=False)
        dx, dy = xs[j] - xs[i], ys[j] - ys[i]
        dd = math.hypot(dx, dy)
        a1, a2 = rs[i] + r, rs[j] + r
        if not abs(a1 - a2) < dd < a1 + a2:
            continue
        along = (a1 * a1 - a2 * a2 + dd * dd) / (2 * dd)
        h = math.sqrt(a1 * a1 - along * along)
        x, y = xs[i] + along * dx / dd - h * dy / dd, ys[i] + along * dy / dd + h * dx / dd
        if y < r or any(math.hypot(x - xs[k], y - ys[k]) < 0.99 * (r + rs[k]) for k in range(len(xs))):
            continue
        xs.append(x), ys.append(y), rs.append(r)
    x, y, r = np.array(xs) - np.mean(xs), np.array(ys), np.array(rs)
    types = np.where(np.arange(n) % 3 == 0, 1, 2)
    return x, y, r, types


KN = {1: {1: 5e6, 2: 9.9e6}, 2: {1: 9.9e6, 2: 5e8}}
KT = {1: {1: 0.0, 2: 0.0}, 2: {1: 0.0, 2: 5e7}}


def exact_limit(folder, kn_w, kt_w, bond_pairs=(), pb=(1e8, 1e7)):
    """Exact undamped limit of the dumped scene (the fix's own reach rule)."""
    fr = read_dump(folder / "atoms.dump")[0]
    order = np.argsort(fr.columns["id"])
    c = {k: np.asarray(v)[order] for k, v in fr.columns.items()}
    x, y, r, m, t = c["x"], c["y"], c["radius"], c["mass"], c["type"].astype(int)
    links = st.contact_links(x, y, r, t, KN, KT, SKIN)
    links += st.wall_links(y, r, t, 0.0, True, {1: kn_w, 2: kn_w}, {1: kt_w, 2: kt_w}, SKIN)
    links += st.bond_links(x, y, r, bond_pairs, *pb)
    return st.critical_timestep(st.stiffness(x, y, links), m, r)


@pytest.mark.parametrize("seed", [1, 2])
def test_cluster_estimate_is_below_the_exact_eigenvalue_limit(tmp_path, engine, ranks, seed):
    """Contacts of two types with tangential springs (rotation coupled), a plate
    with a tangential spring, no dashpots: the estimate never exceeds the exact
    limit of the same linear system, and is not far below it."""
    x, y, r, types = cluster(seed)
    tmp_path.mkdir(parents=True, exist_ok=True)
    write_data(tmp_path / "disks.data", np.column_stack([x, y]), 2 * r, np.where(types == 1, 440.0, RHO), BOX,
               types=types, ntypes=2)
    run_deck(tmp_path, ranks, rho1=440.0, engine=engine, kn11=5e6, kn12=9.9e6, kn22=5e8, kt22=5e7, wall=1,
        kn_w=9.9e6, kt_w=9.9e5)
    o = outputs(tmp_path)
    exact = exact_limit(tmp_path, 9.9e6, 9.9e5)
    print(f"seed {seed}: {int(o['contacts'])} contacts, {int(o['walls'])} wall contacts: estimate {o['dt_crit']:.5g} s, "
          f"exact {exact:.5g} s, ratio {o['dt_crit'] / exact:.3f}")
    assert o["damping"] == 1.0
    assert o["dt_crit"] <= exact * (1 + 1e-9)
    assert o["dt_crit"] >= 0.4 * exact


def test_stiff_bonds_set_the_limit(tmp_path, engine, ranks):
    """A bonded chain of bag disks (bonds x1000, stiffer than every contact) on
    the cluster's plate: the bond's translation-rotation coupling is in the
    estimate, which stays below the exact limit with the bonds."""
    n, r, spacing = 8, 0.0025, 0.00508
    xy = [(-0.5 * (n - 1) * spacing + k * spacing, r + 1e-4) for k in range(n)]
    tmp_path.mkdir(parents=True, exist_ok=True)
    write_data(tmp_path / "disks.data", np.array(xy), 2 * r, 440.0, BOX, types=[1] * n, ntypes=2)
    pb = (1e11, 1e10)
    run_deck(tmp_path, ranks, rho1=440.0, engine=engine, kn11=5e6, kn12=9.9e6, kn22=5e8, wall=1, kn_w=9.9e6,
        bond=1, bond_args=f"{pb[0]} {pb[1]} chain ids 1 {n} open")
    o = outputs(tmp_path)
    exact = exact_limit(tmp_path, 9.9e6, 0.0, [(k, k + 1) for k in range(n - 1)], pb)
    print(f"stiff bonds: estimate {o['dt_crit']:.5g} s (kind {o['kind']:.0f}, dof {o['dof']:.0f}), exact {exact:.5g} s, "
          f"ratio {o['dt_crit'] / exact:.3f}")
    assert o["kind"] == 3 and o["bonds"] == n - 1
    assert o["dt_crit"] <= exact * (1 + 1e-9)
    assert o["dt_crit"] >= 0.4 * exact


def test_same_estimate_at_one_and_two_ranks(tmp_path, engine):
    x, y, r, types = cluster(3)
    got = []
    for np_ in (1, 2):
        folder = tmp_path / f"np{np_}"
        folder.mkdir()
        write_data(folder / "disks.data", np.column_stack([x, y]), 2 * r, RHO, BOX, types=types, ntypes=2)
        run_deck(folder, np_, engine=engine, kn22=5e8, kn12=5e8, kn11=5e8, kt22=5e7, gn22=2e4,
            args="fraction 0.3", wall=1)
        got.append(outputs(folder))
    assert got[0]["dt_crit"] == pytest.approx(got[1]["dt_crit"], rel=1e-13)
    assert got[0]["dt"] == got[1]["dt"]  # rounded to 3 digits: the same time step
    assert got[0]["contacts"] == got[1]["contacts"]


def test_fraction_sets_the_time_step(tmp_path, engine, ranks):
    r, kn = 0.003, 5e8
    res = run_disks(tmp_path, ranks, [(-r, 0.0), (r, 0.0)], 2 * r, engine=engine, types=[1, 1], kn11=kn, args="fraction 0.3",
                    dt=1e-3)
    o = outputs(tmp_path)
    assert 0.3 * 0.99 * o["dt_crit"] <= o["dt"] <= 0.3 * o["dt_crit"]
    assert f"{o['dt']:.3g}" == f"{o['dt']:.12g}"  # three significant digits
    assert o["fraction"] == pytest.approx(o["dt"] / o["dt_crit"], rel=1e-12)
    assert "(set by 'fraction 0.3')" in res.output


def test_stops_above_the_limit_naming_the_spring(tmp_path, engine, ranks):
    r, kn = 0.003, 5e8
    m = math.pi * r * r * RHO
    limit = 2 * math.sqrt(0.5 * m / kn)
    res = run_disks(tmp_path, ranks, [(-r, 0.0), (r, 0.0)], 2 * r, engine=engine, types=[1, 1], kn11=kn, dt=1.2 * limit,
                    check=False)
    msg = error_message(res)
    print(msg)
    assert "Fix timestep/critical dtc: the time step" in msg
    assert "is at or above the stable limit: critical time step" in msg
    assert "set by the translation of atom ID" in msg and "its pair contact with atom ID" in msg


def test_warns_above_the_safety_fraction(tmp_path):
    r, kn = 0.003, 5e8
    limit = 2 * math.sqrt(0.5 * math.pi * r * r * RHO / kn)
    res = run_disks(tmp_path, 1, [(-r, 0.0), (r, 0.0)], 2 * r, types=[1, 1], kn11=kn, dt=0.9 * limit)
    assert any("is above 0.8 of the critical time step" in w for w in res.warnings()), res.warnings()
    quiet = run_disks(tmp_path / "w95", 1, [(-r, 0.0), (r, 0.0)], 2 * r, types=[1, 1], kn11=kn, dt=0.9 * limit,
                      args="warn 0.95")
    assert not any("timestep/critical" in w for w in quiet.warnings())


def test_contact_forming_mid_run_is_caught(tmp_path, engine, ranks):
    """Two disks approach (no contact at the setup: no limit); the every-N check
    sees the contact form.  With a fixed time step above its limit the run stops
    at that check; with 'reset every' the time step follows the estimate."""
    r, kn, v = 0.003, 5e8, 0.5
    xy, vel = [(-r - 0.002, 0.0), (r + 0.002, 0.0)], [(v, 0.0), (-v, 0.0)]
    limit = 2 * math.sqrt(0.5 * math.pi * r * r * RHO / kn)
    for name, args, check in (("stop", "every 10", False), ("reset", "every 10 fraction 0.3 reset every", True)):
        folder = tmp_path / name
        folder.mkdir()
        write_data(folder / "disks.data", np.array(xy), 2 * r, RHO, BOX, types=[1, 1], velocities=np.array(vel),
                   ntypes=2)
        res = run_deck(folder, ranks, engine=engine, check=check, kn11=kn, dt=1.5 * limit, steps=2000,
                  freeze=0, args=args)
        assert "no spring acts on the group" in res.output
        if name == "stop":
            msg = error_message(res)
            step = int(msg.split("(step ")[1].split(")")[0])
            print(f"stopped at step {step}: {msg}")
            assert "at or above the stable limit" in msg and step % 10 == 0
            # the contact forms within reach of the skin at t = (0.004 - skin) / (2 v)
            assert step * 1.5 * limit >= (0.004 - SKIN) / (2 * v) - 10 * 1.5 * limit
        else:
            o = outputs(folder)
            assert o["dt"] == pytest.approx(0.3 * limit, rel=0.01) and o["dt"] <= 0.3 * limit


ERRORS = [
    ("fraction 1.5", "keyword 'fraction' must be in (0,1), got 1.5"),
    ("fraction abc", "keyword 'fraction' must be a number, got 'abc'"),
    ("fraction", "keyword 'fraction' needs a fraction in (0,1)"),
    ("every -3", "keyword 'every' must be >= 0, got -3"),
    ("warn 0", "keyword 'warn' must be in (0,1], got 0"),
    ("unstable maybe", "keyword 'unstable' needs 'error' or 'warn', got 'maybe'"),
    ("reach -1", "keyword 'reach' must be >= 0 or 'skin', got -1"),
    ("reach 0.01", "keyword 'reach' 0.01 is larger than the neighbor skin 0.001"),
    ("reset once", "keyword 'reset' needs 'fraction' (the time step it sets)"),
    ("fraction 0.3 reset sometimes", "keyword 'reset' needs 'run', 'once' or 'every', got 'sometimes'"),
    ("fraction 0.3 reset every every 0", "keyword 'reset every' needs 'every' > 0"),
    ("fraction 0.9", "keyword 'fraction' 0.9 is not below the warning fraction 0.8 (default)"),
    ("colour blue", "unknown keyword 'colour'"),
]


@pytest.mark.parametrize("args,message", ERRORS, ids=[e[0] for e in ERRORS])
def test_argument_errors(tmp_path, ranks, args, message):
    r = 0.003
    res = run_disks(tmp_path, ranks, [(-r, 0.0), (r, 0.0)], 2 * r, types=[1, 1], args=args, check=False)
    msg = error_message(res)
    assert msg.startswith("ERROR: Fix timestep/critical dtc: " + message), msg

"""Where LIGGGHTS 3.8 and LAMMPS agree and where their laws part (issue 16; docs/lammps.md
"Where the engines' laws part").

1. The same scene step by step (tests/styles/decks/engines_trajectory.in: a generated bag,
   the bonded chain of fix bag/chain, two fix wall/servo plates, fix damping/cundall, the
   paper's linear law): without friction the two engines' trajectories are the same to the
   last bit over 2000 steps, so every style of the package and the normal law are the same
   in both.  The second method is the other engine.
2. With friction they part, and the contact probe (decks/contact_probe.in: two disks held
   by fix move) shows where, against the closed form kt * slip velocity * dt per step:
   a pure slide gives the same spring in both engines; a turning disk's slip velocity is
   w (R - delta/2) in LIGGGHTS (the contact point) and w R in LAMMPS 29 Sep 2021 (the
   disk's surface), while both apply the torque at R - delta/2.  At the paper test's
   overlaps (delta/R ~ 1e-4) that is a 5e-5 difference of the rolling part of the slip.
   Both cap the tangential force at mu times the whole normal force, spring plus dashpot
   (the rule the segment contacts' replicas of the pair contacts follow in each engine).
"""
from __future__ import annotations

import re
import subprocess
import sys

import numpy as np
import pytest

from conftest import run
from soilbag.io.readers import read_dump, read_table
from soilbag.io.runner import engine_available

R, DELTA, KT, DT = 0.01, 1e-3, 5e5, 1e-6


def both_engines():
    if not (engine_available("liggghts") and engine_available("lammps")):
        pytest.skip("needs both drivers (CMake found no LAMMPS: apt-get install lammps liblammps-dev libfmt-dev)")


COLUMNS = ("id", "x", "y", "vx", "vy", "fx", "fy", "omegaz")


def read_traj(path):
    """{step: array of rows id x y vx vy fx fy omegaz}, rows sorted by ID."""
    return {f.step: np.column_stack([f[c] for c in COLUMNS]) for f in (fr.sorted_by("id") for fr in read_dump(path))}


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    folder = tmp_path_factory.mktemp("engines_bag")
    subprocess.run([sys.executable, "-m", "soilbag", "generate", "--out", str(folder / "bag.data"), "--B", "0.2",
                    "--H", "0.06", "--count", "100", "--seed", "3"], check=True, capture_output=True)
    return folder


def trajectories(bag, tmp_path, **variables):
    out = {}
    for engine in ("liggghts", "lammps"):
        folder = tmp_path / engine
        run("engines_trajectory.in", folder, engine=engine, scenedir=bag, out=folder, **variables)
        out[engine] = read_traj(folder / "traj.dump")
    return out["liggghts"], out["lammps"]


def test_without_friction_the_engines_integrate_the_same_scene_to_the_last_bit(bag, tmp_path):
    both_engines()
    lig, lmp = trajectories(bag, tmp_path, mu_ss=0, steps=2000, every=20)
    assert sorted(lig) == sorted(lmp) and len(lig) == 101
    moved = np.abs(lig[2000][:, 1:3] - lig[0][:, 1:3]).max()
    assert moved > 1e-4                                    # the soil and the bag moved (m)
    for step in lig:
        a, b = lig[step], lmp[step]
        np.testing.assert_array_equal(a[:, 0], b[:, 0])
        assert np.abs(a[:, 1:3] - b[:, 1:3]).max() <= 1e-15, step            # positions, m
        fmax = np.abs(a[:, 5:7]).max()
        assert np.abs(a[:, 5:7] - b[:, 5:7]).max() <= 1e-12 * fmax, step     # forces
        assert np.abs(a[:, 7] - b[:, 7]).max() <= 1e-12 * (np.abs(a[:, 7]).max() + 1e-300), step


def test_with_friction_the_engines_part_from_the_first_steps_and_more_when_disks_turn(bag, tmp_path):
    """Friction on: the trajectories part at once (above round-off, 1e-16), by far more when
    the disks turn (the slip velocity's rolling part, probe below) than when fix nve keeps
    them from turning (left: the rotation of the spring with the contact, kept at its length
    in LAMMPS, projected in LIGGGHTS)."""
    both_engines()
    parted = {}
    for turning in (1, 0):
        lig, lmp = trajectories(bag, tmp_path / f"turning{turning}", mu_ss=0.2, turning=turning, steps=10, every=1)
        parted[turning] = max(np.abs(lig[s][:, 5:7] - lmp[s][:, 5:7]).max() / np.abs(lig[s][:, 5:7]).max()
                              for s in (2, 3, 4, 5))
    assert parted[0] > 1e-12 and parted[1] > 1e-12
    assert parted[1] > 10 * parted[0]


@pytest.mark.parametrize("engine", ["liggghts", "lammps"])
def test_contact_probe_slide_and_turn_against_the_closed_form(tmp_path, engine):
    if not engine_available(engine):
        pytest.skip(f"{engine} driver not built")
    # a pure slide: the spring grows by kt vy dt per step in both engines
    run("contact_probe.in", tmp_path / "slide", engine=engine, vy1=0.1, steps=5)
    d = read_table(tmp_path / "slide" / "probe.txt")
    last = d["step[-]"] == 5
    slid = 0.1 * DT * 5
    spring = KT * slid
    assert d["tz1[N*m]"][last][0] == pytest.approx(spring * (R - DELTA / 2), rel=1e-6)
    # fy: the spring, and the normal force kn delta turned by the slide's angle slid / (2R - delta)
    assert d["fy1[N]"][last][0] == pytest.approx(-spring + 1e6 * DELTA * slid / (2 * R - DELTA), rel=1e-6)
    assert d["fx1[N]"][last][0] == pytest.approx(1e6 * DELTA, rel=1e-6)
    # a disk turning about its own centre at w: slip velocity w * arm, torque at R - delta/2 on both
    w = 10.0
    run("contact_probe.in", tmp_path / "turn", engine=engine, w1=w, steps=5)
    d = read_table(tmp_path / "turn" / "probe.txt")
    last = d["step[-]"] == 5
    arm = {"liggghts": R - DELTA / 2, "lammps": R}[engine]
    fy = d["fy1[N]"][last][0]
    assert fy == pytest.approx(KT * w * arm * DT * 5, rel=1e-6)
    assert d["tz1[N*m]"][last][0] == pytest.approx(-fy * (R - DELTA / 2), rel=1e-6)
    assert d["tz2[N*m]"][last][0] == pytest.approx(-fy * (R - DELTA / 2), rel=1e-6)


def test_the_coulomb_limit_is_mu_times_the_spring_plus_the_dashpot(tmp_path, engine):
    """Disk 1 pressed into disk 2 at 0.5 m/s while sliding past it at 1 m/s, a
    normal dashpot (gn = 2000 1/s) and mu = 1e-4: the contact slides from the
    first step, and its tangential force (torque / (R - delta/2)) is
    mu (kn delta - gn m_eff v_n) in both engines, 16 % above mu kn delta."""
    if not engine_available(engine):
        pytest.skip(f"{engine} driver not built")
    kn, gn, mu, vx, vy = 1e6, 2000.0, 1e-4, -0.5, 1.0
    run("contact_probe.in", tmp_path, engine=engine, vx1=vx, vy1=vy, gn=gn, mu=mu, steps=3)
    d = read_table(tmp_path / "probe.txt")
    meff = 0.5 * np.pi * R * R * 1000.0           # two equal disks of 1000 kg/m^3 (2D mass)
    for k in (1, 2, 3):
        row = d["step[-]"] == k
        p = np.array([2 * R - DELTA + vx * DT * k, vy * DT * k])  # disk 1 (fix move), disk 2 at the origin
        r = np.hypot(*p)
        delta, n = 2 * R - r, p / r
        vn = vx * n[0] + vy * n[1]
        limit = mu * (kn * delta - gn * meff * vn)
        ft = abs(d["tz1[N*m]"][row][0]) / (R - delta / 2)
        assert ft == pytest.approx(limit, rel=1e-9), (k, ft, limit, mu * kn * delta)
        assert ft > 1.1 * mu * kn * delta


def test_the_threshold_deck_runs_in_lammps_and_its_servo_holds_the_preload(tmp_path):
    """decks/extreme/in.threshold (the stability study's blow-up deck) in LAMMPS on a sample
    prepared in LAMMPS: 4000 steps at dt = 2e-6 s, the top plate's servo holds its preload."""
    if not engine_available("lammps"):
        pytest.skip("lammps driver not built")
    from reduced_bag import prepare
    from soilbag.io.runner import ROOT, run_deck
    prepare(tmp_path, 1, "lammps")
    run_deck(ROOT / "decks/extreme/in.threshold", tmp_path / "thr", engine="lammps", timeout=300,
             variables={"libdir": ROOT / "decks/lib", "scenedir": tmp_path, "out": tmp_path / "thr",
                        "steps": 4000, "dt": 2e-6, "preload": 800})
    d = read_table(tmp_path / "thr" / "threshold.txt")
    assert np.all(np.isfinite(d["E_kin[J]"]))
    assert d["F_top[N]"][-1] == pytest.approx(800, rel=0.05)


@pytest.mark.parametrize("engine", ["liggghts", "lammps"])
def test_bag_demo_settles_onto_its_floor_in_either_engine(tmp_path, engine):
    """decks/bag_demo in both engines: the particles' weight is the 2D disks' mass times g
    (pi r^2 rho per metre), and once the filled bag has settled the floor carries it."""
    if not engine_available(engine):
        pytest.skip(f"{engine} driver not built")
    from soilbag.io.runner import ROOT, run_deck
    res = run_deck(ROOT / "decks/bag_demo/in.bag_demo", tmp_path, engine=engine, timeout=300,
                   variables={"libdir": ROOT / "decks/lib", "out": tmp_path, "time": 0.4})
    created = [int(n) for n in re.findall(r"Created (\d+) atoms", res.output)]
    n_soil = created[-1]                                  # the lattice inside the bag (the bag: 180 singles)
    assert created.count(1) >= 180
    d = read_table(tmp_path / "bag.txt")
    assert n_soil > 100
    assert d["W[N]"][-1] == pytest.approx(9.81 * (180 * np.pi * 0.0025 ** 2 * 440 + n_soil * np.pi * 0.0045 ** 2 * 2650),
                                          rel=1e-9)
    assert d["F_floor[N]"][-5:].mean() == pytest.approx(d["W[N]"][-1], rel=0.02)
    assert d["T_mean[N]"][-1] > 0 and d["broken[-]"][-1] == 0

"""The segment contacts of fix bag/chain (keyword 'segments'), at 1 and 2 ranks,
against independent answers: the lever rule and overlap = F/k of a disk pressed
onto a bond, the Love-Weber stress of that contact, a constant normal force and
Coulomb friction mu N for a disk sliding over the nodes of a straight chain,
the momentum balance of every contact, energy conservation of a disk riding a
free chain (energies computed here from the dumped positions), a disk held
above a gap wider than itself, two rings pressed together, the exact
continuation from a restart file, the critical time step of a segment spring,
and the error messages.

Scenes: the paper's bag particles (d = 5 mm, 440 kg/m^3) as type 1, disks of
type 2 (2650 kg/m^3), the pair contacts of the linear law (LIGGGHTS' pair_style
gran hooke/stiffness, LAMMPS' pair_style granular hooke) and the same law for
the segments.  The chains of the 2-rank runs cross x = 0, where the processor
grid splits the box.  Every test runs in both engines (``engine``), with the
same expected values and tolerances; the error messages differ where the
engines' pair styles do.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from bag_chain_helpers import thermo_blocks
from conftest import error_message, run
from soilbag.io.runner import LOG_FILES, engine_available
from soilbag.io.bagdata import write_data
from soilbag.io.readers import read_dump

RB, RHO_B, RHO_S = 0.0025, 440.0, 2650.0
BOX = ((-0.08, 0.08), (-0.04, 0.04), (-0.0025, 0.0025))       # 2 ranks: split at x = 0
BOX_TALL = ((-0.08, 0.08), (-0.06, 0.16), (-0.0025, 0.0025))  # 2 ranks: split at y = 0.05
KN = 9.9e6          # bag-soil normal stiffness of the paper (per metre)
KN_BB = 5e6         # bag-bag
P = "ERROR: Fix bag/chain bag: keyword 'segments': "


def disk_mass(r, rho=RHO_S):
    return math.pi * r * r * rho


def frames(folder, name="traj.dump"):
    """Dump frames as (step, dict of columns sorted by atom ID)."""
    out = []
    for fr in read_dump(folder / name):
        order = np.argsort(fr.columns["id"])
        out.append((fr.step, {k: np.asarray(v)[order] for k, v in fr.columns.items()}))
    return out


def log_file(folder):
    """The log of the engine that ran in ``folder``."""
    logs = [folder / name for name in LOG_FILES.values() if (folder / name).is_file()]
    assert len(logs) == 1, f"expected one engine log in {folder}, found {logs}"
    return logs[0]


def last_thermo(folder):
    """The first run's thermo block with LIGGGHTS' column names (bag_chain_helpers.thermo_blocks)."""
    return thermo_blocks(folder)[0]


def assert_split(folder, ranks):
    """At 2 ranks both own atoms (the scene crosses the processors' boundary)."""
    if ranks > 1:
        lows = [float(l.split()[5]) for l in log_file(folder).read_text().splitlines()
                if l.startswith("Nlocal:")]
        assert lows and min(lows) >= 1, "a rank owns no atom: the scene does not cross the ranks' boundary"


def segment_distance(p, a, b):
    d = b - a
    s = np.clip(np.dot(p - a, d) / np.dot(d, d), 0.0, 1.0)
    return np.linalg.norm(p - a - s * d), s


# ---------------------------------------------------------------------------
# A disk pressed onto a bond: lever rule, overlap = F / k, stress

@pytest.mark.parametrize("t,ranks", [(0.3, 1), (0.75, 1), (0.01, 1), (0.3, 2), (0.01, 2)])
def test_disk_pressed_onto_a_bond_lever_rule_and_overlap(tmp_path, engine, ranks, t):
    """Bond of 10 mm from (-5, 0) to (5, 0) mm (across the ranks' boundary at 2
    ranks), disk of r = 3 mm pressed down by F = 30 N/m at parameter t, viscous
    damping until it rests.  At t = 0.01 the disk also overlaps bag particle A:
    its pair contact and the rule's node term then cancel, and the bond still
    carries the capsule's lever-rule shares."""
    length, rp, force = 0.010, 0.003, 30.0
    x = np.array([[-0.005, 0.0], [0.005, 0.0], [-0.005 + t * length, RB + rp + 1e-6]])
    write_data(tmp_path / "disk.data", x, [2 * RB, 2 * RB, 2 * rp], [RHO_B, RHO_B, RHO_S], BOX, types=[1, 1, 2],
               ntypes=2)
    run("bag_chain_segments_disk.in", tmp_path, np=ranks, engine=engine, fy=-force, gamma=500, steps=20000, stress=1)
    assert_split(tmp_path, ranks)
    (_, f), = frames(tmp_path, "final.dump")
    xa, xb, xp = (np.array([f["x"][k], f["y"][k]]) for k in range(3))
    dist, s = segment_distance(xp, xa, xb)
    overlap = RB + rp - dist
    print(f"t = {t}: overlap {overlap:.6e} m (F/k = {force / KN:.6e}), forces on A {f['fy'][0]:.9f}, "
          f"B {f['fy'][1]:.9f} N/m")
    assert s == pytest.approx(t, abs=1e-9)
    assert overlap == pytest.approx(force / KN, rel=1e-8)
    if t == 0.01:
        assert np.hypot(*(xp - xa)) < RB + rp  # the pair contact with A is on
    # the disk rests: the contact force balances the load
    assert f["fy"][2] == pytest.approx(0.0, abs=1e-9 * force)
    assert f["fy"][0] == pytest.approx(-(1 - t) * force, rel=1e-9)
    assert f["fy"][1] == pytest.approx(-t * force, rel=1e-9)
    assert np.abs(f["fx"]).max() < 1e-9 * force and np.abs(f["tqz"]).max() < 1e-12
    th = last_thermo(tmp_path)
    # Love-Weber stress of the whole box (V = 1e-4 m^3): the contact's branch from
    # the bond axis to the disk centre, compression positive
    assert th["sr[1][2]"][-1] == pytest.approx(force * (xp[1] - xa[1]) / 1e-4, rel=1e-8)
    assert th["sr[1][1]"][-1] == pytest.approx(0.0, abs=1e-6)


# ---------------------------------------------------------------------------
# A disk sliding over the nodes of a straight chain

SLIDE_N, SLIDE_DRIVE, SLIDE_MU = 10.0, 15.0, 0.3


def slide_scene(folder, n=11, spacing=0.007, rp=0.002, x0=-0.020):
    """n bag particles from x = -35 mm at 7 mm (gaps of 2 mm under a 4 mm disk),
    the disk resting on the chain at x0 (from -20 mm it slides across x = 0)."""
    x = [[-0.035 + k * spacing, 0.0] for k in range(n)] + [[x0, RB + rp - 2e-6]]
    write_data(folder / "slide.data", np.array(x), [2 * RB] * n + [2 * rp], [RHO_B] * n + [RHO_S], BOX,
               types=[1] * n + [2], ntypes=2)
    return n


def slide_vars(**kw):
    v = dict(data="slide.data", nbag=11, kt=9.9e5, mu=SLIDE_MU, gn=5e4, fx=SLIDE_DRIVE, fy=-SLIDE_N, gamma=0,
             steps=14000, every=20, dump=1)
    v.update(kw)
    return v


def test_disk_sliding_over_nodes_feels_a_constant_normal_force_and_mu_n(tmp_path, engine, ranks):
    """Normal load N = 10 N/m and a drive of 15 N/m (more than 3 mu N: the disk
    slides while it spins up).  Once the impact of the start has died out (the
    law's normal dashpot), the contact force on the disk is N normal to the
    chain and mu N against the motion at every step, over 4 nodes; every
    contact's forces and torques sum to zero with their moments."""
    n = slide_scene(tmp_path)
    run("bag_chain_segments_disk.in", tmp_path, np=ranks, engine=engine, **slide_vars())
    assert_split(tmp_path, ranks)
    fr = frames(tmp_path)
    xs, normal, fric, lz = [], [], [], []
    for step, f in fr:
        fy = f["fy"][n] + SLIDE_N         # contact force on the disk: total minus the load
        fx = f["fx"][n] - SLIDE_DRIVE
        xs.append(f["x"][n])
        if step >= 4000:
            normal.append(fy)
            fric.append(fx)
        # angular momentum balance of the contact forces about the origin (bag
        # particles are not integrated: their forces are the contacts')
        cfx, cfy = np.array(f["fx"], dtype=float), np.array(f["fy"], dtype=float)
        cfx[n], cfy[n] = fx, fy
        lz.append(np.sum(f["x"] * cfy - f["y"] * cfx + f["tqz"]) / (SLIDE_N * 0.04))
    normal, fric = np.array(normal), np.array(fric)
    crossed = sum(1 for k in range(n) if min(xs) < -0.035 + 0.007 * k < max(xs))
    print(f"nodes crossed {crossed}; normal force {normal.min():.12f}..{normal.max():.12f} N/m; "
          f"friction/normal {(-fric / normal).min():.12f}..{(-fric / normal).max():.12f}; "
          f"moment balance {np.abs(lz).max():.1e}")
    assert crossed >= 4 and min(xs) < 0 < max(xs)
    assert np.abs(normal - SLIDE_N).max() < 1e-8 * SLIDE_N
    assert np.abs(-fric - SLIDE_MU * normal).max() < 1e-8 * SLIDE_N
    assert np.abs(lz).max() < 1e-12


def test_without_segments_the_sliding_disk_falls_into_the_gaps(tmp_path, engine):
    """The same scene with the paper's model: the normal force jumps at the gaps
    (the check above would fail)."""
    n = slide_scene(tmp_path)
    run("bag_chain_segments_disk.in", tmp_path, np=1, engine=engine, **slide_vars(segments=0))
    normal = np.array([f["fy"][n] + SLIDE_N for step, f in frames(tmp_path) if step >= 4000])
    print(f"normal force without segments {normal.min():.1f}..{normal.max():.1f} N/m")
    assert np.abs(normal - SLIDE_N).max() > 10 * SLIDE_N


# ---------------------------------------------------------------------------
# Energy: a disk riding a free chain (no damping, no friction)

def free_chain_scene(folder, n=15, spacing=0.006, rp=0.003):
    x = [[-0.042 + k * spacing, 0.0] for k in range(n)] + [[-0.02, RB + rp + 1e-4]]
    v = np.zeros((n + 1, 2))
    v[-1] = (1.0, -0.05)
    write_data(folder / "free.data", np.array(x), [2 * RB] * n + [2 * rp], [RHO_B] * n + [RHO_S], BOX,
               types=[1] * n + [2], ntypes=2, velocities=v)
    return n


def total_energy(folder, n, fy_disk):
    """E_kin (with disk rotation m r^2 / 4 w^2) + bond energy (f_bag[14]) + the
    contacts computed here: pair overlaps 1/2 k d^2, and per segment the rule's
    1/2 k (d_capsule^2 - d_A^2 - d_B^2) + the load's potential."""
    th = last_thermo(folder)
    bond = dict(zip(th["Step"], th["bag[14]"]))
    out = []
    y0 = None
    for step, f in frames(folder):
        x = np.column_stack([f["x"], f["y"]])
        r, m, t = f["radius"], f["mass"], f["type"].astype(int)
        e = 0.5 * np.sum(m * (f["vx"] ** 2 + f["vy"] ** 2)) + 0.25 * np.sum(m * r * r * f["omegaz"] ** 2)
        for i in range(len(x)):
            d = r[i] + r[i + 1:] - np.hypot(*(x[i + 1:] - x[i]).T)
            k = np.where((t[i] == 1) & (t[i + 1:] == 1), KN_BB, KN)
            e += np.sum(0.5 * k * np.clip(d, 0, None) ** 2)
        p = x[n]
        for a in range(n - 1):
            dist, _ = segment_distance(p, x[a], x[a + 1])
            dc = r[n] + RB - dist
            if dc > 0:
                da = max(r[n] + RB - np.linalg.norm(p - x[a]), 0.0)
                db = max(r[n] + RB - np.linalg.norm(p - x[a + 1]), 0.0)
                e += 0.5 * KN * (dc * dc - da * da - db * db)
        if y0 is None:
            y0 = p[1]
        e += -fy_disk * (p[1] - y0) + bond[step]
        out.append(e)
    return np.array(out), frames(folder)[-1][1]["x"][n]


def test_energy_is_conserved_for_a_disk_riding_a_free_chain(tmp_path, engine, ranks):
    """A disk pushed onto a free chain (15 bag particles, bonds and contacts
    without dashpots or friction) by 5 N/m while moving along it at 1 m/s: it
    rides the bending chain over 4 nodes.  Total energy is constant to the
    integrator's error, which shrinks with the time step."""
    devs = {}
    for dt in ((1e-6, 2e-6) if ranks == 1 else (1e-6,)):
        folder = tmp_path / f"dt{dt:g}"
        folder.mkdir(parents=True)
        n = free_chain_scene(folder)
        run("bag_chain_segments_free.in", folder, np=ranks, engine=engine, fy_disk=-5, dt=dt, steps=int(0.03 / dt),
            every=int(1e-4 / dt))
        assert_split(folder, ranks)
        e, x_end = total_energy(folder, n, -5.0)
        devs[dt] = np.abs(e - e[0]).max() / e[0]
        print(f"dt {dt:g} s: energy {e[0]:.6g} J/m, largest deviation {devs[dt]:.2e} of it; disk from x = -0.02 "
              f"to {x_end:.4f} m")
        assert x_end > 0.004
    assert devs[1e-6] < 1e-5
    if 2e-6 in devs:
        assert devs[2e-6] > 1.5 * devs[1e-6]


# ---------------------------------------------------------------------------
# A gap wider than the disk

@pytest.mark.parametrize("segments,ranks", [(0, 1), (1, 1), (1, 2)])
def test_disk_passes_a_wide_gap_without_segments_and_is_held_with_them(tmp_path, engine, ranks, segments):
    """Two bag particles 12 mm apart (a 7 mm gap), a 5 mm disk pushed into the
    gap by 30 N/m."""
    rp, force = 0.0025, 30.0
    x = np.array([[-0.006, 0.0], [0.006, 0.0], [0.0, 0.006]])
    write_data(tmp_path / "disk.data", x, [2 * RB] * 3, [RHO_B, RHO_B, RHO_S], BOX, types=[1, 1, 2], ntypes=2)
    run("bag_chain_segments_disk.in", tmp_path, np=ranks, engine=engine, fy=-force, gamma=60, steps=40000,
        segments=segments)
    assert_split(tmp_path, ranks)
    (_, f), = frames(tmp_path, "final.dump")
    y = f["y"][2]
    print(f"segments {segments}: disk at y = {y:.6e} m")
    if segments:
        assert y == pytest.approx(RB + rp - force / KN, rel=1e-9)
    else:
        assert y < -rp


# ---------------------------------------------------------------------------
# Two rings pressed together (bag on bag)

RING_N, RING_SPACING, RING_LOAD = 20, 0.014, 5.0


def rings_scene(folder):
    """Ring A (IDs 1-20) around the origin, ring B (21-40) above it with its
    lowest particle over the middle of A's top bond (spacing 14 mm: gaps of 9 mm,
    wider than a particle); a soil disk (41) at A's centre."""
    n, r = RING_N, RING_SPACING * RING_N / (2 * math.pi)
    dth = 2 * math.pi / n
    a = [(r * math.cos(math.pi / 2 + (k + 0.5) * dth), r * math.sin(math.pi / 2 + (k + 0.5) * dth)) for k in range(n)]
    yb = r * math.cos(dth / 2) + 2 * RB + 1e-4 + r
    b = [(r * math.cos(-math.pi / 2 + k * dth), yb + r * math.sin(-math.pi / 2 + k * dth)) for k in range(n)]
    write_data(folder / "rings.data", np.array(a + b + [(0.0, 0.0)]), [2 * RB] * (2 * n) + [0.004],
               [RHO_B] * (2 * n) + [RHO_S], BOX_TALL, types=[1] * (2 * n) + [2], ntypes=2)
    return -r * math.cos(dth / 2) - RB  # floor touching A's lowest particles


def inside(poly, p):
    c = False
    for (x1, y1), (x2, y2) in zip(poly, np.roll(poly, -1, axis=0)):
        if (y1 > p[1]) != (y2 > p[1]) and p[0] < x1 + (p[1] - y1) * (x2 - x1) / (y2 - y1):
            c = not c
    return c


@pytest.mark.parametrize("segments", [0, 1])
def test_two_rings_pressed_together_do_not_interpenetrate(tmp_path, engine, ranks, segments):
    """Ring B pushed onto ring A (on a fixed floor) by 5 N/m in total, local
    damping 0.3.  Without segments B's lowest particle drops through A's gap and
    the rings interlock; with them no particle of either ring enters the other's
    polygon, and the contact force between the rings (fix output: force on each
    chain from the other) equals the load.  The leak check of A's soil disk
    reports every bond beyond the gap rule's limit without segments, none with
    them (a segment closes the gap)."""
    if ranks == 2 and not segments:
        pytest.skip("the paper model's failure is shown at 1 rank")
    floor = rings_scene(tmp_path)
    n = RING_N
    run("bag_chain_segments_free.in", tmp_path, np=ranks, engine=engine, data="rings.data", segments=segments,
        nchains=2,
        chains=f"chain ids 1 {n} closed chain ids {n + 1} {2 * n} closed", pb_kn=1e10, pb_ks=1e9, floor=floor,
        floor_on=1, fy_top=-RING_LOAD, top_first=n + 1, top_last=2 * n, alpha=0.3, dt=2e-6, steps=40000,
        every=2000, leak=1)
    assert_split(tmp_path, ranks)
    crossing = 0
    for step, f in frames(tmp_path):
        x = np.column_stack([f["x"], f["y"]])
        ra, rb = x[:n], x[n:2 * n]
        crossing = max(crossing, sum(inside(ra, p) for p in rb) + sum(inside(rb, p) for p in ra))
    th = last_thermo(tmp_path)
    leaks = th["leaks"][-1]  # f_bag[44], bonds beyond the leak limit (two chains: 3 blocks of 14, then 2 entries)
    print(f"segments {segments}: most particles inside the other ring {crossing}; bonds beyond the leak limit "
          f"{leaks:g}")
    if not segments:
        assert crossing > 0 and leaks == 2 * n
        return
    assert crossing == 0 and leaks == 0
    on_b = np.mean(th["sg12"][-8:])  # force on chain 2 from other chains, y (mean over the last 16000 steps)
    on_a = np.mean(th["sg8"][-8:])
    print(f"contact force on ring B {on_b:.6f} N/m, on ring A {on_a:.6f} N/m (load {RING_LOAD})")
    assert on_b == pytest.approx(RING_LOAD, rel=5e-3)
    assert on_a == pytest.approx(-on_b, rel=1e-9)
    assert th["sg2"][-1] >= 1  # bag-on-bag pairs touching


# ---------------------------------------------------------------------------
# Restart: the tangential history of the segment contacts

def test_restart_continues_the_sliding_contact_exactly(tmp_path, engine):
    """3000 steps, restart, 3000 steps equals 6000 uninterrupted ones (a disk
    rolling over node 6 with sticking friction: the histories of the capsules and
    of the node terms carry the tangential force).  The first half runs at 2
    ranks, and the disk crosses the ranks' boundary at x = 0 in it (the lists are
    rebuilt every 100 steps, so its records migrate); read at 1 and 2 ranks.  Defined after a 'run 0' (a new bag
    on purpose) the history is not read, and the run differs."""
    v = slide_vars(fx=2.0, gn=0, dump=0, every=1000, rebuild=100)
    for d in ("full", "half", "c1", "c2", "other"):
        (tmp_path / d).mkdir()
        slide_scene(tmp_path / d, x0=-1e-4)
    run("bag_chain_segments_disk.in", tmp_path / "full", np=1, engine=engine, **{**v, "steps": 6000})
    run("bag_chain_segments_disk.in", tmp_path / "half", np=2, engine=engine, **{**v, "steps": 3000, "write_restart": 1})
    (_, full), = frames(tmp_path / "full", "final.dump")
    law = dict(nbag=11, kt=9.9e5, mu=SLIDE_MU, gn=0, fx=2.0, fy=-SLIDE_N, steps=3000, rebuild=100)
    for d, np_, fixid in (("c1", 1, "bag"), ("c2", 2, "bag"), ("other", 1, "bag")):
        (tmp_path / d / "disk.restart").symlink_to(tmp_path / "half" / "disk.restart")
        assert_split(tmp_path / "half", 2)
        run("bag_chain_segments_disk_restart.in", tmp_path / d, np=np_, engine=engine, fixid=fixid,
            fresh=int(d == "other"), **law)
        (_, cont), = frames(tmp_path / d, "final.dump")
        assert full["x"][11] > 0 and cont["x"][11] > 0
        dx = max(np.abs(cont[c] - full[c]).max() for c in ("x", "y"))
        dw = np.abs(cont["omegaz"] - full["omegaz"]).max()
        print(f"{d}: positions within {dx:.1e} m, spins within {dw:.1e} rad/s")
        if d != "other":
            assert dx < 1e-14 and dw < 1e-9
        else:
            assert dx > 1e-10


# ---------------------------------------------------------------------------
# Critical time step

@pytest.mark.parametrize("segments", [0, 1])
def test_critical_timestep_includes_the_segment_springs(tmp_path, engine, segments):
    """A disk (r = 3 mm) on the middle of a 10 mm bond between two very heavy bag
    particles, segment stiffness 9.9e8 N/m: fix timestep/critical's limit is the
    disk's own spring, 2 sqrt(m / k), with segments; without them nothing touches
    the disk and the soft bond sets a limit thousands of times longer."""
    rp, kn = 0.003, 9.9e8
    x = np.array([[-0.005, 0.0], [0.005, 0.0], [-0.001, RB + rp - 1e-6]])
    write_data(tmp_path / "disk.data", x, [2 * RB, 2 * RB, 2 * rp], [1e9, 1e9, RHO_S], BOX, types=[1, 1, 2],
               ntypes=2)
    res = run("bag_chain_segments_disk.in", tmp_path, np=1, engine=engine, kn=kn, dtc=1, steps=10, every=10,
              segments=segments, rho_bag=1e9,
              dt=1e-7)
    dtc = last_thermo(tmp_path)["dtc"][-1]
    exact = 2 * math.sqrt(disk_mass(rp) / kn)
    print(f"segments {segments}: critical time step {dtc:.6e} s, 2 sqrt(m/k) = {exact:.6e} s")
    if segments:
        assert dtc == pytest.approx(exact, rel=5e-3) and dtc <= exact
        assert "1 pair contacts" in res.output
    else:
        assert dtc > 1000 * exact


# ---------------------------------------------------------------------------
# Errors

# where the engines' pair styles differ, the message names each one's own
KN_WHERE = {"liggghts": "fix property/global kn", "lammps": "pair_coeff 1 2: hooke kn"}
NEED_PAIR = {"liggghts": "needs pair_style gran model hooke/stiffness tangential history (the rule at the nodes "
                         "accounts for the pair contacts of the bag particles), no pair style",
             "lammps": "needs pair_style granular with, per type pair, hooke, tangential linear_history and damping "
                       "mass_velocity (the rule at the nodes accounts for the pair contacts of the bag particles), no "
                       "pair style"}
GHOST_COMMAND = {"liggghts": "communicate single cutoff ", "lammps": "comm_modify cutoff "}


@pytest.mark.parametrize("args,message", [
    ("segments type 2 kn 1e7", P + "type 2 has kn 1e+07, the pair contacts of types 1-2 have 9.9e+06 ({kn_where}): "
     "the segments need the pair contacts' law, since the rule at the nodes subtracts the pair contacts of the bag "
     "particles"),
    ("segments type 2 kn 9.9e6 mu 0.3", P + "type 2 has mu 0.3, the pair contacts of types 1-2 have 0"),
    ("segments type 3 kn 1e7", P + "'type' needs an atom type in 1..2, got '3'"),
    ("segments kn 1e7", P + "expected 'type T' before 'kn'"),
    ("segments type 2 kt 1e7", P + "type 2 needs 'kn'"),
    ("segments type 2 kn inf", P + "kn of type 2 must be a finite number, got 'inf'"),
    ("segments type 2 kn -1", P + "kn of type 2 must be > 0, got -1"),
    ("segments type 2 kn 9.9e6 type 2 kn 9.9e6", P + "type 2 is given twice"),
    ("segments", "ERROR: Fix bag/chain bag: keyword 'segments' needs 'type T kn value [kt value] [mu value] "
     "[gamman value] [gammat value]'"),
    ("segments type 2 kn 9.9e6 strength 1e6 1e6", "ERROR: Fix bag/chain bag: keyword 'segments' needs unbreakable "
     "bonds (a broken bond's segment would stay): drop 'strength'"),
])
def test_error_messages(tmp_path, engine, args, message):
    res = run("bag_chain_segments_errors.in", tmp_path, engine=engine, check=False, timeout=60,
              args=f"1e8 1e7 chain ids 1 2 open {args}")
    expected = message.format(kn_where=KN_WHERE[engine])
    assert error_message(res).startswith(expected), error_message(res)


@pytest.mark.parametrize("variables,message", [
    ({"pair": 0}, P + "{need_pair}"),
    ({"boundary": "p f p"}, "ERROR: Fix bag/chain bag: keyword 'segments' does not support periodic boundaries in x "
     "or y"),
    ({"extra": "fix x bag bag/chain/segments bag type 2 kn 9.9e6"}, "ERROR: Fix bag/chain/segments is created by fix "
     "bag/chain's keyword 'segments'; do not define it directly"),
])
def test_setup_errors(tmp_path, engine, variables, message):
    res = run("bag_chain_segments_errors.in", tmp_path, engine=engine, check=False, timeout=60, **variables)
    assert error_message(res).startswith(message.format(need_pair=NEED_PAIR[engine])), error_message(res)


@pytest.mark.parametrize("redefine", [0, 1])
def test_the_segment_contacts_go_with_their_bag(tmp_path, engine, redefine):
    """The companion fix bag/chain/segments lives as long as its fix bag/chain
    (LIGGGHTS deletes it in pre_delete, LAMMPS in the bag's destructor): after
    'unfix bag' its output f_bag_segments is gone; a bag redefined under the same
    ID has one again, which counts the disk's one contact, at 2 ranks."""
    then = "fix bag bag bag/chain " + SEG_LAW if redefine else "unfix bag"
    res = run("bag_chain_segments_errors.in", tmp_path, np=2, engine=engine, check=False, timeout=60, steps=100,
              extra=f'if "1 > 0" then "{then}" "variable nseg equal f_bag_segments[1]" '
                    '"thermo_style custom step v_nseg"')
    if redefine:
        assert res.returncode == 0, res.output[-2000:]
        assert list(thermo_blocks(tmp_path)[0]["nseg"]) == [1.0, 1.0]
    else:  # the variable names a fix that no longer exists (LIGGGHTS does not say which)
        expected = {"liggghts": "ERROR: Invalid fix ID in variable formula",
                    "lammps": "ERROR: Variable nseg: Invalid fix ID 'bag_segments' in variable formula"}[engine]
        assert error_message(res).startswith(expected), error_message(res)


def test_setup_error_with_energy_balance(tmp_path):
    """LIGGGHTS only: fix energy/balance is not in the LAMMPS build."""
    res = run("bag_chain_segments_errors.in", tmp_path, check=False, timeout=60, extra="fix eb all energy/balance")
    assert error_message(res).startswith(
        P + "fix energy/balance eb does not count the segment contacts' energy or dissipation, so its balance would "
        "be wrong; use one of them (the segment terms' elastic energy is f_bag_segments[4])"), error_message(res)


SEG_LAW = "1e8 1e7 chain ids 1 2 open segments type 2 kn 9.9e6"
LAMMPS_PAIR = "pair_coeff 1 2 hooke 9.9e6 {gn} tangential linear_history {kt} {xgt} 0"


@pytest.mark.parametrize("segment_law,pair_coeff,message", [
    ("gamman 10", LAMMPS_PAIR.format(gn=10, kt=0, xgt=0) + " damping velocity",
     "the pair contacts of types 1-2 have 'damping velocity'; the segments need 'damping mass_velocity' (the dashpot "
     "per effective mass, their gamman)"),
    ("", LAMMPS_PAIR.format(gn=0, kt=0, xgt=0) + " damping mass_velocity limit_damping",
     "the pair contacts of types 1-2 have 'limit_damping', which it does not support"),
    ("", LAMMPS_PAIR.format(gn=0, kt=0, xgt=0) + " damping mass_velocity rolling sds 1e5 0 0.1",
     "supports no rolling and no twisting model in the pair style"),
    ("gamman 10 gammat 5", LAMMPS_PAIR.format(gn=10, kt=0, xgt=0.5) + " damping mass_velocity",
     "type 2 has a tangential dashpot without a tangential spring (kt 0), which LAMMPS' linear_history does not "
     "define (the Coulomb limit divides by kt)"),
])
@pytest.mark.skipif(not engine_available("lammps"), reason="LAMMPS driver not built")
def test_lammps_pair_law_errors(tmp_path, segment_law, pair_coeff, message):
    """LAMMPS' pair granular has models the segments cannot replicate: refused by name."""
    res = run("bag_chain_segments_errors.in", tmp_path, engine="lammps", check=False, timeout=60,
              args=f"{SEG_LAW} {segment_law}", extra=pair_coeff)
    assert error_message(res).startswith(P + message), error_message(res)


def test_error_when_a_bond_outgrows_the_ghost_cutoff(tmp_path, engine, ranks):
    """The two bag particles fly apart (bonds of no stiffness): the cutoff the
    fix asked for (room for the bond to double) runs out, the run stops naming
    the bond and the cutoff to set, at 1 and 2 ranks."""
    res = run("bag_chain_segments_errors.in", tmp_path, np=ranks, engine=engine, check=False, timeout=60,
              args="1e-3 0 chain ids 1 2 open segments type 2 kn 9.9e6", v_apart=10, steps=10000, ghost_cutoff=0)
    msg = error_message(res)
    assert msg.startswith(P + "bond 1 of chain 1 (atoms 1-2): a particle of radius 0.003 touching it can be "), msg
    assert f"so a rank may miss the contact; raise the cutoff with '{GHOST_COMMAND[engine]}" in msg


# ---------------------------------------------------------------------------
# The example deck (decks/segments_demo): a coarse bag whose gaps are wider
# than the soil leaks without segments and holds with them.
@pytest.mark.parametrize("segments", [0, 1])
def test_the_example_deck_leaks_without_segments_and_holds_with_them(tmp_path, engine, segments):
    from soilbag.io.readers import read_table
    from soilbag.io.runner import ROOT, run_deck
    run_deck(ROOT / "decks" / "segments_demo" / "in.segments_demo", tmp_path, np=2, engine=engine,
             variables={"out": tmp_path, "libdir": ROOT / "decks" / "lib", "segments": segments})
    t = read_table(tmp_path / "segments.txt")
    outside, contacts = t["outside[-]"], t["contacts[-]"]
    print(f"segments {segments}: soil outside the bag at the end {outside[-1]:.0f}, segment contacts {contacts[-1]:.0f}")
    if segments == 0:
        assert outside[-1] >= 1 and contacts.max() == 0   # the soil runs out through the gaps
    else:
        assert outside.max() == 0 and contacts[-1] >= 1

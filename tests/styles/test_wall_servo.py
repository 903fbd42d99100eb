"""fix wall/servo through the driver, at 1 and 2 ranks, against independent answers:
springs in series, Coulomb friction on a rigid body, the restitution of a
no-tension spring-dashpot, LIGGGHTS' own fix wall/gran, and the tracking of a
load program on a packing."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

from conftest import DECKS, error_message, run
from soilbag.io.readers import read_dump, read_table
from soilbag.io.runner import ROOT
from wall_servo_helpers import (DONE, HOLD_PEAK, HOLD_TROUGH, LOADING, PRELOAD, UNLOADING, equilibrium_gap,
                                failures_of, restitution_no_tension, tracking_errors)

LIBDIR = ROOT / "decks" / "lib"


def series(*k):
    return 1.0 / sum(1.0 / x for x in k)


# --- springs in series -----------------------------------------------------------------

def test_single_disk_equilibrium_overlap(tmp_path, engine, ranks):
    """One disk between a fixed floor (k1) and a servo plate (k2, target F):
    at rest the two overlaps add up to F (1/k1 + 1/k2)."""
    F, k1, k2 = 500.0, 2e6, 5e6
    run("wall_servo_disks.in", tmp_path, np=ranks, engine=engine, width=0.05, mix=0.0, F=F, k1=k1, k2=k2)
    d = read_table(tmp_path / "plates.txt")
    overlap = 0.02 - (d["y_top[m]"][-1] - d["y_floor[m]"][-1])
    err = abs(overlap / (F * (1 / k1 + 1 / k2)) - 1)
    print(f"equilibrium overlap error {err:.2e}; floor force {d['F_floor[N]'][-1]:.12g} N")
    assert err < 1e-9
    assert d["F_top[N]"][-1] == pytest.approx(F, rel=1e-10)
    assert d["F_floor[N]"][-1] == pytest.approx(F, rel=1e-10)
    assert d["K_c[N/m]"][-1] == k2


@pytest.mark.parametrize("dim", [2, 3])
def test_row_of_disks_settles_on_the_rigid_plate_answer(tmp_path, engine, dim):
    """24 disks or spheres of two sizes with per-type floor stiffness, 1, 2 and
    3 ranks: the plate gap solves sum k_i max(0, 2 r_i - g) = F, the floor carries
    F, and the ranks agree to round-off over the whole history."""
    F, k1, k1b, k2 = 500.0, 2e6, 1e6, 5e6
    size = "area 0.12" if dim == 3 else "length 1.2"
    tables = {}
    for np_ in (1, 2, 3):
        folder = tmp_path / f"np{np_}"
        run("wall_servo_disks.in", folder, np=np_, engine=engine, dim=dim, F=F, k1=k1, k1b=k1b, k2=k2, size=size)
        tables[np_] = read_table(folder / "plates.txt")
    atoms = read_dump(tmp_path / "np1" / "final.dump")[-1]
    k_floor = np.where(atoms["type"] == 1, k1, k1b)
    gap = equilibrium_gap(atoms["radius"], 1 / (1 / k_floor + 1 / k2), F)
    d = tables[1]
    got = d["y_top[m]"][-1] - d["y_floor[m]"][-1]
    print(f"{dim}D: plate gap {got:.15g} m, rigid-plate answer {gap:.15g} m")
    assert got == pytest.approx(gap, abs=1e-13)
    assert d["F_floor[N]"][-1] == pytest.approx(F, rel=1e-10)
    assert d["stress[Pa]"][-1] == pytest.approx(F / (0.12 if dim == 3 else 1.2), rel=1e-10)
    for np_ in (2, 3):
        for key in ("y_top[m]", "F_top[N]", "F_floor[N]"):
            diff = np.abs(tables[np_][key] - d[key]).max()
            assert diff <= 1e-11 * max(1.0, np.abs(d[key]).max()), f"{np_} ranks, {key}: {diff}"
        assert np.array_equal(tables[np_]["n_top[-]"], d["n_top[-]"])


@pytest.mark.parametrize("point", ["mid", "wall"])
def test_dump_local_reports_every_wall_contact(tmp_path, point):
    """The local output (built from the style's InteractionSource records):
    one row per touching disk, forces summing to the plate force, contact points
    half the overlap beyond the plate (mid) or on it (wall)."""
    run("wall_servo_disks.in", tmp_path, np=2, point=point, steps=5000)
    frames = read_dump(tmp_path / "contacts.dump")
    rows = frames[-1]
    plates = read_table(tmp_path / "plates.txt")
    atoms = read_dump(tmp_path / "final.dump")[-1]
    radius = dict(zip(atoms["id"].astype(int), atoms["radius"]))
    y_wall = plates["y_top[m]"][-1]
    tags = rows["f_top[1]"].astype(int)
    assert len(tags) == plates["n_top[-]"][-1] > 0
    assert np.sum(rows["f_top[9]"]) == pytest.approx(-plates["F_top[N]"][-1], rel=1e-12)
    assert np.all(rows["f_top[8]"] == 0.0)
    overlap = np.array([radius[t] for t in tags]) - (y_wall - rows["f_top[3]"])
    expected = y_wall + (0.5 * overlap if point == "mid" else 0.0)
    assert np.abs(rows["f_top[6]"] - expected).max() < 1e-14
    assert np.all(rows["f_top[5]"] == rows["f_top[2]"])


@pytest.mark.parametrize("point", ["wall", "mid"])
def test_stress_region_counts_the_plates(tmp_path, ranks, point):
    """fix stress/region's plate deck with fix wall/servo plates (walls yes):
    at equilibrium the Love-Weber sum over particle and wall contacts, with the
    contact points on the plates, is exactly the boundary stress F/Lx; with
    mid-overlap contact points each wall branch is longer by delta/2, so the
    stress exceeds F/Lx by about the mean overlap over the gap."""
    run("stress_plates.in", tmp_path, np=ranks, decks=DECKS, plates="servo", point=point, steps=8000, every=2000)
    d = read_table(tmp_path / "plates.txt")
    lx, gap = 13 * 0.0075, d["gap[m]"][-1]
    F, G, syy = d["plate_force[N]"][-1], d["bottom_force[N]"][-1], d["syy[Pa]"][-1]
    assert abs(F - G) < 1e-6 * F, "not at equilibrium"
    ratio = syy * lx / F
    overlap = F / 13 / 1e6  # about 13 plate contacts, kn 1e6
    print(f"contact point {point}: sigma_yy = {ratio:.10f} of the plate stress (mean overlap / gap ~ {overlap / gap:.4f})")
    if point == "wall":
        assert ratio == pytest.approx(1.0, abs=1e-8)
    else:
        assert 0.5 * overlap / gap < ratio - 1 < 2 * overlap / gap


def test_prescribed_position_and_velocity(tmp_path, engine, ranks):
    """position v_name follows the variable exactly; velocity v_name integrates
    its variable; both report the velocity; the disks carry the series-spring force."""
    p0, rate, steps = 0.0202, 0.001, 5000
    for motion in (1, 2):
        folder = tmp_path / f"motion{motion}"
        run("wall_servo_disks.in", folder, np=ranks, engine=engine, motion=motion, p0=p0, rate=rate, steps=steps, every=50)
        d = read_table(folder / "plates.txt")
        t = d["t[s]"]
        assert np.abs(d["y_top[m]"] - (p0 - rate * t)).max() < 1e-14
        assert np.abs(d["v_top[m/s]"][1:] + rate).max() < 1e-9
        atoms = read_dump(folder / "final.dump")[-1]
        k_floor = np.where(atoms["type"] == 1, 2e6, 1e6)
        ks = 1 / (1 / k_floor + 1 / 5e6)
        gap = d["y_top[m]"][-1]
        quasi_static = np.sum(ks * np.maximum(0.0, 2 * atoms["radius"] - gap))
        print(f"motion {motion}: plate force {d['F_top[N]'][-1]:.6g} N, quasi-static springs {quasi_static:.6g} N")
        # the disks follow the 1 mm/s compression with a small damped lag
        assert d["F_top[N]"][-1] == pytest.approx(quasi_static, rel=5e-3)


# --- against LIGGGHTS' fix wall/gran ---------------------------------------------------

def _wallgran_pair(tmp_path, scene, steps, np_=1, point="mid"):
    out = {}
    for floor in (0, 1):
        folder = tmp_path / f"floor{floor}"
        run("wall_servo_wallgran.in", folder, np=np_, floor=floor, scene=scene, steps=steps, point=point)
        out[floor] = (read_table(folder / "floor.txt"), folder)
    return out


def test_same_forces_as_wall_gran_on_separated_disks(tmp_path, ranks):
    """Disks that rest and slide into rolling (type 1) or bounce with slip
    (type 2) on the floor, two contact laws per type: fix wall/servo fixed and
    fix wall/gran primitive give the same floor force and trajectories to
    round-off (no disk-disk contacts, so round-off does not grow)."""
    res = _wallgran_pair(tmp_path, scene=1, steps=20000, np_=ranks)
    (lg, lg_dir), (ws, ws_dir) = res[0], res[1]
    scale = np.abs(lg["F_floor[N]"]).max()
    diff = np.abs(lg["F_floor[N]"] - ws["F_floor[N]"]).max() / scale
    states = [read_dump(f / "final.dump")[-1].sorted_by("id") for f in (lg_dir, ws_dir)]
    worst = {k: np.abs(states[0][k] - states[1][k]).max() for k in ("x", "y", "vx", "vy", "omegaz")}
    print(f"floor force max difference {diff:.2e} of its maximum; final state differences {worst}")
    assert diff < 1e-9
    assert np.array_equal(lg["contacts[-]"], ws["contacts[-]"])
    assert worst["x"] < 1e-12 and worst["y"] < 1e-12 and worst["omegaz"] < 1e-7
    assert np.abs(states[1]["omegaz"]).max() > 1.0  # friction did spin the disks


def test_same_forces_as_wall_gran_on_a_packing(tmp_path):
    """280 disks falling onto the floor with friction: the floor forces agree to
    round-off until disk-disk contacts amplify it (chaos, about 10x per 200 steps)."""
    res = _wallgran_pair(tmp_path, scene=0, steps=1400)
    lg, ws = res[0][0], res[1][0]
    rel = np.abs(lg["F_floor[N]"] - ws["F_floor[N]"]) / np.abs(lg["F_floor[N]"]).max()
    touching = lg["contacts[-]"] > 0
    print(f"contacts up to {lg['contacts[-]'].max():.0f}; max difference {rel.max():.2e} of the maximum force")
    assert touching.sum() > 40 and lg["contacts[-]"].max() >= 5
    assert rel.max() < 1e-11


# --- friction and damping --------------------------------------------------------------

@pytest.mark.parametrize("point", ["mid", "wall"])
def test_sliding_disk_feels_mu_n(tmp_path, engine, ranks, point):
    """A disk pressed with N onto the floor and launched without spin slides
    with |F_t| = mu N; it decelerates at mu N / m and spins up at mu N l / I,
    l = r - delta/2 (mid) or r - delta (wall), delta = N / kn."""
    mu, load, kn, r = 0.4, 100.0, 1e6, 0.05
    run("wall_servo_slide.in", tmp_path, np=ranks, engine=engine, mu=mu, load=load, kn=kn, point=point)
    d = read_table(tmp_path / "slide.txt")
    t, v, w = d["t[s]"], d["vx[m/s]"], d["omega_z[rad/s]"]
    m = math.pi * r * r * 1000.0
    inertia = 0.5 * m * r * r
    delta = load / kn
    lever = r - 0.5 * delta if point == "mid" else r - delta
    sliding = (t > 0.002) & (t < 0.038)
    assert np.all(d["contacts[-]"] == 1)
    assert np.abs(d["F_t[N]"][sliding] / d["F_n[N]"][sliding] - mu).max() < 1e-12
    assert d["F_n[N]"][sliding] == pytest.approx(load, rel=1e-12)
    dv = np.polyfit(t[sliding], v[sliding], 1)[0]
    dw = np.polyfit(t[sliding], w[sliding], 1)[0]
    print(f"{point}: dv/dt {dv:.8g} (analytic {-mu * load / m:.8g}), domega/dt {dw:.8g} "
          f"(analytic {-mu * load * lever / inertia:.8g})")
    assert dv == pytest.approx(-mu * load / m, rel=1e-9)
    assert dw == pytest.approx(-mu * load * lever / inertia, rel=1e-9)


def test_tangential_history_migrates_between_ranks(tmp_path):
    """A disk slides across the rank boundary at x = 0 (2 ranks), then rolls
    across x = 1/3 (3 ranks) while its tangential spring rings (no damping):
    the whole history of forces and motion is that of 1 rank to round-off, so
    the spring travelled with the disk."""
    tables = {}
    for np_ in (1, 2, 3):
        folder = tmp_path / f"np{np_}"
        run("wall_servo_slide.in", folder, np=np_, x0=-0.02, steps=40000, every=20)
        tables[np_] = read_table(folder / "slide.txt")
    one = tables[1]
    x = one["x[m]"]
    assert x[0] < 0 < x[len(x) // 10] and x[-1] > 1 / 3
    stick = one["t[s]"] > 0.15
    assert one["F_t[N]"][stick].max() > 10.0  # the spring carries force while rolling
    for np_ in (2, 3):
        for key in ("vx[m/s]", "omega_z[rad/s]", "F_t[N]", "x[m]"):
            diff = np.abs(tables[np_][key] - one[key]).max()
            assert diff <= 1e-10 * np.abs(one[key]).max(), f"{np_} ranks, {key}: {diff}"


def test_restitution_of_the_damped_contact(tmp_path, engine, ranks):
    """Disks hitting a floor (beta 0.2) and a ceiling (beta 0.5, set per type)
    rebound with the restitution of a linear spring-dashpot that cannot pull.
    The dashpot sees the half-step velocity of velocity Verlet (as in
    LIGGGHTS' pair styles), a first-order error in dt: halving dt halves it,
    and the extrapolation to dt = 0 meets the analytic value."""
    v0, kn = 0.5, 1e6
    rebound = {}
    for dt, steps in ((2e-6, 3000), (1e-6, 6000)):
        folder = tmp_path / f"dt{dt:g}"
        run("wall_servo_bounce.in", folder, np=ranks, engine=engine, v0=v0, kn=kn, beta1=0.2, beta2=0.5, dt=dt, steps=steps)
        d = read_table(folder / "bounce.txt")
        rebound[dt] = (d["vy1[m/s]"][-1] / v0, -d["vy2[m/s]"][-1] / v0)
    cases = [("floor", 0, math.pi * 0.005 ** 2 * 2650, 0.2), ("ceiling", 1, math.pi * 0.006 ** 2 * 1000, 0.5)]
    for name, k, mass, beta in cases:
        coarse, fine = rebound[2e-6][k], rebound[1e-6][k]
        want = restitution_no_tension(mass, kn, beta)
        extrapolated = 2 * fine - coarse
        print(f"{name}: restitution {coarse:.6f} (dt 2e-6), {fine:.6f} (dt 1e-6), extrapolated {extrapolated:.7f}, "
              f"analytic {want:.7f}; linear-dashpot formula without the no-tension clamp "
              f"{math.exp(-math.pi * beta / math.sqrt(1 - beta * beta)):.6f}")
        assert fine == pytest.approx(want, rel=1e-3)
        assert abs(fine - want) == pytest.approx(0.5 * abs(coarse - want), rel=0.1)
        assert extrapolated == pytest.approx(want, rel=5e-5)


# --- the load program on a packing -----------------------------------------------------

def _expected_cycles_duration(fmin=800.0, fmax=24000.0, rate=2.4e4, smooth=0.02, hold=0.05, cycles=2):
    ramp = (fmax - fmin) / rate + smooth
    return cycles * (2 * ramp + 2 * hold)


def test_tracking_the_cyclic_program(tmp_path, engine, ranks):
    """About 360 disks, preload 800 N, two cycles 800 -> 24000 -> 800 N at the
    default rate with holds: plateau error mean <= 1 %, max <= 5 % of the
    target; ramp error <= 2 % of F_max; phases, cycles and progress as documented.
    LAMMPS at 2 ranks only (the plate's contacts on both ranks): the suite's time budget of
    the second engine (its 1-rank run passed too when the case was written: docs/lammps.md)."""
    if engine == "lammps" and ranks == 1:
        pytest.skip("LAMMPS tracking runs at 2 ranks only (suite time budget; docs/lammps.md)")
    res = run("wall_servo_packing.in", tmp_path, np=ranks, engine=engine, libdir=LIBDIR, here=DECKS, timeout=600)
    d = read_table(tmp_path / "servo.txt")
    e = tracking_errors(d)
    print(f"{ranks} rank(s): plateau mean {100 * e['plateau_mean']:.3f} %, plateau max "
          f"{100 * e['plateau_max']:.3f} %, ramp max {100 * e['ramp_max']:.3f} % of F_max "
          f"({e['plateau_samples']} plateau and {e['ramp_samples']} ramp samples)")
    assert e["plateau_mean"] <= 0.01
    assert e["plateau_max"] <= 0.05
    assert e["ramp_max"] <= 0.02
    # the program ran through its phases in order and ended
    phase, cycle, progress, t = d["phase[-]"], d["cycle[-]"], d["progress[-]"], d["t[s]"]
    changes = phase[np.r_[True, phase[1:] != phase[:-1]]].astype(int).tolist()
    assert changes == [PRELOAD] + [LOADING, HOLD_PEAK, UNLOADING, HOLD_TROUGH] * 2 + [DONE]
    assert set(cycle[phase == PRELOAD]) == {0} and cycle.max() == 2
    assert np.all(np.diff(progress) >= 0) and progress[phase == PRELOAD].max() == 0 and progress[-1] == 1
    start = t[phase == LOADING][0]
    end = t[phase == DONE][0]
    assert end - start == pytest.approx(_expected_cycles_duration(), abs=5e-4)
    assert "PROGRAM DONE" in res.output
    # force balance at the end of the holds: the floor carries the plate force
    for hold in (HOLD_PEAK, HOLD_TROUGH):
        last = np.where(phase == hold)[0][-1]
        assert d["F_floor[N]"][last] == pytest.approx(d["F[N]"][last], rel=0.02)


def test_restart_continues_like_a_second_run(tmp_path, ranks):
    """Mid-cycle (first loading ramp): write_restart + read_restart + 200 steps
    equals run + run 200 in one process bit for bit, wall state, controller,
    program clock and tangential histories included.  Against one uninterrupted
    run the difference is the engine's own at a run boundary (setup re-sorts
    atoms and recomputes forces; damping/cundall's setup uses synchronous
    velocities), which the packing's chaos then amplifies."""
    common = dict(np=ranks, libdir=LIBDIR, here=DECKS, mu_wall=0.2)
    run("wall_servo_packing.in", tmp_path / "b", nsteps=36000, write_restart=1, **common)
    # the restart deck declares no libdir (the runner refuses variables a deck does not declare)
    run("wall_servo_packing_restart.in", tmp_path / "b", nsteps=200, **{k: v for k, v in common.items() if k != "libdir"})
    run("wall_servo_packing.in", tmp_path / "c", nsteps=36000, nsteps2=200, **common)
    b = read_dump(tmp_path / "b" / "final_restarted.dump")[-1].sorted_by("id")
    c = read_dump(tmp_path / "c" / "final.dump")[-1].sorted_by("id")
    tb = read_table(tmp_path / "b" / "servo_restarted.txt")
    tc = read_table(tmp_path / "c" / "servo.txt")
    assert tc["phase[-]"][-1] == LOADING and tc["F_t[N]"][-1] > 0  # mid-ramp, friction on the plate
    for key in ("x", "y", "vx", "vy", "omegaz"):
        assert np.array_equal(b[key], c[key]), key
    n = len(tb["t[s]"])
    for key in ("y[m]", "v[m/s]", "F[N]", "F_t[N]", "target[N]", "progress[-]"):
        assert np.array_equal(tb[key], tc[key][-n:]), key
    if ranks > 1:
        return
    run("wall_servo_packing.in", tmp_path / "a", nsteps=36200, **common)
    a = read_dump(tmp_path / "a" / "final.dump")[-1].sorted_by("id")
    ta = read_table(tmp_path / "a" / "servo.txt")
    dx = np.abs(a["x"] - c["x"]).max()
    dy = ta["y[m]"][-1] - tc["y[m]"][-1]
    df = abs(ta["F[N]"][-1] / tc["F[N]"][-1] - 1)
    print(f"restarted = continued run exactly; uninterrupted run after 200 steps: particle x {dx:.2e} m, "
          f"plate {dy:.2e} m, plate force {df:.2e} relative")
    assert dx < 1e-6 and abs(dy) < 1e-8


def test_fix_modify_changes_the_speed_limit_between_runs(tmp_path):
    """The plate approaches at vmax (0.05) until fix_modify lowers it to 0.01."""
    run("wall_servo_disks.in", tmp_path, p0=0.035, steps=1000, steps2=1000, modify="fix_modify top vmax 0.01",
        every=10)
    d = read_table(tmp_path / "plates.txt")
    t, v = d["t[s]"], d["v_top[m/s]"]
    assert np.all(d["n_top[-]"] == 0)
    assert np.all(v[(t > 0) & (t < 0.01)] == -0.05)
    assert np.all(v[t > 0.0101] == -0.01)


# --- argument, init and run-time errors ------------------------------------------------

USAGE = ("Fix wall/servo w: expected 'fix ID group wall/servo axis position side kn value [kt value] "
         "[mu value] [beta value] [type T ...] motion [keywords]', got 4 argument(s) after the style name")
ERRORS = [
    ("y 0.04 below kn", USAGE),
    ("q 0.04 below kn 1e6 fixed", "Fix wall/servo w: axis must be x, y or z, got 'q'"),
    ("z 0.0 above kn 1e6 fixed", "Fix wall/servo w: axis z is not allowed in 2D (the wall must be normal to x or y)"),
    ("y abc below kn 1e6 fixed", "Fix wall/servo w: position must be a number, got 'abc'"),
    ("y 0.04 left kn 1e6 fixed", "Fix wall/servo w: side must be 'above' or 'below' (where the particles are), got 'left'"),
    ("y 0.04 below kt 1e6 fixed", "Fix wall/servo w: expected 'kn value' (normal stiffness) after the side, got 'kt'"),
    ("y 0.04 below kn -1 fixed", "Fix wall/servo w: kn must be > 0, got -1"),
    ("y 0.04 below kn 1e6 kt -1 fixed", "Fix wall/servo w: kt must be >= 0, got -1"),
    ("y 0.04 below kn 1e6 mu abc fixed", "Fix wall/servo w: mu must be a number, got 'abc'"),
    ("y 0.04 below kn 1e6 beta -0.1 fixed", "Fix wall/servo w: beta must be >= 0, got -0.1"),
    ("y 0.04 below kn 1e6 type 3 kn 1e6 fixed",
     "Fix wall/servo w: keyword 'type': atom type must be an integer in 1..2, got '3'"),
    ("y 0.04 below kn 1e6 type 2 mu 0.1 type 2 fixed", "Fix wall/servo w: keyword 'type': type 2 is given twice"),
    ("y 0.04 below kn 1e6 type 2 kn 0 fixed", "Fix wall/servo w: kn for type 2 must be > 0, got 0"),
    ("y 0.04 below kn 1e6 type 2 kt x fixed", "Fix wall/servo w: kt for type 2 must be a number, got 'x'"),
    ("y 0.04 below kn 1e6 gamma 1 fixed",
     "Fix wall/servo w: unknown keyword 'gamma' before the motion (expected kn, kt, mu, beta, type or a motion: "
     "fixed, velocity, position, servo)"),
    ("y 0.04 below kn 1e6 kt", "Fix wall/servo w: keyword 'kt' needs a value"),
    ("y 0.04 below kn 1e6 type", "Fix wall/servo w: keyword 'type' needs an atom type"),
    ("y 0.04 below kn 1e6 mu 0.1", "Fix wall/servo w: expected a motion (fixed, velocity v_name, position v_name, "
                                   "servo target v_name or servo program ...) after the contact keywords"),
    ("y 0.04 below kn 1e6 velocity 0.1", "Fix wall/servo w: motion 'velocity' needs an equal-style variable v_name, "
                                         "got '0.1'"),
    ("y 0.04 below kn 1e6 position v_", "Fix wall/servo w: motion 'position' needs an equal-style variable v_name, "
                                        "got 'v_'"),
    ("y 0.04 below kn 1e6 servo force", "Fix wall/servo w: motion 'servo' needs 'target v_name' or 'program ...', "
                                        "got 'force'"),
    ("y 0.04 below kn 1e6 servo target", "Fix wall/servo w: motion 'servo target' needs an equal-style variable "
                                         "v_name, got ''"),
    ("y 0.04 below kn 1e6 servo program min 800",
     "Fix wall/servo w: 'servo program' needs keyword 'max' (the peak force)"),
    ("y 0.04 below kn 1e6 servo program max 100 min 200", "Fix wall/servo w: servo program: min 200 must be below max 100"),
    ("y 0.04 below kn 1e6 servo program max 100 preload 200",
     "Fix wall/servo w: servo program: preload must be in [0, max = 100], got 200"),
    ("y 0.04 below kn 1e6 servo program max 1000 rate -5", "Fix wall/servo w: servo program: rate must be > 0, got -5"),
    ("y 0.04 below kn 1e6 servo program max 1000 rate 1000 smooth 2",
     "Fix wall/servo w: servo program: smooth 2 must not exceed the shortest ramp's time at full rate, 1"),
    ("y 0.04 below kn 1e6 servo program max 1000 hold_peak -1",
     "Fix wall/servo w: servo program: hold_peak must be >= 0, got -1"),
    ("y 0.04 below kn 1e6 servo program max 1000 tolerance 0",
     "Fix wall/servo w: servo program: tolerance must be in (0, 1), got 0"),
    ("y 0.04 below kn 1e6 servo program max 1000 cycles 0", "Fix wall/servo w: cycles must be >= 1, got 0"),
    ("y 0.04 below kn 1e6 servo program max 1000 cycles 1.5", "Fix wall/servo w: cycles must be an integer, got '1.5'"),
    ("y 0.04 below kn 1e6 servo program max 1000 rate fast", "Fix wall/servo w: rate must be a number, got 'fast'"),
    ("y 0.04 below kn 1e6 fixed max 100", "Fix wall/servo w: keyword 'max' belongs to 'servo program'"),
    # equilibrium control
    ("y 0.04 below kn 1e6 fixed eq_ratio 1e-5", "Fix wall/servo w: keyword 'eq_ratio' belongs to 'servo program'"),
    ("y 0.04 below kn 1e6 servo program max 1000 eq_ratio 0", "Fix wall/servo w: eq_ratio must be in (0, 1), got 0"),
    ("y 0.04 below kn 1e6 servo program max 1000 eq_ratio 1.5", "Fix wall/servo w: eq_ratio must be in (0, 1), got 1.5"),
    ("y 0.04 below kn 1e6 servo program max 1000 eq_speed 0 eq_max 1", "Fix wall/servo w: eq_speed must be > 0, got 0"),
    ("y 0.04 below kn 1e6 servo program max 1000 eq_speed -1e-3 eq_max 1",
     "Fix wall/servo w: eq_speed must be > 0, got -1e-3"),
    ("y 0.04 below kn 1e6 servo program max 1000 eq_ratio 1e-5 eq_max -1",
     "Fix wall/servo w: eq_max must be > 0, got -1"),
    ("y 0.04 below kn 1e6 servo program max 1000 eq_ratio 1e-5",
     "Fix wall/servo w: servo program: equilibrium control (eq_ratio, eq_speed) needs eq_max > 0, the maximum time "
     "of a hold; got 0"),
    ("y 0.04 below kn 1e6 servo program max 1000 eq_max 1",
     "Fix wall/servo w: servo program: eq_max needs equilibrium control (eq_ratio and/or eq_speed)"),
    ("y 0.04 below kn 1e6 servo program max 1000 stages 3",
     "Fix wall/servo w: servo program: stages 3 needs equilibrium control (eq_ratio and/or eq_speed): each increment "
     "is held to equilibrium"),
    ("y 0.04 below kn 1e6 servo program max 1000 eq_ratio 1e-5 eq_max 1 stages 0",
     "Fix wall/servo w: stages must be >= 1, got 0"),
    ("y 0.04 below kn 1e6 servo program max 1000 eq_ratio 1e-5 eq_max 1 stages 2.5",
     "Fix wall/servo w: stages must be an integer, got '2.5'"),
    ("y 0.04 below kn 1e6 servo program max 1000 eq_ratio 1e-5 eq_max 1 eq_every 0",
     "Fix wall/servo w: eq_every must be >= 1, got 0"),
    ("y 0.04 below kn 1e6 servo program max 1000 eq_ratio 1e-5 eq_max 0.5 hold_peak 1",
     "Fix wall/servo w: servo program: eq_max 0.5 must not be below hold_peak 1 or hold_trough 0 (the minimum hold "
     "times)"),
    ("y 0.04 below kn 1e6 servo program max 1000 eq_ratio 1e-5 eq_max 1 stages 5 smooth 0.02",
     "Fix wall/servo w: servo program: smooth 0.02 must not exceed the shortest load increment's time at full rate, "
     "0.00833333 (stages 5)"),
    ("y 0.04 below kn 1e6 servo program max 1000 eq_ratio 1e-5 eq_max 1",
     "Fix wall/servo w: eq_ratio: the force ratio needs the contacts of a granular pair style (its mean contact "
     "force), found pair style 'none'; without one use eq_speed alone"),
    ("y 0.04 below kn 1e6 fixed alpha 0.5",
     "Fix wall/servo w: keyword 'alpha' needs a servo motion ('servo target' or 'servo program')"),
    ("y 0.04 below kn 1e6 servo target v_f alpha 1.5", "Fix wall/servo w: alpha must be in (0,1], got 1.5"),
    ("y 0.04 below kn 1e6 servo target v_f alpha 0", "Fix wall/servo w: alpha must be in (0,1], got 0"),
    ("y 0.04 below kn 1e6 servo target v_f vmax 0", "Fix wall/servo w: vmax must be > 0, got 0"),
    ("y 0.04 below kn 1e6 servo target v_f approach -1", "Fix wall/servo w: approach must be > 0, got -1"),
    ("y 0.04 below kn 1e6 fixed length -1", "Fix wall/servo w: length must be > 0, got -1"),
    ("y 0.04 below kn 1e6 fixed area 2", "Fix wall/servo w: keyword 'area' is for 3D; use 'length' in 2D"),
    ("y 0.04 below kn 1e6 fixed contact_point edge",
     "Fix wall/servo w: keyword 'contact_point' needs 'mid' or 'wall', got 'edge'"),
    ("y 0.04 below kn 1e6 fixed foo 1", "Fix wall/servo w: unknown keyword 'foo'"),
    ("y 0.04 below kn 1e6 fixed length", "Fix wall/servo w: keyword 'length' needs a value"),
    # init
    ("y 0.04 below kn 1e6 servo target v_nope", "Fix wall/servo w: variable 'nope' does not exist"),
    ("y 0.04 below kn 1e6 servo target v_atomvar", "Fix wall/servo w: variable 'atomvar' is not an equal-style variable"),
    ("y 0.04 below kn 1e6 servo target v_f vmax 60",
     "Fix wall/servo w: vmax 60 is not below skin/(2 dt) = 50: lower vmax or the time step, or raise the neighbor skin"),
    ("y 0.04 below kn 1e6 servo target v_f vmax 1 approach 55",
     "Fix wall/servo w: approach 55 is not below skin/(2 dt) = 50"),
    ("y 0.2 below kn 1e6 fixed", "Fix wall/servo w: the wall at 0.2 is outside the box [-0.01, 0.05] along y"),
    ("y 0.03 above kn 1e6 fixed", "has its centre at 0.006, on the far side of the wall at 0.03 (particles must be "
                                  "above it)"),
    # 2 sqrt(m/kn) for the lighter disk (m = pi 0.005^2 1000 kg/m): 5.60499e-07 s
    ("y 0.04 below kn 1e12 fixed", "Fix wall/servo w: time step 1e-05 is not below the stable limit "
                                   f"{2 * math.sqrt(math.pi * 0.005 ** 2 * 1000 / 1e12):g} of the wall contact of "
                                   "atom ID 1 (reduce the time step, or kn/kt of its type)"),
]


def test_argument_errors(tmp_path, ranks):
    """Every message of ERRORS, each from its own run (several runs at a time)."""
    def check(k, args, message):
        res = run("wall_servo_errors.in", tmp_path / f"case{k}", np=ranks, check=False, timeout=60, args=args)
        try:
            got = error_message(res)
        except AssertionError as e:
            return f"{args!r}: {e}"
        return None if message in got else f"{args!r}: expected {message!r}, got {got!r}"
    bad = failures_of([(k, a, m) for k, (a, m) in enumerate(ERRORS)], check)
    assert not bad, "\n".join(bad)


def test_error_without_granular_atoms(tmp_path, ranks):
    res = run("wall_servo_errors.in", tmp_path, np=ranks, check=False, timeout=60, astyle="atomic",
              props="mass * 1.0")
    assert ("Fix wall/servo w: needs per-atom radius, mass, omega and torque (atom_style granular or sphere)"
            in error_message(res))


@pytest.mark.parametrize("extra,message", [
    ("run_style respa 2 2", "Fix wall/servo w: run_style respa is not supported"),
    ("fix_modify w alpha 2", "Fix wall/servo w: alpha must be in (0,1], got 2"),
    ("fix_modify w vmax -1", "Fix wall/servo w: vmax must be > 0, got -1"),
])
def test_init_and_fix_modify_errors(tmp_path, ranks, extra, message):
    res = run("wall_servo_errors.in", tmp_path, np=ranks, check=False, timeout=60,
              args="y 0.04 below kn 1e6 servo target v_f", extra=extra)
    assert message in error_message(res)


@pytest.mark.parametrize("before,extra,message", [
    ("", "fix g all gravity 9.81 vector 0 -1 0",
     "Fix wall/servo w: eq_ratio: fix(es) g (gravity) come after this fix and may add force that the force ratio "
     "would miss; define this fix after every force-producing fix (and before fix damping/cundall)"),
    ("fix d all damping/cundall 0.3 0.3", "",
     "Fix wall/servo w: eq_ratio: fix damping/cundall d comes before this fix, so the force ratio would see the "
     "damped force; define fix damping/cundall after this fix"),
])
def test_equilibrium_control_needs_every_force_before_it(tmp_path, ranks, before, extra, message):
    """The force ratio sums the total force on the particles in this fix's
    post_force: a later force-producing fix, or an earlier damping, is an error."""
    variables = dict(args="y 0.04 below kn 1e6 servo program max 1000 eq_ratio 1e-5 eq_max 1")
    if before:
        variables["before"] = before
    if extra:
        variables["extra"] = extra
    res = run("wall_servo_errors.in", tmp_path, np=ranks, check=False, timeout=60, **variables)
    assert message in error_message(res)


def test_fix_modify_on_a_fixed_wall(tmp_path, ranks):
    res = run("wall_servo_errors.in", tmp_path, np=ranks, check=False, timeout=60, extra="fix_modify w alpha 0.5")
    assert "Fix wall/servo w: fix_modify keyword 'alpha' needs a servo motion" in error_message(res)


def test_prescribed_motion_faster_than_half_the_skin(tmp_path, ranks):
    res = run("wall_servo_errors.in", tmp_path, np=ranks, check=False, timeout=60,
              args="y 0.04 below kn 1e6 velocity v_fast")
    assert ("Fix wall/servo w: the wall moves 0.001 per step, more than skin/2 = 0.0005 (variable 'fast')"
            in error_message(res))


def test_runaway_servo_stops_at_the_box(tmp_path, ranks):
    """A servo plate with a positive target and nothing to press approaches
    forever: the run stops with an error once it leaves the box."""
    res = run("wall_servo_errors.in", tmp_path, np=ranks, check=False, timeout=60, steps=20000,
              args="y 0.04 below kn 1e6 servo target v_f vmax 1", group="none")
    msg = error_message(res)
    assert re.search(r"Fix wall/servo w: the wall at -0\.01\d* is outside the box \[-0\.01, 0\.05\] along y "
                     r"\(runaway wall: check the motion, target and vmax\)", msg), msg


def test_warnings(tmp_path, ranks):
    """mu without a tangential spring has no effect; a time step above half the
    stable limit of the wall contact is flagged (once, from rank 0)."""
    res = run("wall_servo_errors.in", tmp_path, np=ranks, timeout=60,
              args="y 0.04 below kn 1e6 mu 0.5 type 2 kn 5e10 kt 1e6 mu 0.5 fixed", dt=1.5e-6)
    warnings = [w for w in res.warnings() if "wall/servo" in w]
    assert len(warnings) == 2, warnings
    assert any("Fix wall/servo w: mu 0.5 for type 1 has no effect with kt 0 (no tangential spring, no friction)"
               in w for w in warnings)
    limit = 2 * math.sqrt(math.pi * 0.005 ** 2 * 1000 / 5e10)  # the type-2 disk on kn 5e10
    assert any(f"Fix wall/servo w: time step 1.5e-06 is above half the stable limit {limit:g} of the wall "
               "contact of atom ID 2" in w for w in warnings), warnings

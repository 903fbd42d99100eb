"""fix bag/chain through the driver, at 1 and 2 ranks, against independent answers.

Bond law (physics.md section 4, Potyondy & Cundall 2004) per metre of thickness:
A = 2R, I = 2/3 R^3, normal force kn A (r - r0), shear force ks A x (slip of
the bond centre), moment kn I x (relative rotation).  The paper's bag: R = 2.5
mm, kn = 1e8, ks = 1e7 Pa/m, so kn A = 5e5 N/m, ks A = 5e4 N/m, kn I = 1.04 N m.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from bag_chain_helpers import (AREA, BOX2D, D, DISK_INERTIA, INERTIA, KN, KS, LIBDIR, MASS, R, RHO, SPACING, bag_data,
                               final_state, local_frames, straight_chain, thermo_blocks, two_disks)
from conftest import error_message, run
from soilbag.io.bagdata import outline, write_data
from soilbag.model.geometry import Stadium
from soilbag.io.readers import read_dump

KNA, KSA, KNI = KN * AREA, KS * AREA, KN * INERTIA


def two_disk_run(tmp_path, ranks, steps=100, dt=1e-6, args="1e8 1e7 chain ids 1 2 open", dim=2, zbound="p",
                 engine="liggghts", **data):
    """Runs bag_chain_two.in; returns (local rows of the last moved step, final
    thermo row after the unfrozen run 0, all local frames)."""
    tmp_path.mkdir(parents=True, exist_ok=True)
    two_disks(tmp_path / "two.data", **data)
    run("bag_chain_two.in", tmp_path, np=ranks, engine=engine, steps=steps, dt=dt, args=args, dim=dim, zbound=zbound)
    frames = local_frames(tmp_path)
    last = [rows for step, rows in frames if step == steps][0]
    final = thermo_blocks(tmp_path)[-1]
    return last, {k: v[-1] for k, v in final.items()}, frames


# The two disks straddle x = 0, so at 2 ranks each rank owns one of them.
ORIGIN = (-0.5 * SPACING, 0.0, 0.0)


def check_balance(th):
    """The forces on the two disks are opposite (the torques are checked against
    their analytic values in each test)."""
    for c in ("x", "y"):
        assert th[f"f{c}1"] == pytest.approx(-th[f"f{c}2"], abs=1e-12)


def test_pulled_apart_normal_force(tmp_path, engine, ranks):
    v, steps, dt = 0.01, 100, 1e-6
    rows, th, _ = two_disk_run(tmp_path, ranks, steps, dt, engine=engine, v2=(v, 0, 0), origin=ORIGIN)
    delta = v * steps * dt
    want = KNA * delta
    err = abs(rows["T"][0] / want - 1)
    print(f"pulled apart by {delta:.3g} m: T = {rows['T'][0]:.12g} N (kn A delta = {want:.12g}), error {err:.2e}")
    assert err < 1e-9
    assert th["fx1"] == pytest.approx(want, rel=1e-9)  # A is pulled towards B
    assert abs(th["fy1"]) < 1e-12 and abs(th["tz1"]) < 1e-15 and abs(th["tz2"]) < 1e-15
    check_balance(th)
    assert th["bag[14]"] == pytest.approx(0.5 * KNA * delta ** 2, rel=1e-8)


def test_sheared_shear_force(tmp_path, engine, ranks):
    v, steps, dt = 0.01, 100, 1e-6
    rows, th, _ = two_disk_run(tmp_path, ranks, steps, dt, engine=engine, v2=(0, v, 0), origin=ORIGIN)
    ds = v * steps * dt
    want = KSA * ds
    theta = ds / SPACING  # the bond turns while B slides: second-order corrections
    err = abs(rows["Fs"][0] / want - 1)
    print(f"sheared by {ds:.3g} m: Fs = {rows['Fs'][0]:.12g} N (ks A ds = {want:.12g}), error {err:.2e}")
    assert err < theta ** 2
    # force on A along +y, torque on each disk = lever arm (half the spacing) x Fs
    assert th["fy1"] == pytest.approx(want, rel=2 * theta)
    assert th["tz1"] == pytest.approx(0.5 * SPACING * want, rel=2 * theta)
    assert th["tz2"] == pytest.approx(0.5 * SPACING * want, rel=2 * theta)
    check_balance(th)


@pytest.mark.parametrize("order", ["1 2", "2 1"])
def test_rotated_moment(tmp_path, engine, ranks, order):
    """B (atom 2) turned by dtheta: moment kn I dtheta.  The local data give the
    moment on the chain's first atom ID1: +kn I dtheta on atom 1 ("1 2"), the
    opposite on atom 2 ("2 1"); the 2D shear force is the same seen from either end."""
    w, steps, dt = 3.0, 100, 1e-6
    rows, th, _ = two_disk_run(tmp_path, ranks, steps, dt, engine=engine, args=f"1e8 1e7 chain ids {order} open",
                               w2=(0, 0, w), origin=ORIGIN)
    dtheta = w * steps * dt
    want = KNI * dtheta
    first = int(order.split()[0])
    assert rows["id1"][0] == first
    err = abs(rows["M"][0] / (want if first == 1 else -want) - 1)
    # B's material point at the bond centre slides by -lB dtheta: shear -ks A lB dtheta
    fs = -KSA * 0.5 * SPACING * dtheta
    print(f"rotated by {dtheta:.3g} rad: M = {rows['M'][0]:.12g} N m on atom {first} (kn I dtheta = {want:.12g}), "
          f"error {err:.2e}")
    assert err < 1e-9
    assert rows["Fs"][0] == pytest.approx(fs, rel=1e-9)
    assert th["tz1"] == pytest.approx(0.5 * SPACING * fs + want, rel=1e-9)
    assert th["tz2"] == pytest.approx(0.5 * SPACING * fs - want, rel=1e-9)
    check_balance(th)


def test_tension_only_compressed_bond_carries_nothing(tmp_path, engine, ranks):
    """Pushed together and twisted: with tension_only the bond carries no force,
    shear or moment (slack); the plain bond pushes back with kn A delta."""
    v, w, steps, dt = -0.01, 3.0, 100, 1e-6
    rows, th, _ = two_disk_run(tmp_path / "slack", ranks, steps, dt, engine=engine, args="1e8 1e7 chain ids 1 2 open tension_only yes",
                               v2=(v, 0, 0), w2=(0, 0, w), origin=ORIGIN)
    assert rows["T"][0] == 0 and rows["Fs"][0] == 0 and rows["M"][0] == 0
    assert th["bag[13]"] == 1  # one slack bond
    for k in ("fx1", "fy1", "tz1", "fx2", "fy2", "tz2"):
        assert th[k] == 0.0, k
    plain, th2, _ = two_disk_run(tmp_path / "plain", ranks, steps, dt, engine=engine, v2=(v, 0, 0), origin=ORIGIN)
    assert plain["T"][0] == pytest.approx(KNA * v * steps * dt, rel=1e-9)  # negative: compression
    assert th2["fx1"] == pytest.approx(KNA * v * steps * dt, rel=1e-9)   # A pushed away from B
    assert th2["bag[13]"] == 0


@pytest.mark.parametrize("mode", ["tension", "shear"])
def test_breakage_at_the_strength(tmp_path, engine, ranks, mode):
    """B moves away (tension) or sideways (shear) by 1e-8 m per step: sigma = kn
    delta reaches sigma_c = 10.5 Pa at step 11 (tension); tau = ks A ds / A = ks ds
    reaches tau_c = 1.05 Pa at step 11 (shear).  The broken bond then carries nothing."""
    v, steps, dt = 0.01, 30, 1e-6
    strength = "10.5 1e30" if mode == "tension" else "1e30 1.05"
    v2 = (v, 0, 0) if mode == "tension" else (0, v, 0)
    rows, th, frames = two_disk_run(tmp_path, ranks, steps, dt, engine=engine, args=f"1e8 1e7 chain ids 1 2 open strength {strength}",
                                    v2=v2, origin=ORIGIN)
    broken = {step: r["broken"][0] for step, r in frames}
    first = min(s for s, b in broken.items() if b == 1)
    print(f"{mode}: bond broke at step {first} (expected 11)")
    assert first == 11
    assert all(broken[s] == 0 for s in range(first)) and all(broken[s] == 1 for s in range(first, steps + 1))
    assert rows["T"][0] == 0 and rows["Fs"][0] == 0 and th["bag[12]"] == 1 and th["bag[1]"] == 0
    assert th["fx1"] == 0 and th["fy1"] == 0 and th["tz1"] == 0 and th["tz2"] == 0
    tension_before = [r["T"][0] for s, r in frames if s == first - 1][0]
    if mode == "tension":
        assert tension_before == pytest.approx(KNA * (first - 1) * v * dt, rel=1e-8)


def test_series_chain_uniform_tension(tmp_path, engine, ranks):
    """10 bonds in series stretched by delta: every bond carries kn A delta / 10,
    and so do the supports (reactions)."""
    n, delta = 11, 1e-5
    straight_chain(tmp_path / "chain.data", n, x0=-5 * SPACING - 1e-4)
    run("bag_chain_series.in", tmp_path, np=ranks, engine=engine, n=n, delta=delta)
    want = KNA * delta / (n - 1)
    step, rows = local_frames(tmp_path)[-1]
    err = np.abs(rows["T"] / want - 1).max()
    th = {k: v[-1] for k, v in thermo_blocks(tmp_path)[-1].items()}
    print(f"series chain: T = {rows['T'].mean():.12g} N (kn A delta / n = {want:.12g}), max error {err:.2e}; "
          f"reactions {th['frz[1]']:.12g}, {th['hold[1]']:.12g} N")
    assert len(rows["T"]) == n - 1
    assert err < 1e-7
    assert th["frz[1]"] == pytest.approx(want, rel=1e-7)
    assert th["hold[1]"] == pytest.approx(-want, rel=1e-7)
    assert th["bag[2]"] == pytest.approx(want, rel=1e-7) and th["bag[3]"] == pytest.approx(want, rel=1e-7)
    # the bonds through soilbag::InteractionSource into fix stress/region: sigma = (1/V) sum d f with d = xA - xB,
    # f the force on A (compression positive), so a chain along x in tension T gives sxx = -T L / V
    sxx, syy, sxy, nb = th["sxx"], th["syy"], th["sxy"], th["nb"]
    length = (n - 1) * SPACING + delta
    print(f"stress/region over the chain: sxx = {sxx:.9g} Pa (-T L / V = {-want * length / 1e-3:.9g}), {nb:.0f} bonds")
    assert nb == n - 1
    assert sxx == pytest.approx(-want * length / 1e-3, rel=1e-7)
    assert abs(syy) < 1e-9 * abs(sxx) and abs(sxy) < 1e-9 * abs(sxx)


def test_cantilever_tip_deflection(tmp_path, engine, ranks):
    """A clamped chain of n bonds under a tip load P.  Beam theory with EI = kn I
    l_b (l_b the bond length): delta = P L^3 / (3 EI).  The discrete chain, exactly:
    rotation jumps M_k / (kn I) at the bond centres (M_k = P l_b (n - k + 1/2)) and a
    shear slip P / (ks A) per bond give delta = P l_b^2 (n^3/3 - n/12) / (kn I) + n P / (ks A)."""
    n, load = 10, 0.05
    straight_chain(tmp_path / "chain.data", n + 1, x0=-5 * SPACING - 1e-4)
    run("bag_chain_cantilever.in", tmp_path, np=ranks, engine=engine, n=n + 1, load=load)
    th = thermo_blocks(tmp_path)[-1]
    tip, speed = -th["tipy"][-1], abs(th["tipv"][-1])
    length = n * SPACING
    beam = load * length ** 3 / (3 * KNI * SPACING)
    discrete = load * SPACING ** 2 * (n ** 3 / 3 - n / 12) / KNI + n * load / KSA
    e_beam, e_discrete = tip / beam - 1, tip / discrete - 1
    print(f"cantilever: tip deflection {tip:.9g} m; beam theory {beam:.9g} m (error {e_beam:+.2e}); "
          f"discrete chain {discrete:.9g} m (error {e_discrete:+.2e}); tip speed {speed:.1e} m/s")
    assert speed < 1e-6 * tip / 1e-3  # static: moved less than 1e-6 of the deflection per ms
    assert abs(e_discrete) < 2e-4      # geometric nonlinearity ~ (tip / L)^2
    assert abs(e_beam) < 0.05          # the bound


def ring(n: int, chord: float):
    radius = chord / (2 * math.sin(math.pi / n))
    phi = 2 * math.pi * np.arange(n) / n
    return np.column_stack([radius * np.cos(phi), radius * np.sin(phi)])


def test_central_chain_matches_bond_style_harmonic(tmp_path, ranks):
    """A ring of 24 disks with random velocities, 3000 steps: bag/chain with ks =
    0 against bond_style harmonic with K = kn A / 2 (LIGGGHTS' harmonic energy is
    K (r - r0)^2, so its force is 2 K (r - r0)): the same trajectory to round-off."""
    n = 24
    x = ring(n, SPACING)
    gen = np.random.default_rng(4)
    v = 0.2 * gen.uniform(-1, 1, (n, 2))
    write_data(tmp_path / "ring.data", x, D, RHO, BOX2D, velocities=v, bonds=[(k + 1, k % n + 2) for k in range(n - 1)]
               + [(n, 1)])
    harm, bag = tmp_path / "harmonic", tmp_path / "bag"
    run("bag_chain_harmonic.in", harm, np=ranks, data=tmp_path / "ring.data", bonds=f"bond_coeff 1 {KNA / 2!r} {SPACING!r}")
    run("bag_chain_harmonic.in", bag, np=ranks, data=tmp_path / "ring.data", bonds=f"bond_coeff 1 0.0 {SPACING!r}",
        bag=f"fix bag all bag/chain {KN!r} 0.0 chain ids 1 {n} closed")
    a = [f.sorted_by("id") for f in read_dump(harm / "final.dump")]
    b = [f.sorted_by("id") for f in read_dump(bag / "final.dump")]
    x0 = a[0]["x"]
    moved = np.hypot(a[-1]["x"] - x0, a[-1]["y"] - a[0]["y"]).max()
    for fa, fb in zip(a, b):
        dx = max(np.abs(fa[c] - fb[c]).max() for c in ("x", "y"))
        dv = max(np.abs(fa[c] - fb[c]).max() for c in ("vx", "vy"))
        print(f"step {fa.step}: max position difference {dx:.2e} m, velocity {dv:.2e} m/s (particles moved up to "
              f"{moved:.2e} m)")
        assert dx < 1e-13 and dv < 1e-10
        assert np.all(fb["omegaz"] == 0.0)
    assert moved > 1e-3  # a real trajectory, not a resting ring


# ---------------------------------------------------------------------------
# The paper's bag: 180 disks on the stadium outline, moving freely.

def test_bag_split_across_ranks_matches_one_rank(tmp_path):
    """A bag filled with soil disks thrown at it (contacts on, ~660 particles),
    drifting across the rank boundaries: 2 and 3 ranks (3 oversubscribed) give
    the 1-rank tension history and final state to round-off."""
    data = bag_data(tmp_path / "bag.data", soil=True)
    thermo, state = {}, {}
    for np_ in (1, 2, 3):
        folder = tmp_path / f"np{np_}"
        run("bag_chain_bag.in", folder, np=np_, data=data, pair=1, libdir=LIBDIR)
        thermo[np_] = thermo_blocks(folder)[-1]
        state[np_] = final_state(folder)
    t1 = thermo[1]
    assert t1["bag[3]"][-1] > 1.0  # bonds well stretched: max tension above 1 N
    for np_ in (2, 3):
        for key in ("bag[1]", "bag[2]", "bag[3]", "bag[4]", "bag[9]", "bag[14]", "ke", "rot"):
            err = np.abs(thermo[np_][key] - t1[key]).max() / np.abs(t1[key]).max()
            assert err < 1e-11, (np_, key, err)
        dx = max(np.abs(state[np_][c] - state[1][c]).max() for c in ("x", "y"))
        dw = np.abs(state[np_]["omegaz"] - state[1]["omegaz"]).max()
        print(f"{np_} ranks: T_mean history within {np.abs(thermo[np_]['bag[1]'] - t1['bag[1]']).max():.1e} N, "
              f"positions within {dx:.1e} m, spins within {dw:.1e} rad/s")
        assert dx < 1e-13 and dw < 1e-8


def test_bag_conserves_energy(tmp_path, engine, ranks):
    """Without damping or contacts, kinetic + rotational + bond energy stays
    constant to O(dt^2) (velocity Verlet), at 1 and 2 ranks: the bond forces and
    torques derive from the bond energy, across rank boundaries too.  Halving the
    time step divides the energy error by 4."""
    data = bag_data(tmp_path / "bag.data")
    errors = []
    for dt, steps in ((5e-6, 4000), (2.5e-6, 8000)):
        folder = tmp_path / f"dt{dt}"
        run("bag_chain_bag.in", folder, np=ranks, engine=engine, data=data, steps=steps, every=100, dt=dt)
        t = thermo_blocks(folder)[-1]
        e = t["ke"] + t["rot"] + t["bag[14]"]
        errors.append(np.abs(e - e[0]).max() / t["bag[14]"].max())
        assert t["bag[14]"].max() > 0.1 * (t["ke"][0] - t["ke"].min())
    print(f"bag energy error (of the largest bond energy): {errors[0]:.2e} at dt = 5e-6 s, {errors[1]:.2e} at "
          f"2.5e-6 s (ratio {errors[0] / errors[1]:.2f})")
    assert errors[0] < 1e-4
    assert 3.5 < errors[0] / errors[1] < 4.5


def test_bag_geometry_outputs(tmp_path):
    """Perimeter, reference perimeter, width, height, shoelace area and centre of
    the global vector against the same quantities computed from the dumped centres."""
    data = bag_data(tmp_path / "bag.data")
    run("bag_chain_bag.in", tmp_path, np=2, data=data, pair=1, libdir=LIBDIR)
    t = thermo_blocks(tmp_path)[-1]
    first, last = [f.sorted_by("id") for f in (read_dump(tmp_path / "final.dump")[0],
                                               read_dump(tmp_path / "final.dump")[-1])]

    def shape(f):
        x, y = f["x"], f["y"]
        seg = np.hypot(np.roll(x, -1) - x, np.roll(y, -1) - y)
        area = 0.5 * abs(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
        return dict(L=seg.sum(), width=x.max() - x.min(), height=y.max() - y.min(), area=area,
                    xc=x.mean(), yc=y.mean(), seg=seg)

    s0, s = shape(first), shape(last)
    want = {"bag[4]": s["L"], "bag[5]": s0["L"], "bag[6]": s["L"] - s0["L"], "bag[7]": s["width"],
            "bag[8]": s["height"], "bag[9]": s["area"], "bag[10]": s["xc"], "bag[11]": s["yc"]}
    for key, value in want.items():
        assert t[key][-1] == pytest.approx(value, rel=1e-12, abs=1e-15), key
    print(f"bag: L0 = {s0['L']:.6f} m (paper 0.9142), S = {s0['area']:.6f} m^2, B x H = {s0['width']:.4f} x "
          f"{s0['height']:.4f} m; at the end dL = {s['L'] - s0['L']:.3e} m, area {s['area']:.6f} m^2")
    # per-bond data: chain order, angle around the centre, tension from the stretch
    step, rows = local_frames(tmp_path)[-1]
    assert step == last.step and len(rows["T"]) == 180
    ids = np.arange(1, 181)
    assert np.array_equal(rows["id1"], ids) and np.array_equal(rows["id2"], np.roll(ids, -1))
    xm = 0.5 * (last["x"] + np.roll(last["x"], -1))
    ym = 0.5 * (last["y"] + np.roll(last["y"], -1))
    assert np.allclose(rows["x"], xm, rtol=0, atol=1e-15) and np.allclose(rows["y"], ym, rtol=0, atol=1e-15)
    assert np.allclose(rows["angle"], np.arctan2(ym - s["yc"], xm - s["xc"]), rtol=0, atol=1e-12)
    assert np.allclose(rows["r"], s["seg"], rtol=1e-14)
    assert np.allclose(rows["T"], KNA * (s["seg"] - s0["seg"]), rtol=1e-9, atol=1e-9)
    assert rows["T"].mean() == pytest.approx(t["bag[1]"][-1], rel=1e-12)


def test_restart_continues_exactly(tmp_path):
    """1000 steps, restart, 1000 steps equals 2000 uninterrupted steps: bond state
    (shear forces, moments, reference lengths) comes from the restart file.  The
    restart is written at 2 ranks and read at 1 and 2."""
    data = bag_data(tmp_path / "bag.data")
    run("bag_chain_bag.in", tmp_path / "full", np=1, data=data, steps=2000)
    run("bag_chain_bag.in", tmp_path / "half", np=2, data=data, steps=1000, write_restart=1)
    full = final_state(tmp_path / "full")
    for np_ in (1, 2):
        folder = tmp_path / f"cont{np_}"
        folder.mkdir()
        (folder / "bag.restart").symlink_to(tmp_path / "half" / "bag.restart")
        run("bag_chain_bag_restart.in", folder, np=np_, steps=1000)
        cont = final_state(folder, "final_restarted.dump")
        assert cont.step == full.step == 2000
        dx = max(np.abs(cont[c] - full[c]).max() for c in ("x", "y"))
        dv = max(np.abs(cont[c] - full[c]).max() for c in ("vx", "vy"))
        dw = np.abs(cont["omegaz"] - full["omegaz"]).max()
        tf, tc = thermo_blocks(tmp_path / "full")[-1], thermo_blocks(folder)[-1]
        dt_ = abs(tc["bag[1]"][-1] - tf["bag[1]"][-1])
        print(f"restart read at {np_} rank(s): positions within {dx:.1e} m, velocities {dv:.1e} m/s, "
              f"spins {dw:.1e} rad/s, T_mean {dt_:.1e} N")
        assert dx < 1e-13 and dv < 1e-9 and dw < 1e-7 and dt_ < 1e-9


# ---------------------------------------------------------------------------
# Critical time step

def exact_chain_limit(n: int) -> float:
    """2 / omega_max of a straight 2D chain of n bag disks (DOFs x, y, theta),
    from its stiffness matrix built here from the bond kinematics: normal spring
    kn A on the stretch, shear spring ks A on the slip of the bond centre
    (uB - uA).t - l thA - l thB (l = half the spacing), bending spring kn I on thB - thA."""
    k = np.zeros((3 * n, 3 * n))
    l = 0.5 * SPACING
    for b in range(n - 1):
        a, c = 3 * b, 3 * b + 3
        for g, stiff in (({a: -1, c: 1}, KNA), ({a + 1: -1, c + 1: 1, a + 2: -l, c + 2: -l}, KSA),
                         ({a + 2: -1, c + 2: 1}, KNI)):
            vec = np.zeros(3 * n)
            for i, val in g.items():
                vec[i] = val
            k += stiff * np.outer(vec, vec)
    m = np.tile([MASS, MASS, DISK_INERTIA], n)
    w2 = np.linalg.eigvalsh(k / np.sqrt(np.outer(m, m))).max()
    return 2 / math.sqrt(w2)


def estimate_from_log(result) -> float:
    line = [l for l in result.output.splitlines() if "critical time step of the bonds" in l][0]
    return float(line.split("critical time step of the bonds")[1].split()[0])


def test_timestep_estimate_against_an_observed_blow_up(tmp_path):
    """A chain of 6 disks with a tiny random perturbation, run with the check off:
    bounded at 0.98 of the exact stable limit, blown up at 1.02 of it.  The fix's
    estimate (block Gershgorin, real masses and inertia) lies below the exact limit."""
    n = 6
    exact = exact_chain_limit(n)
    gen = np.random.default_rng(2)
    straight_chain(tmp_path / "chain.data", n, velocities=1e-6 * gen.uniform(-1, 1, (n, 2)),
                   omegas=1e-3 * gen.uniform(-1, 1, n))
    growth, estimate = {}, None
    for f in (0.98, 1.02):
        folder = tmp_path / f"f{f}"
        res = run("bag_chain_free.in", folder, data=tmp_path / "chain.data", dt=f * exact, steps=45, every=45,
                  args=f"1e8 1e7 chain ids 1 {n} open dtcheck off")
        estimate = estimate_from_log(res)
        a, b = [fr.sorted_by("id") for fr in read_dump(folder / "free.dump")]
        t = b.step * f * exact
        growth[f] = np.hypot(b["x"] - a["x"] - t * a["vx"], b["y"] - a["y"] - t * a["vy"]).max()
    print(f"6-disk chain: exact limit {exact:.6g} s, estimate {estimate:.6g} s ({estimate / exact:.3f} of it); "
          f"largest departure from the initial drift after 45 steps: {growth[0.98]:.1e} m at 0.98, {growth[1.02]:.1e} m at 1.02 of the limit")
    assert estimate <= exact and estimate > 0.8 * exact
    assert growth[0.98] < 1e-8
    assert growth[1.02] > 1e3 * growth[0.98]


@pytest.mark.parametrize("fraction,expect", [(0.4, "none"), (0.7, "warning"), (1.0, "error")])
def test_timestep_check(tmp_path, ranks, fraction, expect):
    """dtcheck 0.5 (default): silent below half the limit, a warning above, an
    error at or above the limit; the messages name the limit and what sets it."""
    straight_chain(tmp_path / "chain.data", 6)
    probe = run("bag_chain_free.in", tmp_path / "probe", np=ranks, data=tmp_path / "chain.data", steps=0, dt=1e-9)
    limit = estimate_from_log(probe)
    res = run("bag_chain_free.in", tmp_path, np=ranks, check=False, data=tmp_path / "chain.data", steps=1,
              dt=repr(fraction * limit))
    warnings = [w for w in res.warnings() if "bag/chain" in w]
    if expect == "none":
        assert res.returncode == 0 and not warnings
    elif expect == "warning":
        assert res.returncode == 0 and len(warnings) == 1
        assert "Fix bag/chain bag: the time step" in warnings[0] and "is above 0.5 of the stable limit" in warnings[0]
        assert "of the bond springs (translation of atom ID" in warnings[0]
    else:
        msg = error_message(res)
        assert "Fix bag/chain bag: the time step" in msg
        assert "s is at or above the stable limit" in msg and "reduce the time step" in msg


# ---------------------------------------------------------------------------
# Errors: each message names the style, the fix ID, the keyword and the value.

P = "Fix bag/chain bag: "
CHAIN = "1e8 1e7 chain ids 1 2 open"
USAGE = "'ids first last closed|open' or 'file path closed|open'"
ERRORS = [
    ("1e8", P + "expected 'fix ID group bag/chain kn ks chain ids|file ... [keyword value ...]', got 1 argument(s) "
            "after the style name"),
    ("abc 1e7 chain ids 1 2 open", P + "kn must be a number, got 'abc'"),
    ("0 1e7 chain ids 1 2 open", P + "kn must be > 0, got 0"),
    ("1e8 -1 chain ids 1 2 open", P + "ks must be >= 0, got -1"),
    ("1e8 1e7 lambda 1", P + "needs at least one 'chain ids first last closed|open' or 'chain file path closed|open'"),
    ("1e8 1e7 chain", P + "keyword 'chain' needs " + USAGE),
    ("1e8 1e7 chain ids 1 2", P + "keyword 'chain' needs " + USAGE),
    ("1e8 1e7 chain rows 1 2 open", P + "keyword 'chain' needs " + USAGE + ", got 'rows'"),
    ("1e8 1e7 chain ids 1 x open", P + "chain 1: atom IDs must be integers >= 1, got 'x'"),
    ("1e8 1e7 chain ids 0 2 open", P + "chain 1: atom IDs must be integers >= 1, got '0'"),
    ("1e8 1e7 chain ids 1 2 shut", P + "chain 1: expected 'closed' or 'open', got 'shut'"),
    ("1e8 1e7 chain ids 1 9 open", P + "chain 1: the ID range 1..9 is longer than the number of atoms (3)"),
    ("1e8 1e7 chain ids 1 2 closed", P + "chain 1: a closed chain needs at least 3 atoms, got 2"),
    ("1e8 1e7 chain ids 1 1 open", P + "chain 1: an open chain needs at least 2 atoms, got 1"),
    (CHAIN + " length", P + "chain 1: 'length' needs a value"),
    (CHAIN + " length -1", P + "chain 1: length must be > 0, got -1"),
    (CHAIN + " length abc", P + "chain 1: length must be a number, got 'abc'"),
    ("1e8 1e7 chain ids 1 3 open", P + "chain 1: atom ID 3 is not in group 'bag'"),
    ("1e8 1e7 chain ids 1 2 open chain ids 2 1 open",
     P + "atom ID 2 is in chain 1 and chain 2; a particle may belong to one chain only"),
    ("1e8 1e7 chain file nofile.txt open", P + "chain 1: cannot read the ID file 'nofile.txt'"),
    ("1e8 1e7 chain file bad.txt open", P + "chain 1: ID file 'bad.txt', line 2: 'x2' is not a positive integer atom ID"),
    (CHAIN + " lambda", P + "keyword 'lambda' needs a value"),
    (CHAIN + " lambda 0", P + "keyword 'lambda' must be > 0, got 0"),
    (CHAIN + " thickness -1", P + "keyword 'thickness' must be > 0, got -1"),
    (CHAIN + " tension_only", P + "keyword 'tension_only' needs 'yes' or 'no'"),
    (CHAIN + " tension_only maybe", P + "keyword 'tension_only' needs 'yes' or 'no', got 'maybe'"),
    (CHAIN + " strength 1e6", P + "keyword 'strength' needs 'sigma_c tau_c'"),
    (CHAIN + " strength 1e6 -2", P + "keyword 'strength tau_c' must be > 0, got -2"),
    (CHAIN + " strength x 1", P + "keyword 'strength sigma_c' must be a number, got 'x'"),
    (CHAIN + " damping -0.1", P + "keyword 'damping' must be >= 0, got -0.1"),
    (CHAIN + " damping x", P + "keyword 'damping' must be a number, got 'x'"),
    (CHAIN + " dtcheck 2", P + "keyword 'dtcheck' needs a fraction in (0,1] or 'off', got '2'"),
    (CHAIN + " dtcheck", P + "keyword 'dtcheck' needs a fraction in (0,1] or 'off'"),
    (CHAIN + " local -1", P + "keyword 'local' must be >= 0, got -1"),
    (CHAIN + " local 1.5", P + "keyword 'local' must be an integer, got '1.5'"),
    (CHAIN + " foo", P + "unknown keyword 'foo'"),
]


@pytest.mark.parametrize("args,message", ERRORS, ids=[a for a, _ in ERRORS])
def test_argument_errors(tmp_path, ranks, args, message):
    (tmp_path / "bad.txt").write_text("# bag\n1 x2\n")
    res = run("bag_chain_errors.in", tmp_path, np=ranks, check=False, timeout=60, args=args)
    assert message in error_message(res)


SETUP_ERRORS = [
    (dict(group="all", args="1e8 1e7 chain ids 2 4 open"), P + "chain 1: atom ID 4 does not exist"),
    (dict(astyle="atomic", props="mass * 1.0"),
     P + "needs per-atom radius, mass, omega and torque (atom_style granular or sphere)"),
    (dict(map="atom_modify sort 0 0"),
     P + "needs atom IDs and an atom map: put 'atom_modify map array' before the box is created"),
    (dict(dim=3, zbound="f", args=CHAIN + " thickness 1"), P + "keyword 'thickness' applies only in 2D (dimension 2)"),
    (dict(comm="communicate single cutoff 0.02"),
     P + "needs the velocities of ghost atoms: add 'communicate single vel yes' before the run"),
    (dict(extra="run_style respa 2 2"), P + "run_style respa is not supported"),
    (dict(props="set group all diameter 0.0 density 440"), P + "atom ID 1 of a chain needs radius > 0 and mass > 0"),
    # no pair style: the ghost cutoff is the neighbor skin, 1 mm
    (dict(comm="communicate single vel yes"),
     P + "bond 1 of chain 1 (atoms 1-2) is 0.00508 m long, longer than the ghost cutoff 0.001 m, so its atoms may not "
         "see each other across MPI ranks; raise the ghost cutoff with 'communicate single cutoff <length> vel yes'"),
]


@pytest.mark.parametrize("variables,message", SETUP_ERRORS, ids=[m.split(": ", 1)[1][:40] for _, m in SETUP_ERRORS])
def test_setup_errors(tmp_path, ranks, variables, message):
    res = run("bag_chain_errors.in", tmp_path, np=ranks, check=False, timeout=60, **variables)
    assert message in error_message(res)


def test_error_when_restarted_with_other_chains(tmp_path, ranks):
    # disks large enough (20 mm) that atoms 2 and 3 are neighbours of a chain
    run("bag_chain_errors.in", tmp_path, np=ranks, write_restart=1, group="all", args="1e8 1e7 chain ids 1 3 open",
        comm="communicate single cutoff 0.1 vel yes", props="set group all diameter 0.04 density 440")
    res = run("bag_chain_errors_restart.in", tmp_path, np=ranks, check=False, timeout=60)
    assert (P + "the chains differ from those stored in the restart file (1 chain(s), 2 bonds): define the fix with "
                "the same chains as before the restart") in error_message(res)


# ---------------------------------------------------------------------------
# Options

@pytest.mark.parametrize("opts,area", [("lambda 0.5", 0.5 * AREA), ("thickness 0.2", 0.2 * AREA)])
def test_radius_multiplier_and_thickness_scale_the_section(tmp_path, opts, area):
    """A = 2 lambda min(R) t: the normal force scales with lambda and t."""
    v, steps, dt = 0.01, 100, 1e-6
    rows, _, _ = two_disk_run(tmp_path, 1, steps, dt, args=f"1e8 1e7 chain ids 1 2 open {opts}", v2=(v, 0, 0))
    assert rows["T"][0] == pytest.approx(KN * area * v * steps * dt, rel=1e-9)


def test_given_reference_length_prestresses_the_chain(tmp_path):
    """chain ... length L: a bond at distance r starts with tension kn A (r - L)."""
    rows, _, _ = two_disk_run(tmp_path, 1, 1, 1e-9, args="1e8 1e7 chain ids 1 2 open length 0.005")
    assert rows["T"][0] == pytest.approx(KNA * (SPACING - 0.005), rel=1e-9)


def test_bond_damping_decay(tmp_path):
    """Two free disks oscillating along their bond with dashpot ratio beta: the
    stretch decays by exp(-2 pi beta / sqrt(1 - beta^2)) per period."""
    beta = 0.05
    two_disks(tmp_path / "two.data", v2=(0.01, 0, 0))
    mu = MASS / 2
    period = 2 * math.pi / (math.sqrt(KNA / mu) * math.sqrt(1 - beta ** 2))
    dt = period / 400
    run("bag_chain_free.in", tmp_path, data=tmp_path / "two.data", dt=dt, steps=2000, every=1,
        args=f"1e8 0 chain ids 1 2 open damping {beta}")
    frames = [f.sorted_by("id") for f in read_dump(tmp_path / "free.dump")]
    stretch = np.array([f["x"][1] - f["x"][0] - SPACING for f in frames])
    inner = (stretch[1:-1] > stretch[:-2]) & (stretch[1:-1] >= stretch[2:])
    peaks = stretch[1:-1][inner]
    ratios = peaks[1:] / peaks[:-1]
    want = math.exp(-2 * math.pi * beta / math.sqrt(1 - beta ** 2))
    err = np.abs(ratios / want - 1).max()
    print(f"bond damping beta = {beta}: peak ratio {ratios.mean():.6f} per period (analytic {want:.6f}), "
          f"max error {err:.1e}")
    assert len(peaks) >= 4 and err < 2e-3


def test_several_chains_from_ranges_and_files(tmp_path, ranks):
    """Two chains in one fix (one by ID range, one from an ID file): per-chain
    blocks of the global vector after the fix-wide one; the fix-wide block sums
    lengths, areas and counts and takes the tension extremes over both."""
    a = outline(60, Stadium(0.09, 0.04, -0.1, 0.0))
    b = outline(40, Stadium(0.06, 0.03, 0.1, 0.02))
    x = np.vstack([a, b])
    gen = np.random.default_rng(8)
    write_data(tmp_path / "two_bags.data", x, D, RHO, BOX2D, velocities=0.05 * gen.uniform(-1, 1, (100, 2)))
    ids = "\n".join(str(i) for i in range(61, 101))
    (tmp_path / "bag2.ids").write_text(f"# second bag, in order\n{ids}\n")
    run("bag_chain_free.in", tmp_path, np=ranks, data=tmp_path / "two_bags.data", steps=200, every=200, dt=5e-6,
        args="1e8 1e7 chain ids 1 60 closed chain file bag2.ids closed",
        extra="thermo_style custom step " + " ".join(f"f_bag[{k}]" for k in range(1, 43)))
    t = {k: v[-1] for k, v in thermo_blocks(tmp_path)[-1].items()}
    v = lambda block, k: t[f"bag[{14 * block + k}]"]
    frame = read_dump(tmp_path / "free.dump")[-1].sorted_by("id")
    for block, sl in ((1, slice(0, 60)), (2, slice(60, 100))):
        px, py = frame["x"][sl], frame["y"][sl]
        length = np.hypot(np.roll(px, -1) - px, np.roll(py, -1) - py).sum()
        assert v(block, 4) == pytest.approx(length, rel=1e-12)
        assert v(block, 10) == pytest.approx(px.mean(), rel=1e-12)
    assert v(0, 4) == pytest.approx(v(1, 4) + v(2, 4), rel=1e-14)
    assert v(0, 9) == pytest.approx(v(1, 9) + v(2, 9), rel=1e-14)
    assert v(0, 3) == max(v(1, 3), v(2, 3)) and v(0, 2) == min(v(1, 2), v(2, 2))
    assert v(0, 1) == pytest.approx((60 * v(1, 1) + 40 * v(2, 1)) / 100, rel=1e-12)
    assert v(0, 7) == pytest.approx(frame["x"].max() - frame["x"].min(), rel=1e-12)
    assert v(0, 14) == pytest.approx(v(1, 14) + v(2, 14), rel=1e-12)


def test_three_d_spheres_pulled_apart(tmp_path, engine, ranks):
    """3D: A = pi R^2, so the normal force is kn pi R^2 delta."""
    v, steps, dt = 0.01, 100, 1e-6
    box = ((-0.1, 0.1), (-0.1, 0.1), (-0.1, 0.1))
    rows, th, _ = two_disk_run(tmp_path, ranks, steps, dt, engine=engine, v2=(0, 0, v), offset=(0, 0, SPACING), box=box,
                               origin=(0.0, 0.0, -0.5 * SPACING), dim=3, zbound="f")
    want = KN * math.pi * R * R * v * steps * dt
    print(f"3D: T = {rows['T'][0]:.12g} N (kn pi R^2 delta = {want:.12g})")
    assert rows["T"][0] == pytest.approx(want, rel=1e-9)
    assert th["fz1"] == pytest.approx(want, rel=1e-9) and th["fz2"] == pytest.approx(-want, rel=1e-9)


def test_outline_include_matches_the_geometry_generator(tmp_path, ranks):
    """decks/lib/bag_outline.in (create_atoms single in a loop) puts the bag atoms
    where soilbag.model.geometry's Stadium does, IDs in the same order at any rank
    count; the fix's perimeter, extents and area of that outline are Eqs. 8-9's
    to the discretisation (chords of the arcs)."""
    run("bag_chain_outline.in", tmp_path, np=ranks, libdir=LIBDIR)
    f = read_dump(tmp_path / "outline.dump")[0].sorted_by("id")
    st = Stadium(0.40, 0.10, 0.01, -0.02)
    want = outline(180, st)
    dev = max(np.abs(f["x"] - want[:, 0]).max(), np.abs(f["y"] - want[:, 1]).max())
    t = {k: v[-1] for k, v in thermo_blocks(tmp_path)[-1].items()}
    print(f"outline include vs geometry.Stadium: {dev:.1e} m; L = {t['bag[4]']:.6f} m (Eq. 8: {st.perimeter:.6f}), "
          f"area {t['bag[9]']:.7f} m^2 (Eq. 9: {st.area:.7f}), B x H = {t['bag[7]']:.5f} x {t['bag[8]']:.5f} m")
    assert dev < 1e-14
    assert t["bag[4]"] == pytest.approx(t["bag[5]"], rel=1e-15)        # at creation L = L0
    assert t["bag[4]"] == pytest.approx(st.perimeter, rel=2e-4)
    assert t["bag[9]"] == pytest.approx(st.area, rel=1e-3)
    assert t["bag[8]"] == pytest.approx(0.10, rel=1e-12)

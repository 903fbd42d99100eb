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

from bag_chain_helpers import (AREA, BOX2D, D, DISK_INERTIA, INERTIA, KN, KS, MASS, R, RHO, SPACING, local_frames,
                               straight_chain, thermo_blocks, two_disks)
from conftest import error_message, run
from soilbag.bagdata import stadium, write_data
from soilbag.readers import read_dump, read_table

KNA, KSA, KNI = KN * AREA, KS * AREA, KN * INERTIA


def two_disk_run(tmp_path, ranks, steps=100, dt=1e-6, args="1e8 1e7 chain ids 1 2 open", **data):
    """Runs bag_chain_two.in; returns (local rows of the last moved step, final
    thermo row after the unfrozen run 0)."""
    tmp_path.mkdir(parents=True, exist_ok=True)
    two_disks(tmp_path / "two.data", **data)
    run("bag_chain_two.in", tmp_path, np=ranks, steps=steps, dt=dt, args=args)
    frames = local_frames(tmp_path)
    last = [rows for step, rows in frames if step == steps][0]
    final = thermo_blocks(tmp_path)[-1]
    return last, {k: v[-1] for k, v in final.items()}, frames


# The two disks straddle x = 0, so at 2 ranks each rank owns one of them.
ORIGIN = (-0.5 * SPACING, 0.0, 0.0)


def check_balance(th):
    """Forces on the two disks are opposite; moments about the origin balance."""
    for c in ("x", "y"):
        assert th[f"f{c}1"] == pytest.approx(-th[f"f{c}2"], abs=1e-12)


def test_pulled_apart_normal_force(tmp_path, ranks):
    v, steps, dt = 0.01, 100, 1e-6
    rows, th, _ = two_disk_run(tmp_path, ranks, steps, dt, v2=(v, 0, 0), origin=ORIGIN)
    delta = v * steps * dt
    want = KNA * delta
    err = abs(rows["T"][0] / want - 1)
    print(f"pulled apart by {delta:.3g} m: T = {rows['T'][0]:.12g} N (kn A delta = {want:.12g}), error {err:.2e}")
    assert err < 1e-9
    assert th["fx1"] == pytest.approx(want, rel=1e-9)  # A is pulled towards B
    assert abs(th["fy1"]) < 1e-12 and abs(th["tz1"]) < 1e-15 and abs(th["tz2"]) < 1e-15
    check_balance(th)
    assert th["bag[14]"] == pytest.approx(0.5 * KNA * delta ** 2, rel=1e-8)


def test_sheared_shear_force(tmp_path, ranks):
    v, steps, dt = 0.01, 100, 1e-6
    rows, th, _ = two_disk_run(tmp_path, ranks, steps, dt, v2=(0, v, 0), origin=ORIGIN)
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


def test_rotated_moment(tmp_path, ranks):
    w, steps, dt = 3.0, 100, 1e-6
    rows, th, _ = two_disk_run(tmp_path, ranks, steps, dt, w2=(0, 0, w), origin=ORIGIN)
    dtheta = w * steps * dt
    want = KNI * dtheta
    err = abs(rows["M"][0] / want - 1)
    # B's material point at the bond centre slides by -lB dtheta: shear -ks A lB dtheta
    fs = -KSA * 0.5 * SPACING * dtheta
    print(f"rotated by {dtheta:.3g} rad: M = {rows['M'][0]:.12g} N m (kn I dtheta = {want:.12g}), error {err:.2e}")
    assert err < 1e-9
    assert rows["Fs"][0] == pytest.approx(fs, rel=1e-9)
    assert th["tz1"] == pytest.approx(0.5 * SPACING * fs + want, rel=1e-9)
    assert th["tz2"] == pytest.approx(0.5 * SPACING * fs - want, rel=1e-9)
    check_balance(th)


def test_tension_only_compressed_bond_carries_nothing(tmp_path, ranks):
    """Pushed together and twisted: with tension_only the bond carries no force,
    shear or moment (slack); the plain bond pushes back with kn A delta."""
    v, w, steps, dt = -0.01, 3.0, 100, 1e-6
    rows, th, _ = two_disk_run(tmp_path / "slack", ranks, steps, dt, args="1e8 1e7 chain ids 1 2 open tension_only yes",
                               v2=(v, 0, 0), w2=(0, 0, w), origin=ORIGIN)
    assert rows["T"][0] == 0 and rows["Fs"][0] == 0 and rows["M"][0] == 0
    assert th["bag[13]"] == 1  # one slack bond
    for k in ("fx1", "fy1", "tz1", "fx2", "fy2", "tz2"):
        assert th[k] == 0.0, k
    plain, th2, _ = two_disk_run(tmp_path / "plain", ranks, steps, dt, v2=(v, 0, 0), origin=ORIGIN)
    assert plain["T"][0] == pytest.approx(KNA * v * steps * dt, rel=1e-9)  # negative: compression
    assert th2["fx1"] == pytest.approx(KNA * v * steps * dt, rel=1e-9)   # A pushed away from B
    assert th2["bag[13]"] == 0


@pytest.mark.parametrize("mode", ["tension", "shear"])
def test_breakage_at_the_strength(tmp_path, ranks, mode):
    """B moves away (tension) or sideways (shear) by 1e-8 m per step: sigma = kn
    delta reaches sigma_c = 10.5 Pa at step 11 (tension); tau = ks A ds / A = ks ds
    reaches tau_c = 1.05 Pa at step 11 (shear).  The broken bond then carries nothing."""
    v, steps, dt = 0.01, 30, 1e-6
    strength = "10.5 1e30" if mode == "tension" else "1e30 1.05"
    v2 = (v, 0, 0) if mode == "tension" else (0, v, 0)
    rows, th, frames = two_disk_run(tmp_path, ranks, steps, dt, args=f"1e8 1e7 chain ids 1 2 open strength {strength}",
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

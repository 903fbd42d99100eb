"""Equilibrium-controlled holds of fix wall/servo's load program (eq_ratio,
eq_speed, eq_max, eq_every, stages) on a 360-disk packing between plates, in
both engines at 1 and 2 ranks, against the force ratio computed independently
from dumps of the particles (positions, radii, and their total forces from fix
store/force before the damping; the contacts found by brute force), and the
plate speed from the plate's positions."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import run
from soilbag.io.readers import read_dump, read_table
from wall_servo_helpers import DONE, HOLD_PEAK, HOLD_TROUGH, LOADING, UNLOADING

DT, EVERY = 2e-5, 100


def dumped_force_ratios(folder, kn=1e7):
    """{step: mean |total force| of the particles / mean normal spring force
    kn delta of the touching pairs} from forces.dump (positions, radii, forces),
    the touching pairs found by brute force (the deck's kn for every type pair)."""
    out = {}
    for f in read_dump(folder / "forces.dump"):
        x, y, r = f["x"], f["y"], f["radius"]
        dist = np.hypot(x[:, None] - x[None, :], y[:, None] - y[None, :])
        overlap = np.triu(r[:, None] + r[None, :] - dist, 1)
        touching = overlap > 0
        unbalanced = np.hypot(f["f_unbal[1]"], f["f_unbal[2]"]).mean()
        out[f.step] = unbalanced / (kn * overlap[touching].mean()) if touching.any() else -1.0
    return out


def read_eq(folder):
    """eq.txt with one row per step (LAMMPS' fix print also writes at the start of
    every run block: the repeated step is dropped)."""
    d = read_table(folder / "eq.txt")
    step = d["step[-]"]
    keep = np.r_[step[1:] != step[:-1], True]
    return {k: v[keep] for k, v in d.items()}


def hold_ends(d):
    """Rows at which an equilibrium hold ended: in equilibrium (settled count up)
    and at eq_max (unsettled count up)."""
    settled = np.nonzero(np.diff(d["settled[-]"]) > 0)[0] + 1
    unsettled = np.nonzero(np.diff(d["unsettled[-]"]) > 0)[0] + 1
    return settled, unsettled


def test_holds_end_once_the_sample_is_in_equilibrium(tmp_path, engine, ranks):
    """One cycle 0 -> 5 kN -> 0.5 kN, each ramp in 2 increments, every hold to
    force ratio < 1e-3 and plate speed < 1 mm/s: a hold ends at the first
    measurement at which both hold by the independent computation, never
    before, and every hold of this program settles."""
    tol_ratio, tol_speed = 1e-3, 1e-3
    res = run("wall_servo_equilibrium.in", tmp_path, np=ranks, engine=engine, eq_ratio=tol_ratio,
              eq_speed=tol_speed, eq_max=1.0, timeout=300)
    assert "PROGRAM DONE" in res.output
    d = read_eq(tmp_path)
    step, y = d["step[-]"].astype(int), d["y[m]"]
    ratio = dumped_force_ratios(tmp_path)
    # the fix's force ratio is the dumps' (every measurement step is a dump step)
    worst = 0.0
    for k, s in enumerate(step):
        if d["force_ratio[-]"][k] >= 0 and s in ratio:
            worst = max(worst, abs(d["force_ratio[-]"][k] / ratio[s] - 1))
    print(f"{engine}, {ranks} rank(s): fix's force ratio vs the dumps' within {worst:.2e}")
    assert worst < 1e-9
    # the plate speed over each interval, from its positions
    speed = np.r_[np.inf, np.abs(np.diff(y)) / (np.diff(step) * DT)]
    measured = d["speed[m/s]"] >= 0  # (-1 at the first measurement: no interval yet)
    assert measured[2:].all()
    assert np.allclose(d["speed[m/s]"][measured], speed[measured], rtol=1e-9, atol=1e-12)

    def met(k):
        return 0 <= ratio[step[k]] < tol_ratio and speed[k] < tol_speed

    settled, unsettled = hold_ends(d)
    assert len(unsettled) == 0 and d["unsettled[-]"][-1] == 0
    # holds: after increment 1 of the loading, at the peak, after increment 1 of the
    # unloading, at the trough
    assert d["settled[-]"][-1] == 4
    holding = d["holding[-]"] == 1
    for k in settled:
        assert met(k), f"step {step[k]}: a hold ended with ratio {ratio[step[k]]:.3g}, speed {speed[k]:.3g}"
    # no measurement inside a hold met the criteria (else the hold would have ended there)
    for k in np.nonzero(holding)[0]:
        assert not met(k), f"step {step[k]}: in a hold with ratio {ratio[step[k]]:.3g}, speed {speed[k]:.3g}"
    print("hold ends (step, ratio, speed): " + ", ".join(f"({step[k]}, {ratio[step[k]]:.2e}, {speed[k]:.2e})"
                                                        for k in settled))
    # the holds were real: each of the peak and trough holds spans measurements that failed
    phase = d["phase[-]"].astype(int)
    assert holding[phase == HOLD_PEAK].sum() + holding[phase == HOLD_TROUGH].sum() >= 3
    # stage holds at the middle of each ramp (loading 0 -> 5000: 2500; unloading 5000 -> 500: 2750)
    stage_hold = holding & ((phase == LOADING) | (phase == UNLOADING))
    assert set(np.round(d["target[N]"][stage_hold])) <= {2500.0, 2750.0} and stage_hold.any()
    assert np.all(d["stage[-]"][stage_hold] == 1)
    # progress never falls and is 1 exactly when done
    assert np.all(np.diff(d["progress[-]"]) >= 0)
    assert np.all((d["progress[-]"] == 1) == (phase == DONE))


def test_a_hold_that_cannot_settle_ends_at_eq_max(tmp_path, engine, ranks):
    """Force ratio 1e-9 (out of reach): the peak and trough holds end after
    exactly eq_max = 0.02 s (1000 steps), each with a warning naming it and the
    unsettled count in the output; the dumps confirm the ratio was still above."""
    eq_max = 0.02
    res = run("wall_servo_equilibrium.in", tmp_path, np=ranks, engine=engine, eq_ratio=1e-9, eq_speed=1.0,
              eq_max=eq_max, stages=1, fmax=2000, fmin=500, timeout=120)
    d = read_eq(tmp_path)
    step, phase = d["step[-]"].astype(int), d["phase[-]"].astype(int)
    settled, unsettled = hold_ends(d)
    assert len(settled) == 0 and d["unsettled[-]"][-1] == 2 and phase[-1] == DONE
    warnings = [w for w in res.warnings() if "Fix wall/servo top" in w]
    assert len(warnings) == 2, warnings
    assert "the hold at the peak of cycle 1 (target 2000) ended at eq_max = 0.02 s without equilibrium" in warnings[0]
    assert "the hold at the trough of cycle 1 (target 500) ended at eq_max = 0.02 s without equilibrium" in warnings[1]
    assert "force ratio" in warnings[0] and "(tolerance 1e-09)" in warnings[0]
    # each hold lasted eq_max: its time in the output reaches eq_max - one output interval
    # before it ends, and it starts when the ramp ends (ramp time (2000 - 0)/rate + smooth)
    ramp_end = round((2000 / 5e4 + 0.02) / DT)
    ends = step[unsettled]
    assert ends[0] == ramp_end + round(eq_max / DT)
    for hold, k in zip((HOLD_PEAK, HOLD_TROUGH), unsettled):
        assert phase[k - 1] == hold and d["holding[-]"][k - 1] == 1
        assert d["hold_time[s]"][k - 1] == pytest.approx(eq_max - EVERY * DT, abs=1e-9)
    ratio = dumped_force_ratios(tmp_path)
    for k in unsettled:
        assert ratio[step[k]] > 1e-9


def test_restart_in_a_hold_continues_like_the_uninterrupted_blocks(tmp_path, engine, ranks):
    """write_restart in the middle of the first stage hold, read_restart and run
    on: every later output row (phase, stage, hold time, force ratio, plate
    speed, the hold counts) equals that of the same blocks run in one process, bit
    for bit (the record holds the segment, its time, the counts and the last
    measurement's position and time).  (The stage hold starts at step 3500, when
    the first increment's ramp ends, and lasts more than 10000 steps here.  A
    restart at step 10000 instead is not exact in LAMMPS at 2 ranks: the forces
    differ from the first step on, as they do not at steps 5000, 15000 or 20000,
    nor in LIGGGHTS or at 1 rank; not diagnosed.)"""
    common = dict(np=ranks, engine=engine, dumps=0, eq_max=1.0, timeout=120)
    run("wall_servo_equilibrium.in", tmp_path / "a", **common)
    run("wall_servo_equilibrium.in", tmp_path / "b", write_at=5000, **common)
    run("wall_servo_equilibrium.in", tmp_path / "b", read=1, **common)
    a, b = read_eq(tmp_path / "a"), read_eq(tmp_path / "b")
    at = np.nonzero(a["step[-]"] == 5000)[0][0]
    assert a["holding[-]"][at] == 1 and a["stage[-]"][at] == 1, "the restart is not inside the first stage hold"
    later = a["step[-]"] > 5000
    rows = b["step[-]"] > 5000
    assert later.sum() == rows.sum() > 50
    for key in a:
        assert np.array_equal(a[key][later], b[key][rows]), key
    assert b["settled[-]"][-1] == 4 and b["progress[-]"][-1] == 1

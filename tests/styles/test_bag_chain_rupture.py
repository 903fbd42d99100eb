"""Breakage that runs on: a closed ring of bonded disks under internal pressure,
raised until its bonds break, then driven apart (issue 18).

Independent answer (statics of a regular polygon, the Laplace law with its
polygon factor): a pressure p on the polygon of the n centres puts p s cos(pi/n)
on each disk (s the side), and a disk is in equilibrium when its two bonds carry
T = p s cos(pi/n) / (2 sin(pi/n)) = p a, a = R cos(pi/n) the apothem.  The
symmetric ring has no bending, so a bond breaks at sigma = T/A = sigma_c:
p_c = sigma_c A / (R_c cos(pi/n)), with R_c the ring's radius at the break,
R_c = r_c / (2 sin(pi/n)) and r_c = r0 + sigma_c/kn the bond length at which the
normal force kn A (r - r0) reaches sigma_c A.  So, with nothing taken from the run,
p_c = 2 sigma_c A tan(pi/n) / (r0 + sigma_c/kn).

After the break the disks fly apart far beyond the ghost cutoff: the run must go
on (it stopped with "longer than the ghost cutoff" before), at 1 and 2 ranks (the
ring straddles the rank boundary x = 0), and the broken bonds stay reported.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from bag_chain_helpers import AREA, BOX2D, D, KN, RHO, SPACING, local_frames, thermo_blocks
from conftest import run
from soilbag.io.bagdata import write_data
from soilbag.io.readers import read_dump, read_table

N, SIGMA_C, PRATE, DT, CUTOFF = 40, 1e4, 1500.0, 2e-5, 0.008
BOX = ((-0.4, 0.4), (-0.4, 0.4), BOX2D[2])


def ring(n: int, chord: float) -> np.ndarray:
    radius = chord / (2 * math.sin(math.pi / n))
    phi = 2 * math.pi * np.arange(n) / n + 0.5 * math.pi / n  # no disk on the rank boundary x = 0
    return np.column_stack([radius * np.cos(phi), radius * np.sin(phi)])


def test_ring_ruptures_at_the_laplace_pressure_and_runs_on(tmp_path, engine, ranks):
    write_data(tmp_path / "ring.data", ring(N, SPACING), D, RHO, BOX)
    res = run("bag_chain_ring_rupture.in", tmp_path, np=ranks, engine=engine, n=N, prate=PRATE, dt=DT,
              ghost_cutoff=CUTOFF, args=f"{KN!r} 1e7 chain ids 1 {N} closed strength {SIGMA_C!r} none")
    assert "FINISHED" in res.output, res.output[-3000:]

    # the rupture pressure against Laplace's, with the polygon factor
    events = read_table(tmp_path / "leaks.txt")
    kinds = events["kind[-]"]
    breaks = kinds == 3
    first = int(events["step[-]"][breaks].min())
    p_run = PRATE * first * DT
    r_c = SPACING + SIGMA_C / KN
    p_c = 2 * SIGMA_C * AREA * math.tan(math.pi / N) / r_c
    strain = events["strain[-]"][breaks][events["step[-]"][breaks] == first]
    print(f"{engine} np{ranks}: first break at step {first}: p = {p_run:.6g} Pa, Laplace with the polygon factor "
          f"{p_c:.6g} Pa (error {p_run / p_c - 1:+.2e}); strain at the break {strain.min():.6g} "
          f"(sigma_c / (kn r0) = {SIGMA_C / (KN * SPACING):.6g}); {breaks.sum()} bonds broke")
    assert p_run == pytest.approx(p_c, rel=0.01)
    assert np.all(np.abs(strain / (SIGMA_C / (KN * SPACING)) - 1) < 0.01)
    assert np.all(events["limit[-]"][breaks] >= 1.0)  # broke in tension: sigma/sigma_c at the break
    ids = events["id[-]"][breaks].astype(int)
    assert len(set(ids)) == len(ids) > N // 2         # each broken bond recorded once; most go at once

    # the run went on: the disks are far apart, each broken bond still reported once, as broken,
    # with its length (also across ranks that no longer see the partner)
    final = read_dump(tmp_path / "final.dump")[-1].sorted_by("id")
    x, y = final["x"], final["y"]
    gaps = np.hypot(np.roll(x, -1) - x, np.roll(y, -1) - y)  # gaps[k]: bond k + 1 (atoms k + 1, k + 2)
    torn = gaps[ids - 1]
    print(f"after the break: the broken bonds' atoms {torn.min():.4f}-{torn.max():.4f} m apart, "
          f"{np.count_nonzero(torn > CUTOFF)} beyond the ghost cutoff {CUTOFF} m; ring radius "
          f"{np.hypot(x, y).mean():.3f} m")
    assert np.count_nonzero(torn > CUTOFF) > len(ids) // 2 and torn.max() > 3 * CUTOFF
    assert np.abs(x).max() < 0.35 and np.abs(y).max() < 0.35
    step, rows = local_frames(tmp_path)[-1]
    assert np.array_equal(rows["bond"].astype(int), np.arange(1, N + 1))  # every bond reported once
    assert np.array_equal(np.flatnonzero(rows["broken"]) + 1, np.sort(ids))
    assert np.all(rows["T"][rows["broken"] == 1] == 0)
    assert np.allclose(rows["r"], gaps, rtol=1e-9)                         # lengths also of unseen partners
    th = {k: v[-1] for k, v in thermo_blocks(tmp_path)[-1].items()}
    assert th["bag[12]"] == len(ids)

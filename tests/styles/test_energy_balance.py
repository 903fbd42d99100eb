"""fix energy/balance through the driver, at 1 and 2 ranks, against independent answers.

* Two disks colliding head-on with a dashpot lose (1 - e^2) of the normal
  kinetic energy, e = exp(-pi b / sqrt(1 - b^2)) with b = c / (2 sqrt(k m_eff))
  the damping ratio of the linear spring-dashpot (contact ends at zero overlap).
* Two disks sliding past each other for the whole contact lose to friction
  mu J (v_t0 - 3 mu J / (2 m_eff)): the slip speed falls by 3 mu dJ / m_eff per
  normal impulse dJ (1/m_t = (1/m1 + 1/m2)(1 + r^2 m / I) = 3 / m_eff for disks),
  J = 2 m_eff (2u) for an elastic normal impact.
* Energy conservation: kinetic + elastic + dissipated (this fix, plus fix
  damping/cundall's own books) minus the walls' work stays constant to the
  integrator's O(dt^2) error.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import DECKS, error_message, run
from soilbag.io.readers import read_table
from soilbag.io.runner import ROOT

LIBDIR = ROOT / "decks" / "lib"

M = math.pi * 0.005 ** 2 * 2650   # disk of the two-disk deck (per metre)
MEFF = 0.5 * M


def two(tmp_path, np_=1, **v):
    run("energy_balance_two.in", tmp_path, np=np_, **v)
    return read_table(tmp_path / "energy.txt")


def total(d):
    return d["KE_t[J]"] + d["KE_r[J]"] + d["E_pair[J]"] + d["D_visc[J]"] + d["D_tang[J]"]


def test_head_on_dashpot_restitution(tmp_path, ranks):
    gn = 2000.0   # per unit m_eff
    d = two(tmp_path, ranks, gn=gn)
    b = MEFF * gn / (2 * math.sqrt(5e8 * MEFF))
    e = math.exp(-math.pi * b / math.sqrt(1 - b * b))
    loss = (1 - e * e) * 0.5 * MEFF * 2.0 ** 2
    e_tot = total(d)
    print(f"dashpot loss {d['D_visc[J]'][-1]:.6g} J, closed form {loss:.6g} J; "
          f"final imbalance {(e_tot[-1] - e_tot[0]) / e_tot[0]:.1e}")
    assert d["contacts[-]"][-1] == 0 and d["contacts[-]"].max() == 1   # the contact opened and closed
    assert abs(d["D_visc[J]"][-1] / loss - 1) < 0.005
    assert abs(e_tot[-1] - e_tot[0]) < 1e-4 * e_tot[0]
    assert np.allclose(d["KE_t[J]"], d["KE_stock[J]"], rtol=1e-12)
    assert np.all(d["D_tang[J]"] == 0)


def test_sliding_collision_friction(tmp_path, ranks):
    mu, w = 0.05, 0.5
    d = two(tmp_path, ranks, mu=mu, w=w)
    jn = 2 * MEFF * 2.0
    loss = mu * jn * (2 * w) - 3 * mu ** 2 * jn ** 2 / (2 * MEFF)
    e_tot = total(d)
    print(f"friction loss {d['D_tang[J]'][-1]:.6g} J, closed form {loss:.6g} J; "
          f"final imbalance {(e_tot[-1] - e_tot[0]) / e_tot[0]:.1e}")
    assert abs(d["D_tang[J]"][-1] / loss - 1) < 0.02
    assert abs(e_tot[-1] - e_tot[0]) < 1e-4 * e_tot[0]
    assert d["D_tang[J]"][-1] > 0.05 * e_tot[0]                   # the check could fail without the friction term
    assert np.allclose(d["KE_r[J]"], d["KE_r_stock[J]"], rtol=1e-12)   # disk inertia m r^2 / 2


@pytest.mark.parametrize("case", [dict(w=0.5, mu=0.3, gn=2000.0), dict(w=0.05, mu=0.3, spin=300.0),
                                  dict(w=0.5, mu=0.3, dim=3)], ids=["damped", "spin", "3d"])
def test_oblique_collisions_conserve_energy(tmp_path, case):
    d = two(tmp_path, **case)
    e_tot = total(d)
    print(f"{case}: final imbalance {(e_tot[-1] - e_tot[0]) / e_tot[0]:.1e}, "
          f"dissipated {(d['D_visc[J]'][-1] + d['D_tang[J]'][-1]) / e_tot[0]:.3f} of the start")
    assert abs(e_tot[-1] - e_tot[0]) < 1e-4 * e_tot[0]
    assert d["D_tang[J]"][-1] > 0.01 * e_tot[0]
    assert np.allclose(d["KE_r[J]"], d["KE_r_stock[J]"], rtol=1e-12)


def test_pair_across_ranks_books_once(tmp_path):
    """At 2 ranks the pair spans the ranks (x = 0 splits the box) or lies on one."""
    a = two(tmp_path / "span", 2, mu=0.3, w=0.5, gn=2000.0)
    b = two(tmp_path / "one", 2, mu=0.3, w=0.5, gn=2000.0, shift=0.02)
    for key in ("E_pair[J]", "D_visc[J]", "D_tang[J]", "KE_t[J]", "contacts[-]"):
        assert np.allclose(a[key], b[key], rtol=1e-9, atol=1e-15), key


PACKING = dict(v0=0, damping=0.3, dt=1e-5, steps_down=16000, steps_up=6000, every=20, libdir=LIBDIR, here=DECKS)


def packing(folder, np_=1, **v):
    run("energy_balance_packing.in", folder, np=np_, **{**PACKING, **v})
    return read_table(folder / "balance.txt")


def stored_and_lost(d):
    return (d["KE[J]"] + d["E_pair[J]"] + d["E_wall[J]"] + d["D_visc[J]"] + d["D_tang[J]"] + d["D_damp[J]"])


def test_packing_between_walls_balances(tmp_path, ranks):
    d = packing(tmp_path, ranks)
    w = d["W_wall[J]"]
    imbalance = stored_and_lost(d) - stored_and_lost(d)[0] - w
    # the plate work by an independent, coarser rule: trapezoids over the printed rows
    y, f = d["y_top[m]"], d["F_top[N]"]
    w_rows = np.sum(0.5 * (f[1:] + f[:-1]) * -np.diff(y))
    print(f"plate work {w[-1]:.5g} J (from the rows {w_rows:.5g} J), imbalance {imbalance[-1]:.2e} J "
          f"({abs(imbalance).max() / w[-1]:.1e} of the work at most); dashpots {d['D_visc[J]'][-1]:.4g}, "
          f"sliding {d['D_tang[J]'][-1]:.4g}, local damping {d['D_damp[J]'][-1]:.4g}, plate springs "
          f"{d['E_wall[J]'].max():.4g} J at most")
    assert abs(w_rows / w[-1] - 1) < 0.02
    assert abs(imbalance).max() < 1e-3 * w[-1]
    for key in ("D_visc[J]", "D_tang[J]", "D_damp[J]"):
        assert d[key][-1] > 0.01 * w[-1], key
    assert d["E_wall[J]"].max() > 0.01 * w[-1] and d["E_pair[J]"].max() > 1e-3 * w[-1]


def test_packing_same_at_one_and_two_ranks(tmp_path):
    a = packing(tmp_path / "np1", 1, steps_down=4000, steps_up=0)
    b = packing(tmp_path / "np2", 2, steps_down=4000, steps_up=0)
    for key in ("KE[J]", "E_pair[J]", "E_wall[J]", "D_visc[J]", "D_tang[J]", "W_wall[J]", "contacts[-]"):
        assert np.allclose(a[key], b[key], rtol=1e-8, atol=1e-14), key


def test_restart_continues_the_books(tmp_path, ranks):
    full = packing(tmp_path / "full", ranks)
    packing(tmp_path / "part", ranks, write_restart=1)
    # the restart deck declares neither v0 nor libdir (the runner refuses variables a deck does not declare)
    run("energy_balance_packing_restart.in", tmp_path / "part", np=ranks,
        **{k: v for k, v in PACKING.items() if k not in ("v0", "libdir")})
    cont = read_table(tmp_path / "part" / "balance.txt")
    for key in ("D_visc[J]", "D_tang[J]", "W_wall[J]", "D_damp[J]"):
        print(f"{key}: uninterrupted {full[key][-1]:.9g}, restarted {cont[key][-1]:.9g}")
        assert abs(cont[key][-1] / full[key][-1] - 1) < 1e-6, key


ERRORS = [
    (dict(args="foo"), "Fix energy/balance eb: unknown keyword 'foo'"),
    (dict(args="wall"), "Fix energy/balance eb: keyword 'wall' needs the ID of a fix wall/servo"),
    (dict(args="wall nope"), "Fix energy/balance eb: keyword 'wall': no fix with ID 'nope'"),
    (dict(args="wall m1"), "Fix energy/balance eb: keyword 'wall': fix 'm1' is a fix property/global, not a fix "
                           "wall/servo"),
    (dict(args="wall top", after="fix top all wall/servo y 1.0 below kn 1e6 fixed"),
     "Fix energy/balance eb: keyword 'wall': fix 'top' is defined after this fix; define it before"),
    (dict(newton="on"), "Fix energy/balance eb: needs newton off (the granular decks' setting)"),
    (dict(model="hertz/stiffness tangential history"),
     "Fix energy/balance eb: knows pair_style gran model hooke/stiffness tangential history only"),
    (dict(model="hooke/stiffness tangential no_history"),
     "Fix energy/balance eb: knows pair_style gran model hooke/stiffness tangential history only"),
]


@pytest.mark.parametrize("variables,message", ERRORS, ids=[m.split(": ", 1)[1][:40] for _, m in ERRORS])
def test_errors(tmp_path, ranks, variables, message):
    res = run("energy_balance_errors.in", tmp_path, np=ranks, check=False, timeout=60, **variables)
    assert message in error_message(res)


def test_warns_about_a_wall_that_dissipates(tmp_path, ranks):
    res = run("energy_balance_errors.in", tmp_path, np=ranks, args="wall floor", wall_opts="beta 0.1")
    warnings = [w for w in res.warnings() if "energy/balance" in w]
    assert len(warnings) == 1
    assert ("Fix energy/balance eb: wall 'floor' damps or has friction for atom type 1; what it dissipates is "
            "not booked (the balance misses it)") in warnings[0]

"""Per-cycle metrics on synthetic loops with known answers."""
import math

import numpy as np
import pytest

from soilbag.analysis.metrics import loop_work, per_cycle, table


def test_loop_work_of_an_ellipse_is_pi_a_b():
    th = np.linspace(0, 2 * math.pi, 20001)
    eps = 0.1 + 0.02 * np.cos(th)
    sigma = 30e3 + 25e3 * np.sin(th)
    # clockwise in the (eps, sigma) plane? d eps = -0.02 sin, sigma ~ sin: integral = -pi a b
    assert loop_work(eps, sigma) == pytest.approx(-math.pi * 0.02 * 25e3, rel=1e-6)
    assert loop_work(eps[::-1], sigma[::-1]) == pytest.approx(math.pi * 0.02 * 25e3, rel=1e-6)


def test_linear_loading_and_unloading_with_plastic_strain():
    # cycle 1: load 2 kPa -> 60 kPa with E = 1 MPa from eps 0.002, unload with E = 3 MPa
    s_load = np.linspace(2e3, 60e3, 101)
    e_load = 0.002 + (s_load - 2e3) / 1e6
    s_unl = np.linspace(60e3, 2e3, 101)[1:]
    e_unl = e_load[-1] - (60e3 - s_unl) / 3e6
    pre_e, pre_s = np.array([0.0, 0.002]), np.array([0.0, 2e3])
    eps = np.r_[pre_e, e_load[1:], e_unl]
    sigma = np.r_[pre_s, s_load[1:], s_unl]
    cycle = np.r_[[0, 0], np.ones(len(s_load) - 1 + len(s_unl), int)]
    (m,) = per_cycle(eps, sigma, cycle)
    assert m.cycle == 1
    assert m.strain_start == pytest.approx(0.002)
    assert m.strain_peak == pytest.approx(0.002 + 0.058)
    assert m.secant_stiffness == pytest.approx(1e6)
    assert m.unloading_stiffness == pytest.approx(3e6)
    assert m.plastic_strain == pytest.approx(0.058 - 0.058 / 3)
    # work = area between the two lines (a triangle) plus the rectangle under 2 kPa
    triangle = 0.5 * 58e3 * (0.058 - 0.058 / 3)
    assert m.work == pytest.approx(triangle + 2e3 * m.plastic_strain, rel=1e-9)
    assert "| 1 |" in table([m], volume=0.04)


def test_the_peak_of_a_cycle_with_a_hold_is_the_end_of_the_hold():
    # load to 60 kPa (phase 2), hold there while the strain creeps 0.050 -> 0.060 and the
    # measured stress jitters around the target (phase 3; its largest value early in the hold),
    # unload (phase 4): the peak is the hold's last row, not the row of the largest stress
    s_load = np.linspace(2e3, 60e3, 51)
    e_load = 0.050 * (s_load - 2e3) / 58e3
    e_hold = np.linspace(0.050, 0.060, 21)[1:]
    s_hold = 60e3 + np.where(np.arange(20) == 3, 400.0, -50.0 * np.cos(np.arange(20)))
    s_unl = np.linspace(60e3, 2e3, 51)[1:]
    e_unl = 0.060 - (60e3 - s_unl) / 3e6
    eps = np.r_[0.0, e_load, e_hold, e_unl]
    sigma = np.r_[2e3, s_load, s_hold, s_unl]
    phase = np.r_[1, np.full(51, 2), np.full(20, 3), np.full(50, 4)]
    cycle = np.r_[0, np.ones(len(eps) - 1, int)]
    (held,) = per_cycle(eps, sigma, cycle, phase)
    assert held.strain_peak == pytest.approx(0.060)
    assert held.stress_peak == pytest.approx(s_hold[-1])
    # without the phases (or without a hold) the row of the largest stress, as before
    (plain,) = per_cycle(eps, sigma, cycle)
    assert plain.strain_peak == pytest.approx(e_hold[3])
    assert plain.stress_peak == pytest.approx(60.4e3)

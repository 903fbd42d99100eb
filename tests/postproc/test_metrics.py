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

"""The paper's formulas against hand-computed values and geometric identities."""
import math

import numpy as np
import pytest

from soilbag.model import formulas as f

R0, L0 = 0.05, 0.30           # the paper's bag: B = 0.4 m, H = 0.1 m
K_BAG = 5e5 / 180             # kbar_n Abar = 1e8 N/m^2 * 5e-3 m^2, 180 bonds in series


def test_eq8_eq9_paper_bag():
    assert f.perimeter0(R0, L0) == pytest.approx(2 * math.pi * 0.05 + 0.6)      # 0.9142 m
    assert f.perimeter0(R0, L0) == pytest.approx(0.914159, abs=1e-6)
    assert f.area0(R0, L0) == pytest.approx(math.pi * 0.0025 + 0.03)            # 0.037854 m^2


def test_eq14_hand_values():
    # eps = 0.1: (pi 0.01 0.05 + 2 0.1 0.3) / 0.9 = 0.0684120 m
    assert f.elongation(0.1, R0, L0) == pytest.approx((math.pi * 0.0005 + 0.06) / 0.9, rel=1e-15)
    assert f.elongation(0.1, R0, L0) == pytest.approx(0.068412, abs=1e-6)
    assert f.elongation(0.0, R0, L0) == 0.0


def test_eq15_tensions_quoted_in_physics_notes():
    # physics.md §4: about 190 N at eps = 0.1 and 770 N at eps = 0.3
    assert f.chain_stiffness(5e5, 180) == pytest.approx(2777.78, rel=1e-5)
    assert f.tension(0.1, R0, L0, K_BAG) == pytest.approx(190.0, abs=0.1)
    assert f.tension(0.3, R0, L0, K_BAG) == pytest.approx(770.4, abs=0.1)


@pytest.mark.parametrize("eps", [0.0, 0.05, 0.2, 0.45, 0.8])
def test_identities_eq10_eq13_give_eq14_and_keep_the_area(eps):
    l1 = f.straight_length(eps, R0, L0)
    assert f.perimeter1(eps, R0, l1) - f.perimeter0(R0, L0) == pytest.approx(f.elongation(eps, R0, L0), rel=1e-12,
                                                                             abs=1e-15)
    assert f.area1(eps, R0, l1) == pytest.approx(f.area0(R0, L0), rel=1e-12)      # S1 = S0 (Eq. 12)


def test_measured_area_equal_to_s0_reproduces_eq14_and_less_area_means_less_elongation():
    eps = np.linspace(0.01, 0.4, 9)
    s0 = f.area0(R0, L0)
    np.testing.assert_allclose(f.elongation_measured_area(eps, R0, L0, s0), f.elongation(eps, R0, L0), rtol=1e-12)
    assert np.all(f.elongation_measured_area(eps, R0, L0, 0.97 * s0) < f.elongation(eps, R0, L0))


def test_tension_is_nonlinear_in_strain():
    eps = np.array([0.05, 0.1, 0.2, 0.3])
    T = f.tension(eps, R0, L0, K_BAG)
    assert np.all(np.diff(T / eps) > 0)   # secant T/eps grows: convex, not linear


def test_strain_at_or_beyond_one_is_rejected():
    with pytest.raises(ValueError, match="singular"):
        f.elongation(1.0, R0, L0)


def test_eq4_hand_values():
    sxx, syy = f.soil_stress(sigma1=60e3, sigma3=0.0, T=500.0, B=0.45, H=0.08)
    assert sxx == pytest.approx(2 * 500 / 0.08)           # 12.5 kPa
    assert syy == pytest.approx(60e3 + 2 * 500 / 0.45)


def test_eq7_hand_value_and_eq6_consistency():
    phi = math.radians(25.0)
    T, B, H = 300.0, 0.42, 0.09
    cT = f.tension_cohesion(T, B, H, phi)
    assert cT == pytest.approx((T / H - T / B) / math.cos(phi) + (T / H + T / B) * math.tan(phi))
    # Eq. 5 for the wrapped soil (Eq. 4 stresses) is Eq. 6, i.e. Mohr-Coulomb for the
    # external stresses with cohesion c_s + c_T: at the strength both margins vanish
    c_s, s3 = 1000.0, 5e3
    s1 = f.strength(s3, c_s, cT, phi)
    sxx, syy = f.soil_stress(s1, s3, T, B, H)
    assert f.mohr_coulomb_margin(syy, sxx, c_s, phi) == pytest.approx(0.0, abs=1e-6 * s1)
    assert f.mohr_coulomb_margin(s1, s3, c_s + cT, phi) == pytest.approx(0.0, abs=1e-6 * s1)


def test_strength_uniaxial_and_kp():
    phi = math.radians(30.0)
    assert f.passive_coefficient(phi) == pytest.approx(3.0)
    assert f.strength(0.0, 10.0, 20.0, phi) == pytest.approx(2 * 30.0 * math.sqrt(3.0))


def test_eq16_is_eq7_of_eq15():
    phi = math.radians(20.0)
    for eps in (0.1, 0.25):
        B1, H1 = f.shape_dimensions(eps, R0, L0)
        expect = f.tension_cohesion(f.tension(eps, R0, L0, K_BAG), B1, H1, phi)
        assert f.tension_cohesion_strain(eps, R0, L0, K_BAG, B1, H1, phi) == pytest.approx(expect)


def test_shape_dimensions_start_at_b_h():
    B1, H1 = f.shape_dimensions(0.0, R0, L0)
    assert (B1, H1) == pytest.approx((0.4, 0.1))
    B1, H1 = f.shape_dimensions(0.2, R0, L0)
    assert H1 == pytest.approx(0.08) and B1 > 0.4


def test_eq7_strength_is_matsuokas_limit_formula():
    """With c_s = 0, sigma_1f = Kp sigma_3 + 2 c_T sqrt(Kp) (c_T from Eq. 7) is
    Matsuoka et al. (2003)'s sigma_1f = Kp sigma_3 + 2 T (Kp/H - 1/B), which
    follows from Eq. 4 and sigma_1s = Kp sigma_3s by hand (the identity the
    failure report's prediction (c) rests on; soilbag.analysis.failure)."""
    from soilbag.analysis.failure import matsuoka_limit
    rng = np.random.default_rng(7)
    for _ in range(50):
        phi = np.radians(rng.uniform(10, 45))
        T, B, H, s3 = rng.uniform(10, 5e4), rng.uniform(0.1, 1.0), rng.uniform(0.03, 0.3), rng.uniform(0, 1e5)
        kp = (1 + np.sin(phi)) / (1 - np.sin(phi))
        by_hand = kp * s3 + 2 * T * (kp / H - 1 / B)
        assert f.strength(s3, 0.0, f.tension_cohesion(T, B, H, phi), phi) == pytest.approx(by_hand, rel=1e-12)
        assert matsuoka_limit(s3, T, B, H, phi) == pytest.approx(by_hand, rel=1e-12)

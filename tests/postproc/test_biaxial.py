"""Post-processing of the biaxial test (soilbag.studies.biaxial): the Mohr-Coulomb fit on
synthetic Mohr circles of known phi and c, its uncertainty against a Monte-Carlo
scatter, peak and critical state on synthetic curves, readers on fixture files
cut from a real run, and the package's committed soil constants."""
import json
import math
from pathlib import Path

import numpy as np
import pytest

from soilbag.model import calibration
from soilbag.studies import biaxial
from soilbag.model.formulas import strength

DATA = Path(__file__).parent / "data" / "biaxial"
SIGMA3 = np.array([5e3, 15e3, 30e3, 60e3])


def circles(phi_deg, c, sigma3=SIGMA3):
    """(s, t) of failure circles tangent to tau = c + sigma tan(phi), their sigma1 from
    the strength formula sigma1f = Kp sigma3 + 2 c sqrt(Kp) (soilbag.model.formulas)."""
    s1 = strength(sigma3, c, 0.0, math.radians(phi_deg))
    return 0.5 * (s1 + sigma3), 0.5 * (s1 - sigma3)


@pytest.mark.parametrize("phi,c", [(23.0, 1500.0), (18.5, 0.0), (30.0, -400.0)])
def test_fit_recovers_phi_and_c_of_exact_circles(phi, c):
    s, t = circles(phi, c)
    fit = biaxial.mohr_coulomb_fit(s, t)
    print(f"phi {fit.phi_deg - phi:+.1e} deg, c {fit.c - c:+.1e} Pa, se {fit.phi_se_deg:.1e} deg {fit.c_se:.1e} Pa")
    assert fit.phi_deg == pytest.approx(phi, abs=1e-10)
    assert fit.c == pytest.approx(c, abs=1e-7)
    assert fit.phi_se_deg < 1e-9 and fit.c_se < 1e-6
    assert fit.r2 == pytest.approx(1.0, abs=1e-14)
    assert fit.n == 4
    # the envelope touches every circle: distance from the centre to the line = radius
    a = math.radians(fit.phi_deg)
    dist = (s * math.sin(a) + fit.c * math.cos(a))
    np.testing.assert_allclose(dist, t, rtol=1e-12)


def test_fit_uncertainty_matches_the_scatter_of_repeated_noisy_tests():
    """Standard errors from the residuals against the spread of phi and c over 4000
    synthetic studies with Gaussian noise on t (the RMS of the estimated error, whose
    square is unbiased, against the sample standard deviation)."""
    rng = np.random.default_rng(7)
    s, t = circles(22.0, 800.0)
    noise = 300.0
    phis, cs, se_phi, se_c = [], [], [], []
    for _ in range(4000):
        f = biaxial.mohr_coulomb_fit(s, t + rng.normal(0, noise, len(t)))
        phis.append(f.phi_deg), cs.append(f.c), se_phi.append(f.phi_se_deg), se_c.append(f.c_se)
    rms_phi, rms_c = math.sqrt(np.mean(np.square(se_phi))), math.sqrt(np.mean(np.square(se_c)))
    print(f"phi: scatter {np.std(phis):.4f} deg, estimated {rms_phi:.4f}; c: scatter {np.std(cs):.1f} Pa, "
          f"estimated {rms_c:.1f}")
    assert rms_phi == pytest.approx(np.std(phis), rel=0.06)
    assert rms_c == pytest.approx(np.std(cs), rel=0.06)
    assert np.mean(phis) == pytest.approx(22.0, abs=0.02)


def test_fit_refuses_too_few_or_degenerate_tests():
    s, t = circles(20.0, 0.0, SIGMA3[:2])
    with pytest.raises(ValueError, match="at least 3"):
        biaxial.mohr_coulomb_fit(s, t)
    with pytest.raises(ValueError, match="different mean stresses"):
        biaxial.mohr_coulomb_fit([1e4] * 3, [3e3] * 3)


def test_running_mean_against_a_loop():
    x = np.random.default_rng(1).normal(size=37)
    for n in (1, 5, 9):
        h = n // 2
        ref = [x[max(0, i - h):i + h + 1].mean() for i in range(len(x))]
        np.testing.assert_allclose(biaxial.running_mean(x, n), ref, rtol=1e-13)


def synthetic_test(noise=0.0, seed=0, n=601, eps_max=0.15):
    """A shear table: sigma3 = 20 kPa, deviator rising to a peak of 30 kPa at 3 %
    strain then softening to 20 kPa; eps_v contracting then dilating linearly."""
    eps = np.linspace(0, eps_max, n)
    dev = 20e3 + 10e3 * (eps / 0.03) * np.exp(1 - eps / 0.03) - 20e3 * np.exp(-eps / 0.005)
    dev += np.random.default_rng(seed).normal(0, noise, n)
    s3 = np.full(n, 20e3)
    eps_v = 0.002 - 0.1 * eps
    return {"eps_a[-]": eps, "eps_v[-]": eps_v, "sigma1[Pa]": s3 + dev, "sigma3[Pa]": s3,
            "s1_LW[Pa]": s3 + dev, "s3_LW[Pa]": s3, "sigma3_left[Pa]": s3 * 1.002, "sigma3_right[Pa]": s3 * 0.997}


def test_peak_of_a_smooth_and_of_a_noisy_curve():
    eps = np.linspace(0, 0.15, 601)
    dev = 20e3 + 10e3 * (eps / 0.03) * np.exp(1 - eps / 0.03) - 20e3 * np.exp(-eps / 0.005)
    k = int(np.argmax(dev))
    p = biaxial.peak(synthetic_test(), window=0.0)
    assert (p.eps_a, p.sigma1 - p.sigma3) == (eps[k], pytest.approx(dev[k], rel=1e-14))
    # noise of 1.5 kPa (the 800-disk sample's fluctuation): the smoothed peak stays within
    # 2 % of the true one, the raw maximum overshoots by several noise amplitudes
    raw, smooth = [], []
    for seed in range(20):
        table = synthetic_test(1500.0, seed)
        raw.append(biaxial.peak(table, window=0.0).t)
        smooth.append(biaxial.peak(table, window=0.005).t)
    true_t = 0.5 * dev.max()
    print(f"raw peak bias {np.mean(raw) / true_t - 1:+.3f}, smoothed {np.mean(smooth) / true_t - 1:+.3f}")
    assert abs(np.mean(smooth) / true_t - 1) < 0.02
    assert np.mean(raw) / true_t - 1 > 0.05


def test_critical_state_means_and_dilatancy():
    table = synthetic_test()
    cs, rate = biaxial.critical_state(table)
    m = table["eps_a[-]"] >= 0.1
    assert rate == pytest.approx(-0.1, rel=1e-10)
    assert cs.sigma1 == pytest.approx(table["sigma1[Pa]"][m].mean(), rel=1e-14)
    assert cs.sigma3 == 20e3
    assert cs.phi_mobilised == pytest.approx(math.degrees(math.asin(cs.t / cs.s)))
    assert biaxial.servo_error(table, 20e3) == pytest.approx(0.003, rel=1e-9)


def test_inertial_number_and_rate_are_inverse():
    i = biaxial.inertial_number(0.1, 0.0084, 2e4)
    assert i == pytest.approx(0.1 * 0.0084 * math.sqrt(2650 / 2e4))
    assert biaxial.rate_for(i, 0.0084, 2e4) == pytest.approx(0.1, rel=1e-14)


def test_readers_on_fixture_files():
    shear = biaxial.read_shear(DATA)
    assert list(shear)[:6] == ["t[s]", "step[-]", "eps_a[-]", "eps_v[-]", "sigma1[Pa]", "sigma3[Pa]"]
    assert len(shear["t[s]"]) == 5 and len(shear) == 22
    # the deck's sigma1 is the mean of the two plates
    np.testing.assert_allclose(shear["sigma1[Pa]"], 0.5 * (shear["sigma1_top[Pa]"] + shear["sigma1_floor[Pa]"]),
                               rtol=1e-12)
    np.testing.assert_allclose(shear["eps_a[-]"], 1 - shear["H[m]"] / shear["H[m]"][0] * (1 - shear["eps_a[-]"][0]),
                               atol=1e-12)
    state = biaxial.read_state(DATA)
    assert state["step[-]"] == 24000 and 0.1 < state["porosity0[-]"] < 0.3
    assert state["sxx_LW[Pa]"] == pytest.approx(state["sigma_left[Pa]"], rel=1e-4)
    prep = biaxial.read_prep(DATA)
    assert prep["phase[-]"].tolist() == [1, 1, 2, 2]


def test_committed_soil_strength_is_its_own_fit():
    """data/soil_strength.json: phi_s and c_s are the Mohr-Coulomb fit of the peak
    states it lists; load_strength returns them."""
    d = json.loads(calibration.PACKAGE_STRENGTH.read_text())
    s1 = np.array([p["sigma1_Pa"] for p in d["peak"]])
    s3 = np.array([p["sigma3_Pa"] for p in d["peak"]])
    fit = biaxial.mohr_coulomb_fit(0.5 * (s1 + s3), 0.5 * (s1 - s3))
    assert fit.phi_deg == pytest.approx(d["phi_deg"], abs=1e-9)
    assert fit.c == pytest.approx(d["c_Pa"], abs=1e-6)
    assert (fit.phi_se_deg, fit.c_se) == (pytest.approx(d["phi_se_deg"]), pytest.approx(d["c_se_Pa"]))
    assert len(d["confining_stresses_Pa"]) >= 3
    for key in ("command", "date", "machine", "seed", "disks"):
        assert key in d["provenance"]
    got = calibration.load_strength()
    assert (got.phi_deg, got.c) == (d["phi_deg"], d["c_Pa"])
    assert got.phi == pytest.approx(math.radians(d["phi_deg"]))
    text = calibration.provenance_text(d)
    assert d["provenance"]["command"] in text and "seed" in text

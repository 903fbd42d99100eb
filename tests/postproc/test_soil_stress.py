"""Eq. 4 against the whole wrapped soil and the central strips (soilbag.analysis.cyclic:
read_strips, soil_stresses_at_peaks, eq4_verdict; issue 13, item 5), on hand-made tables."""
from __future__ import annotations

import math

import numpy as np
import pytest

from soilbag.analysis import cyclic as an


def _run(tmp_path, whole=True):
    """Seven output rows of cycle 1 with the peak plate stress at row 3: plate 20 kPa,
    T 100 N/m, width 0.4 m, height 0.1 m, so Eq. 4 gives sxx = 2T/h = 2000 Pa and
    syy = plate + 2T/w = plate + 500 Pa; the measured columns vary by row."""
    n = 7
    k = np.arange(n, dtype=float)
    data = {"step[-]": 1000 + 100 * k, "t[s]": 0.01 * k, "cycle[-]": np.ones(n), "phase[-]": np.full(n, 2.0),
            "sigma_plate[Pa]": np.array([10e3, 15e3, 18e3, 20e3, 19e3, 16e3, 12e3]),
            "T_mean[N/m]": np.full(n, 100.0), "width[m]": np.full(n, 0.4), "height[m]": np.full(n, 0.1)}
    for d, base in (("L", 1000.0), ("M", 2000.0), ("R", 3000.0)):
        data[f"sxx_{d}[Pa]"] = base + 10 * k
        data[f"syy_{d}[Pa]"] = 10 * base + 10 * k
    if whole:
        data["sxx_S[Pa]"] = 1900.0 + 0 * k
        data["syy_S[Pa]"] = 20000.0 + 100 * k
    geo = an.Geometry(B=0.4, H=0.1, d_bag=0.005, n_bonds=180, pb_kn=1e9)
    return an.Run(tmp_path, data, geo, record={"variables": {"r_dom": "0.025"}})


def _write_strips(tmp_path, steps, widths=(0.05, 0.3)):
    cols = ["t[s]", "step[-]"]
    for j in range(1, len(widths) + 1):
        cols += [f"W{j}[m]", f"sxx_W{j}[Pa]", f"syy_W{j}[Pa]"]
    lines = ["# " + " ".join(cols)]
    for s in steps:
        row = [0.0, s]
        for j, w in enumerate(widths, start=1):
            row += [w, 100.0 * j + s / 1000, 1000.0 * j]
        lines.append(" ".join(repr(float(v)) for v in row))
    (tmp_path / "soil_strips.txt").write_text("\n".join(lines) + "\n")


def test_measures_at_the_peak_are_window_means_against_eq4(tmp_path):
    run = _run(tmp_path)
    # the strips' table misses step 1100 (row 1): that row is left out of their window mean
    _write_strips(tmp_path, [1000, 1200, 1300, 1400, 1500, 1600])
    strips = an.read_strips(tmp_path)
    assert list(strips["W1[m]"]) == [0.05] * 6
    (peak,) = an.soil_stresses_at_peaks(run)
    assert (peak.cycle, peak.sigma_plate) == (1, 20e3)
    # window rows 1..5: plate mean (15 + 18 + 20 + 19 + 16)/5 = 17.6 kPa
    assert peak.sxx_eq4 == pytest.approx(2000.0, rel=1e-14) and peak.syy_eq4 == pytest.approx(18100.0, rel=1e-14)
    assert [m.name for m in peak.measures] == ["domains", "middle", "strip1", "strip2", "soil"]
    # rows 1..5 (k = 1..5, mean k = 3): domains mean of 1000, 2000, 3000 + 30; middle 2030
    dom, mid, s1, s2, soil = peak.measures
    assert (dom.sxx, dom.syy) == pytest.approx((2030.0, 20030.0), rel=1e-14)
    assert (mid.sxx, mid.syy, mid.size) == pytest.approx((2030.0, 20030.0, 0.025), rel=1e-14)
    assert (soil.sxx, soil.syy) == pytest.approx((1900.0, 20300.0), rel=1e-14)
    assert math.isnan(soil.size)
    # strips: the missing row is left out, steps 1200..1500: 100 j + s/1000, mean 100 j + 1.35
    assert (s1.sxx, s1.syy) == pytest.approx((101.35, 1000.0), rel=1e-14)
    assert (s2.sxx, s2.syy) == pytest.approx((201.35, 2000.0), rel=1e-14)
    assert s1.size == 0.05 and s2.size == 0.3
    assert peak.diff(soil) == pytest.approx((1900 / 2000 - 1, 20300 / 18100 - 1), rel=1e-12)
    assert peak.diff(mid) == pytest.approx((2030 / 2000 - 1, 20030 / 18100 - 1), rel=1e-12)


def test_runs_without_the_whole_soil_or_strips_give_the_domains_only(tmp_path):
    (peak,) = an.soil_stresses_at_peaks(_run(tmp_path, whole=False))
    assert [m.name for m in peak.measures] == ["domains", "middle"]
    v = an.eq4_verdict([peak], 0.03, (0.2, 0.28))
    assert v.kind == "not measured"


def _peak(dom, mid, soil, strip):
    """Eq. 4 = (1000, 10000) Pa; each measure (sxx, syy)."""
    ms = [an.Measure("domains", "three domains", 0.025, *dom), an.Measure("middle", "middle", 0.025, *mid),
          an.Measure("strip1", "strip", 0.05, *mid), an.Measure("strip2", "strip", 0.3, *strip),
          an.Measure("soil", "whole soil", math.nan, *soil)]
    return an.SoilStressAtPeak(1, 9000.0, 1000.0, 10000.0, ms)


def test_verdict_sampling_physics_and_not_decided():
    noise = (0.2, 0.28)
    # whole soil within 3 % of Eq. 4 (2 % and 1 %), the widest strip between the middle domain and it
    sampling = _peak(dom=(1400, 7000), mid=(1500, 6500), soil=(1020, 9900), strip=(1100, 9500))
    v = an.eq4_verdict([sampling], 0.03, noise)
    assert v.kind == "sampling", v.sentence
    assert "differ from Eq. 4 by up to 40 %" in v.sentence and "beyond their round-off scatter" in v.sentence
    assert "within 2 %" in v.sentence
    # the whole soil 5 % off in syy: beyond 3 %
    physics = _peak(dom=(1400, 7000), mid=(1500, 6500), soil=(1020, 9500), strip=(1100, 9500))
    v = an.eq4_verdict([sampling, physics], 0.03, noise)
    assert v.kind == "physics" and "up to 5 %" in v.sentence
    # the widest strip farther from the whole soil than the middle domain in sxx
    diverging = _peak(dom=(1400, 7000), mid=(1100, 9000), soil=(1020, 9900), strip=(1300, 9800))
    assert an.eq4_verdict([diverging], 0.03, noise).kind == "not decided"
    # small domains within their scatter: said so
    quiet = _peak(dom=(1100, 9000), mid=(1050, 9500), soil=(1000, 10000), strip=(1010, 9900))
    v = an.eq4_verdict([quiet], 0.03, noise)
    assert v.kind == "sampling" and "within their round-off scatter" in v.sentence


def test_boundary_stress_of_a_row_between_two_bag_disks():
    """Soil disks (type 2, r = 0.01) at x = 0.0199, 0.0398 between bag disks (type 1,
    r = 0.005) at x = 0.005 - 0.0001 + ... : every overlap 1e-4, every force 100 N.  By hand:
    the contact points lie r_soil - delta/2 from the soil centres towards the bag disks, so
    sxx A = -(x_left (+100) + x_right (-100)) = 100 (x_right - x_left); the soil-soil contact
    and a bag-bag contact do not count."""
    d = 1e-4
    xs1, xs2 = 0.0, 0.02 - d                  # soil centres
    xb1, xb2 = xs1 - (0.015 - d), xs2 + (0.015 - d)   # bag centres (r 0.005)
    xb3 = xb2 + (0.01 - d)                    # another bag disk touching the right one
    atoms = {"x": np.array([xb1, xs1, xs2, xb2, xb3]), "y": np.zeros(5), "type": np.array([1, 2, 2, 1, 1]),
             "radius": np.array([0.005, 0.01, 0.01, 0.005, 0.005])}
    F = 100.0
    # atom 1 of each entry: (bag, soil) with the force on the bag; (soil, soil); (soil, bag) on the soil;
    # (bag, bag)
    contacts = {"c_cpl[1]": np.array([xb1, xs1, xs2, xb2]), "c_cpl[2]": np.zeros(4),
                "c_cpl[4]": np.array([xs1, xs2, xb2, xb3]), "c_cpl[5]": np.zeros(4),
                "c_cpl[7]": np.array([-F, -F, -F, -F]), "c_cpl[8]": np.zeros(4)}
    A = 0.003
    sxx, syy, n = an.boundary_stress(contacts, atoms, A)
    x_left, x_right = xs1 - (0.01 - d / 2), xs2 + (0.01 - d / 2)
    assert n == 2
    assert sxx == pytest.approx(F * (x_right - x_left) / A, rel=1e-12)
    assert syy == 0.0
    # the Love-Weber sum over the soil's half-branches gives the same (equilibrium)
    lw = F * (xs2 - xs1) + F * (0.01 - d / 2) * 2
    assert sxx == pytest.approx(lw / A, rel=1e-12)


def test_statics_of_the_soil_shape(tmp_path):
    """h = gap - 2 d_bag = 0.07 - 0.01 = 0.06 m, A = 0.03 m^2, T = 100 N/m, F = 8000 N/m:
    sxx = 200/0.06, syy = 8200 * 0.06 / 0.03 = 16400 Pa (constant rows: the window mean is the value)."""
    run = _run(tmp_path)
    n = len(run.stress)
    run.data.update({"gap[m]": np.full(n, 0.07), "A_S[m^2]": np.full(n, 0.03), "F_top[N/m]": np.full(n, 8000.0)})
    (c, sxx, syy), = an.soil_statics_at_peaks(run)
    assert c == 1
    assert sxx == pytest.approx(200 / 0.06, rel=1e-13) and syy == pytest.approx(16400.0, rel=1e-13)
    assert an.soil_statics_at_peaks(_run(tmp_path)) == []  # a run without A_S

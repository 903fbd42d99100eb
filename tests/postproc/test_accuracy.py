"""The accuracy study's analysis (soilbag.analysis.accuracy) on synthetic inputs with known answers."""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from soilbag.analysis import accuracy as acc


def test_relative_and_absolute_errors():
    assert acc.error("eps_peak_1", 0.102, 0.1) == pytest.approx(0.02)
    assert acc.error("T_peak_3", 90.0, 100.0) == pytest.approx(0.1)
    assert acc.error("W_2", -1.1, -1.0) == pytest.approx(0.1)       # relative to |ref|
    assert acc.error("dyy_1", -0.05, -0.08) == pytest.approx(0.03)   # already relative: points
    assert acc.kind_of("eps_res_12") == "eps_res"


def test_errors_count_missing_outputs_as_infinite():
    e = acc.errors({"eps_peak_1": 0.1}, {"eps_peak_1": 0.1, "eps_peak_2": 0.2})
    assert e["eps_peak_1"] == 0 and e["eps_peak_2"] == math.inf
    assert acc.max_error(e) == math.inf
    assert acc.by_kind({"W_1": 0.01, "W_2": 0.03, "dxx_1": 0.02}) == {"W": 0.03, "dxx": 0.02}


def test_outputs_from_the_analysis_tables():
    cycles = [SimpleNamespace(cycle=1, strain_peak=0.2, strain_residual=0.1, work=5e3),
              SimpleNamespace(cycle=2, strain_peak=0.21, strain_residual=0.11, work=2e3)]
    tensions = [SimpleNamespace(cycle=1, T_dem=300.0)]
    stresses = [SimpleNamespace(cycle=1, dyy=-0.04, dxx=0.1)]
    out = acc.outputs_from(cycles, tensions, stresses)
    assert out == {"eps_peak_1": 0.2, "eps_res_1": 0.1, "W_1": 5e3, "eps_peak_2": 0.21, "eps_res_2": 0.11,
                   "W_2": 2e3, "T_peak_1": 300.0, "dyy_1": -0.04, "dxx_1": 0.1}


def test_noise_floor_is_rms_difference_of_two_members():
    members = [{"T_peak_1": v, "dxx_1": d} for v, d in [(1.0, 0.01), (2.0, 0.03), (3.0, 0.02)]]
    nf = acc.noise_floor(members)
    # std (ddof 1) of 1, 2, 3 is 1; times sqrt(2), over the mean 2
    assert nf["T_peak_1"] == pytest.approx(math.sqrt(2) / 2)
    assert nf["dxx_1"] == pytest.approx(0.01 * math.sqrt(2))
    # large ensembles: the rms pairwise difference equals it
    rng = np.random.default_rng(3)
    big = [{"W_1": 100 + rng.normal(0, 2)} for _ in range(4000)]
    vals = np.array([m["W_1"] for m in big])
    pairs = vals[::2] - vals[1::2]
    assert acc.noise_floor(big)["W_1"] == pytest.approx(np.sqrt(np.mean(pairs ** 2)) / vals.mean(), rel=0.05)
    with pytest.raises(ValueError):
        acc.noise_floor(members[:1])


def test_pareto_front():
    pts = [(10, 0.05), (1, 0.5), (5, 0.05), (2, 0.3), (3, 0.4), (20, 0.01), (5, 0.2)]
    # (3, 0.4) is dominated by (2, 0.3); (10, 0.05) by (5, 0.05); (5, 0.2) by (5, 0.05)
    assert acc.pareto_front(pts) == [1, 3, 2, 5]


def test_inertial_number_and_strain_rate():
    assert acc.inertial_number(0.1, 0.01, 2500.0, 1e4) == pytest.approx(0.1 * 0.01 * 0.5)
    assert np.isnan(acc.inertial_number(0.1, 0.01, 2500.0, 0.0))
    t = np.linspace(0, 1, 11)
    gap = 0.1 - 0.01 * t
    assert np.allclose(acc.strain_rate(t, gap), 0.01 / gap)


def synthetic_energy(missing: float = 0.0):
    """Rows of energy.txt over a preload and two cycles, where the plate work goes
    into known parts, minus `missing` per cycle that no column books."""
    cycle = np.array([0, 0, 1, 1, 1, 2, 2, 2])
    n = len(cycle)
    rng = np.random.default_rng(0)
    cols = {k: np.cumsum(rng.uniform(0, 1, n)) for k in ("KE_t[J]", "KE_r[J]", "E_pair[J]", "E_wall[J]", "E_bond[J]",
                                                         "D_damp[J]", "D_visc[J]", "D_tang[J]")}
    parts = sum(cols.values())
    extra = np.array([0, 0, 0.5, 0.8, 1.0, 1.5, 1.8, 2.0]) * missing
    cols["W_plate[J]"] = parts + extra
    return cols, cycle


def test_energy_balance_closes_when_everything_is_booked():
    cols, cycle = synthetic_energy()
    bal = acc.energy_balance(cols, cycle)
    assert [b.cycle for b in bal] == [1, 2]
    for b in bal:
        assert b.imbalance == pytest.approx(0.0, abs=1e-12)
    # cycle 1 runs from the last preload row (index 1) to its last row (4)
    assert bal[0].work == pytest.approx(cols["W_plate[J]"][4] - cols["W_plate[J]"][1])
    assert bal[0].d_kinetic == pytest.approx(cols["KE_t[J]"][4] - cols["KE_t[J]"][1] + cols["KE_r[J]"][4]
                                             - cols["KE_r[J]"][1])


def test_energy_balance_reports_what_is_not_booked():
    cols, cycle = synthetic_energy(missing=0.25)
    bal = acc.energy_balance(cols, cycle)
    assert bal[0].imbalance == pytest.approx(0.25)
    assert bal[1].imbalance == pytest.approx(0.25)
    assert bal[1].relative_imbalance == pytest.approx(0.25 / bal[1].work)


def test_indicators():
    e = {"KE_t[J]": np.array([1.0, 2.0]), "KE_r[J]": np.array([1.0, 0.0]), "E_pair[J]": np.array([10.0, 0.0]),
         "E_wall[J]": np.array([5.0, 0.0]), "E_bond[J]": np.array([5.0, 0.0]),
         "F_unbal[N]": np.array([0.1, 1.0]), "Fn_mean[N]": np.array([10.0, 0.0])}
    assert acc.kinetic_over_strain(e)[0] == pytest.approx(0.1)
    assert np.isnan(acc.kinetic_over_strain(e)[1])
    assert acc.force_ratio(e)[0] == pytest.approx(0.01)
    assert np.isnan(acc.force_ratio(e)[1])

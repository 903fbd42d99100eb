"""The biaxial deck (decks/biaxial/in.biaxial) on a reduced sample (200 disks, 1 %
axial strain) at 1 and 2 ranks: the side-wall servo holds sigma3 during the
shear; the wall stresses equal the Love-Weber stress of the whole sample (wall
contacts counted) at rest and agree with it while it is sheared; the plates move
as prescribed and the walls stay on the disks' rims, so the strains from the
walls are the sample's; and the study's pipeline (soilbag.studies.biaxial) on three
confining stresses."""
from __future__ import annotations

import json

import numpy as np
import pytest

from soilbag.studies import biaxial
from soilbag.io import generator as geometry
from soilbag.io.runner import ROOT, engine_available, run_deck

DECK = ROOT / biaxial.DECK
LIBDIR = ROOT / "decks" / "lib"
SIGMA3, RATE = 20e3, 0.15
REDUCED = {"stages": 10, "stage_steps": 1000, "tol": 1e-4, "strain_max": 0.01, "every": 500}


def sample(folder, count=200, seed=3):
    folder.mkdir(parents=True, exist_ok=True)
    geometry.write_rectangle(geometry.SampleSpec(count=count), seed, folder / "biaxial.data")
    return {"data": folder / "biaxial.data", "growth": folder / "biaxial.growth",
            "wallfile": folder / "biaxial.walls", "libdir": LIBDIR}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("biaxial")
    files = sample(base / "sample")
    out = {}
    cases = [(1, "liggghts"), (2, "liggghts")] + ([("lammps", "lammps")] if engine_available("lammps") else [])
    for key, engine in cases:
        np_ = 1 if key == "lammps" else key
        folder = base / f"{engine}_np{np_}"
        res = run_deck(DECK, folder, np=np_, engine=engine,
                       variables={**files, **REDUCED, "out": folder, "sigma3": SIGMA3, "rate": RATE})
        assert not res.warnings(), res.warnings()
        print(f"{engine}, {np_} rank(s): {res.wall_time:.1f} s")
        out[key] = folder
    return out


@pytest.fixture(params=[1, 2, "lammps"], ids=["np1", "np2", "lammps-np1"])
def case(request, runs):
    """The run of one case: LIGGGHTS at 1 or 2 ranks, LAMMPS at 1 rank (the same deck)."""
    if request.param not in runs:
        pytest.skip("lammps driver not built")
    return runs[request.param]


def test_side_walls_hold_sigma3_during_the_shear(case):
    tab = biaxial.read_shear(case)
    err = biaxial.servo_error(tab, SIGMA3)
    mean = np.abs(tab["sigma3[Pa]"] / SIGMA3 - 1).mean()
    print(f"side-wall stress: largest deviation {err:.2e}, mean deviation of their average {mean:.2e} of sigma3")
    assert err < 0.01
    assert mean < 0.002


def test_wall_stresses_equal_the_love_weber_stress(case):
    """At rest (force ratio < 1e-4) the Love-Weber sum over the disk and wall contacts
    is the boundary stress; during the shear the two differ by the inertia and the
    damping forces of the moving disks (a few per cent at I ~ 2e-4), in the mean less."""
    state = biaxial.read_state(case)
    rest = max(abs(state["sxx_LW[Pa]"] / state["sigma_left[Pa]"] - 1),
               abs(state["syy_LW[Pa]"] / state["sigma_top[Pa]"] - 1))
    tab = biaxial.read_shear(case)
    dx = tab["sxx_LW[Pa]"] / tab["sigma3[Pa]"] - 1
    dy = tab["syy_LW[Pa]"] / tab["sigma1[Pa]"] - 1
    print(f"at rest: {rest:.1e}; shear: sxx {dx.mean():+.4f} mean, {np.abs(dx).max():.4f} max; "
          f"syy {dy.mean():+.4f} mean, {np.abs(dy).max():.4f} max")
    assert rest < 3e-4
    assert abs(dx.mean()) < 0.02 and abs(dy.mean()) < 0.02
    assert np.abs(dx).max() < 0.06 and np.abs(dy).max() < 0.06


def test_strains_from_the_walls_are_the_samples(case):
    """The top plate moves at rate x H0 (eps_a = rate t exactly); the disks' rims stay
    on the walls (overlap > 0: no gap; small: nothing escaped), so the strains from
    the disks' extents equal those from the walls to within the change of the largest
    overlap (stiff plates: 1e-5 m; soft side walls, kn_side: 2e-4 m)."""
    folder = case
    tab, state = biaxial.read_shear(folder), biaxial.read_state(folder)
    assert np.abs(tab["eps_a[-]"] - RATE * tab["t[s]"]).max() < 1e-10
    over_w, over_h = tab["W_disks[m]"] - tab["W[m]"], tab["H_disks[m]"] - tab["H[m]"]
    assert 0 < over_w.min() and over_w.max() < 2e-4
    assert 0 < over_h.min() and over_h.max() < 1e-5
    eps_a = 1 - tab["H_disks[m]"] / state["H_disks0[m]"]
    eps_v = 1 - tab["W_disks[m]"] * tab["H_disks[m]"] / (state["W_disks0[m]"] * state["H_disks0[m]"])
    ea, ev = np.abs(eps_a - tab["eps_a[-]"]).max(), np.abs(eps_v - tab["eps_v[-]"]).max()
    lateral = np.abs(tab["W[m]"] / state["W0[m]"] - 1).max()
    print(f"axial strain, disks - walls: {ea:.1e}; volumetric {ev:.1e} (lateral strain up to {lateral:.4f})")
    assert ea < 5e-5
    assert ev < 2e-3
    np.testing.assert_allclose(tab["eps_v[-]"], 1 - tab["W[m]"] * tab["H[m]"] / (state["W0[m]"] * state["H0[m]"]),
                               atol=1e-12)


def test_ranks_agree_until_round_off_grows(runs):
    """1 and 2 ranks give the same growth to round-off over the first 2000 steps;
    a dense packing then amplifies round-off (chaos), so later states differ as two
    samples do; each rank count meets the checks above on its own."""
    a, b = (biaxial.read_prep(runs[n]) for n in (1, 2))
    for key in ("E_kin[J]", "force_ratio[-]", "porosity[-]"):
        assert a[key][0] == pytest.approx(b[key][0], rel=1e-10), key
    pa, pb = (biaxial.read_state(runs[n])["porosity0[-]"] for n in (1, 2))
    print(f"consolidated porosity: 1 rank {pa:.4f}, 2 ranks {pb:.4f}")
    assert abs(pa - pb) < 0.01


def test_unconverged_consolidation_warns(tmp_path):
    files = sample(tmp_path / "sample", count=120)
    res = run_deck(DECK, tmp_path, np=2, variables={**files, **REDUCED, "out": tmp_path, "prep_max": 1, "stages": 4,
                                                     "stage_steps": 500, "tol": 1e-12, "strain_max": 0.0005})
    assert any("the consolidation did not converge in 1 blocks" in w for w in res.warnings()), res.output[-2000:]


def test_study_pipeline(tmp_path):
    """soilbag.studies.biaxial end to end on three confining stresses of a small sample:
    results, figure and strength file, the fit consistent with the peaks listed."""
    strength = tmp_path / "strength.json"
    code = biaxial.main(["--np", "1", "--out", str(tmp_path), "--sigma3", "20e3", "40e3", "60e3", "--count", "120",
                         "--strain", "0.01", "--inertial", "2e-3", "--strength-file", str(strength),
                         "--set", "every=200", "stages=10", "tol=1e-4"])
    assert code == 0
    d = json.loads(strength.read_text())
    results = json.loads((tmp_path / "results.json").read_text())
    assert (tmp_path / "biaxial.png").stat().st_size > 10_000
    assert d["confining_stresses_Pa"] == [20e3, 40e3, 60e3] and len(results["tests"]) == 3
    s1 = np.array([p["sigma1_Pa"] for p in d["peak"]])
    s3 = np.array([p["sigma3_Pa"] for p in d["peak"]])
    np.testing.assert_allclose(s3, [20e3, 40e3, 60e3], rtol=0.01)
    fit = biaxial.mohr_coulomb_fit(0.5 * (s1 + s3), 0.5 * (s1 - s3))
    assert fit.phi_deg == pytest.approx(d["phi_deg"], abs=1e-9)
    print(f"reduced study: phi {d['phi_deg']:.1f} +- {d['phi_se_deg']:.1f} deg, c {d['c_Pa']:.0f} Pa, "
          f"R^2 {d['r2']:.3f}, {d['provenance']['run_time_s']} s")
    assert 5 < d["phi_deg"] < 40
    assert d["provenance"]["disks"] == 120 and d["provenance"]["ranks"] == 1

    # restart points: as if the study had been killed during its last test (its restart point
    # not written, its table half-way), the same command keeps the first two tests and runs the
    # third again from its start: the same results to the last digit (1 rank: deterministic)
    state_file = tmp_path / "run_state.json"
    state = json.loads(state_file.read_text())
    assert sorted(state["tests"]) == ["sigma3_20kPa", "sigma3_40kPa", "sigma3_60kPa"] and state["finished"]
    del state["tests"]["sigma3_60kPa"], state["finished"]
    state_file.write_text(json.dumps(state))
    table = tmp_path / "sigma3_60kPa" / "biaxial.txt"
    whole = table.read_bytes()
    table.write_bytes(whole[:len(whole) // 2])
    kept = (tmp_path / "sigma3_20kPa" / "biaxial.txt").stat().st_mtime_ns
    code = biaxial.main(["--np", "1", "--out", str(tmp_path), "--sigma3", "20e3", "40e3", "60e3", "--count", "120",
                         "--strain", "0.01", "--inertial", "2e-3", "--strength-file", str(strength),
                         "--set", "every=200", "stages=10", "tol=1e-4"])
    assert code == 0
    assert (tmp_path / "sigma3_20kPa" / "biaxial.txt").stat().st_mtime_ns == kept
    assert table.read_bytes() == whole
    again = json.loads(strength.read_text())
    for key in ("phi_deg", "phi_se_deg", "c_Pa", "c_se_Pa", "peak", "critical_state"):
        assert again[key] == d[key], key
    # an interrupted study's folder refuses other options, naming what differs (before any work)
    state = json.loads(state_file.read_text())
    del state["finished"]
    state_file.write_text(json.dumps(state))
    with pytest.raises(SystemExit, match=r"holds an interrupted biaxial study started with other options \(count, "
                                         r"deck_variables, inertial, sigma3 differ\)"):
        biaxial.main(["--np", "1", "--out", str(tmp_path), "--sigma3", "20e3", "--count", "100", "--strain", "0.01"])

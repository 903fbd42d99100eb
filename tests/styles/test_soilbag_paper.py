"""The paper's decks (sample preparation, cyclic test) on a reduced soilbag, at 1
and 2 ranks, and the post-processing (readers, analysis, figures, report) on
that real run.

Independent answers: static equilibrium of the bag between the plates (top and
bottom plate forces equal at the holds), the chain's series-spring identity
(mean bond tension = kbar_n Abar dL / n, n counted in the data file),
containment (no soil disk outside its bag), the fabric and porosity from the
dumped contacts and radii, and the paper's formulas (Eq. 4 against Eq. 4
re-evaluated by hand from the outputs).  The geometry comes from the
generator's scene description only: the decks get no -var B/H/d_bag.  The same
decks and checks run in each engine that was built (LAMMPS is optional).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from soilbag.analysis import cyclic as an
from soilbag.analysis.prep import summarize
from soilbag.io.readers import read_table
from soilbag.io.runner import ROOT, engine_available, run_deck
from soilbag.presentation import figures
from soilbag.presentation.post import engine_name
from soilbag.presentation.report import write_report
from soilbag.studies.engines import REDUCED_TEST
from reduced_bag import prepare

TEST = dict(REDUCED_TEST)      # the reduced paper test (python3 -m soilbag engines runs it over samples)


# Each engine at 1 and 2 ranks (a run at 2 ranks is one more draw of the same chaotic system:
# the checks are the physics every draw must meet).
@pytest.fixture(scope="module", params=[("liggghts", 1), ("liggghts", 2), ("lammps", 1), ("lammps", 2)],
                ids=["liggghts-np1", "liggghts-np2", "lammps-np1", "lammps-np2"])
def paper_run(request, tmp_path_factory):
    engine, ranks = request.param
    if not engine_available(engine):
        pytest.skip(f"{engine} driver not built (CMake found no LAMMPS: apt-get install lammps liblammps-dev "
                    "libfmt-dev)")
    folder = tmp_path_factory.mktemp(f"paper_{engine}_np{ranks}")
    prepare(folder, ranks, engine)
    res = run_deck(ROOT / "decks/soilbag_cyclic/in.soilbag_cyclic", folder, np=ranks, timeout=900, engine=engine,
                   variables={"libdir": ROOT / "decks/lib", "out": folder, **TEST})
    assert "DONE load program finished" in res.output
    return folder, ranks, engine


def test_prepared_sample(paper_run):
    folder, _, _ = paper_run
    s = summarize(folder)
    assert s.force_ratio < 1e-4
    assert s.outside == 0 and s.leak_outside == 0 and s.leak_stretched == 0
    assert s.porosity == pytest.approx(0.18, abs=0.005)     # the generator's target, inner area of the stadium
    assert s.coordination > 2.0
    state = np.loadtxt(folder / "prep_state.txt")
    assert state[4] > 0                                        # the bonded bag carries the soil's pressure


def test_cyclic_run_equilibrium_and_chain_identity(paper_run):
    folder, _, _ = paper_run
    run = an.Run.load(folder)
    assert run.geometry.n_bonds == _bonds(folder)
    d = run.data
    # quasi-static: over the end of the preload and the hold at the peak the floor carries what the top
    # plate applies (the mean over the phase's last outputs: the bag still creeps and rings a little)
    for mask in (run.phase == 1, run.phase == 3):
        i = np.nonzero(mask)[0][-5:]
        assert len(i) == 5
        assert d["F_floor[N/m]"][i].mean() == pytest.approx(d["F_top[N/m]"][i].mean(), rel=0.03)
    # series chain: mean bond tension = kbar_n Abar (L - L0) / n while no bond is slack
    k_bond = 1e8 * 2 * 0.0025
    taut = d["slack[-]"] == 0
    assert taut.mean() > 0.5
    np.testing.assert_allclose(d["T_mean[N/m]"][taut], k_bond * d["dL[m]"][taut] / _bonds(folder),
                               rtol=1e-6, atol=1e-6)
    # the load program happened: strain at the peak, plastic strain after unloading
    (m,) = an.cycles(run)
    assert m.stress_peak == pytest.approx(6000 / 0.2, rel=0.02)
    assert m.strain_peak > m.strain_start + 0.01
    assert m.strain_residual > m.strain_start


def test_eq4_and_tension_outputs_match_a_hand_evaluation(paper_run):
    folder, _, _ = paper_run
    run = an.Run.load(folder)
    d = read_table(folder / "cyclic.txt", one_row_per_step=True)
    sxx, syy = an.eq4_stress(run)
    i = int(np.argmax(d["sigma_plate[Pa]"]))
    assert syy[i] == pytest.approx(d["sigma_plate[Pa]"][i] + 2 * d["T_mean[N/m]"][i] / d["width[m]"][i])
    assert sxx[i] == pytest.approx(2 * d["T_mean[N/m]"][i] / d["height[m]"][i])
    tc = an.tension_at_peaks(run)[0]
    r0, l0 = 0.03, 0.14
    e = tc.strain
    k = 1e8 * 0.005 / _bonds(folder)                     # kbar_n Abar / n, Abar = d_bag x 1 m
    assert tc.T_eq15 == pytest.approx(k * (np.pi * e * e * r0 + 2 * e * l0) / (1 - e))


def test_snapshots_figures_and_report(paper_run, tmp_path):
    folder, ranks, engine = paper_run
    run = an.Run.load(folder)
    assert sorted(run.snapshots) == [0, 1, 2, 3]
    contacts, atoms, bonds = run.snapshot(2)
    assert len(bonds["f_bag[10]"]) == run.geometry.n_bonds
    assert an.strong_chain_orientation(contacts)["contacts"] > 50
    figs = {"fig5": figures.force_chains(run, tmp_path / "f5.png"),
            "fig6": figures.displacement_vectors(run, tmp_path / "f6.png"),
            "fig7": figures.tension_strain(run, tmp_path / "f7.png"),
            "fig8": figures.soil_stresses(run, tmp_path / "f8.png"),
            "fig9": figures.hysteresis([("smooth", run)], tmp_path / "f9.png"),
            "area": figures.area_strain(run, tmp_path / "a.png")}
    for p in figs.values():
        assert p.stat().st_size > 10000                      # a real picture, not an empty canvas

    report = write_report(tmp_path / "report.md", {"smooth": run}, figs,
                          {"phi_deg": 24.0, "c_Pa": 0.0, "provenance": "test value"}, prep=summarize(folder),
                          prep_info={"seed": 3})
    text = report.read_text()
    for heading in ("## The paper's findings, tested", "## Tension at the load peaks", "## Per-cycle metrics"):
        assert heading in text
    assert "reproduced" in text
    # the run record names the engine, and the reports name it from there
    assert json.loads((folder / "run_soilbag_cyclic.json").read_text())["engine"] == engine
    assert engine_name(engine).split()[0] == {"liggghts": "LIGGGHTS", "lammps": "LAMMPS"}[engine]


def test_the_paper_deck_with_segment_contacts(paper_run, tmp_path):
    """The same prepared sample tested again with segments 1 (the leak-proof bag,
    fix bag/chain keyword 'segments'), in each engine at 1 and 2 ranks: the run
    holds the same quasi-static balance at the holds and carries the program's
    peak, and no soil leaves the bag.  (That the contacts act is shown by the
    scenes of test_bag_chain_segments.py and its example deck, in both engines.)"""
    folder, ranks, engine = paper_run
    run_deck(ROOT / "decks/soilbag_cyclic/in.soilbag_cyclic", tmp_path, np=ranks, timeout=900, engine=engine,
             variables={"libdir": ROOT / "decks/lib", "out": tmp_path, "scenedir": folder, **TEST, "segments": 1})
    run = an.Run.load(tmp_path)
    d = run.data
    for mask in (run.phase == 1, run.phase == 3):
        i = np.nonzero(mask)[0][-5:]
        assert d["F_floor[N/m]"][i].mean() == pytest.approx(d["F_top[N/m]"][i].mean(), rel=0.03)
    (m,) = an.cycles(run)
    assert m.stress_peak == pytest.approx(6000 / 0.2, rel=0.02)
    assert m.strain_peak > m.strain_start + 0.01
    assert d["outside[-]"].max() == 0
    (m0,) = an.cycles(an.Run.load(folder))
    print(f"{engine} np{ranks}: strain at the peak {m.strain_peak:.4f} with segments, {m0.strain_peak:.4f} without")


def _bonds(folder: Path) -> int:
    """Bonds of the closed chain: the bag particles (type 1) in the data file."""
    lines = (folder / "bag.data").read_text().split("Atoms")[1].strip().splitlines()
    return sum(1 for l in lines if l.split()[1] == "1")

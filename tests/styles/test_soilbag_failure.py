"""The failure deck (decks/soilbag_failure) on a reduced soilbag, at 1 and 2 ranks
(and in LAMMPS at 1 rank when it was built):
the bag is compressed until its fabric tears, the run finishes, the tear is
recorded, and the peak is reported (issue 18).

Independent answers: a bond breaks when sigma = F_n/A + |M| R/I reaches
sigma_c = T_f/d, so no bond can carry more than T_f before the first break
(bending only lowers the force at which it goes); the leak file's break records
and the bag fix's broken count are two outputs of one event stream and must
agree; the plates carry the same force while the bag is quasi-static (Newton's
third law through the sample); and the report's three predictions against the
formulas evaluated here by hand from the run's table.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from soilbag.analysis.failure import FailureRun, matsuoka_limit
from soilbag.io.readers import read_table
from soilbag.io.runner import ROOT, engine_available, run_deck
from soilbag.model import formulas as f
from reduced_bag import prepare

T_F = 1000.0


# LAMMPS at 1 rank (its sample prepared in LAMMPS: restart files are the engine's own)
@pytest.fixture(scope="module", params=[("liggghts", 1), ("liggghts", 2), ("lammps", 1)],
                ids=["liggghts-np1", "liggghts-np2", "lammps-np1"])
def failure_run(request, tmp_path_factory):
    engine, ranks = request.param
    if not engine_available(engine):
        pytest.skip(f"{engine} driver not built (CMake found no LAMMPS: apt-get install lammps liblammps-dev "
                    "libfmt-dev)")
    folder = tmp_path_factory.mktemp(f"failure_{engine}_np{ranks}")
    prepare(folder, ranks, engine)
    res = run_deck(ROOT / "decks/soilbag_failure/in.soilbag_failure", folder, np=ranks, timeout=900, engine=engine,
                   variables={"libdir": ROOT / "decks/lib", "out": folder, "T_f": T_F, "erate": 0.5})
    return folder, res


def test_the_bag_tears_and_the_run_finishes(failure_run):
    folder, res = failure_run
    assert "DONE failure test" in res.output
    state = {k.split("[")[0]: float(v[-1]) for k, v in read_table(folder / "failure_state.txt").items()}
    table = read_table(folder / "failure.txt")
    events = read_table(folder / "leaks.txt")
    breaks = events["kind[-]"] == 3
    print(f"{folder.name}: torn at strain {state['strain_at_break']:.3f}, {int(breaks.sum())} bond(s) broken, "
          f"{int(table['outside[-]'][-1])} disk(s) outside, end strain {state['strain_end']:.3f}, stop "
          f"{int(state['stop'])}")
    assert state["torn"] == 1 and state["stop"] == 2            # torn, then post_strain more of compression
    assert breaks.sum() >= 1
    # one event stream, two outputs: the break records and the fix's count
    assert breaks.sum() == table["broken[-]"][-1]
    assert len(set(events["id[-]"][breaks].astype(int))) == breaks.sum()
    assert state["strain_end"] >= state["strain_at_break"] + 0.05 - 0.01
    assert state["sigma_c"] == pytest.approx(T_F / 0.005)         # T_f / d_bag, the doc's cross-section rule


def test_no_bond_carries_more_than_the_fabric_strength(failure_run):
    folder, _ = failure_run
    run = FailureRun.load(folder)
    fb = run.first_break
    before = run.data["step[-]"] < fb["step"]
    t_max = run.data["T_max[N/m]"][before].max()
    print(f"largest bond tension before the first break {t_max:.1f} N/m (T_f = {T_F:g}); at the output before it "
          f"{fb['T_max']:.1f} N/m")
    assert t_max <= T_F
    assert t_max > 0.5 * T_F           # the tension, not bending alone, tears the fabric
    assert fb["limit"] >= 1.0          # it broke in tension (no shear strength given)


def test_plates_balance_before_the_tear(failure_run):
    folder, _ = failure_run
    run = FailureRun.load(folder)
    d = run.data
    m = (d["step[-]"] < run.first_break["step"]) & (run.strain > 0.02)
    top, floor = d["F_top[N/m]"][m].mean(), d["F_floor[N/m]"][m].mean()
    print(f"mean plate forces before the tear: top {top:.1f}, floor {floor:.1f} N/m ({top / floor - 1:+.2%})")
    # (local damping opposes the soil's downward motion: the top plate carries ~2 % more at this rate)
    assert top == pytest.approx(floor, rel=0.05)


def test_post_reports_the_peak_and_the_formula(failure_run):
    folder, _ = failure_run
    out = subprocess.run([sys.executable, "-m", "soilbag", "post", str(folder)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    summary = json.loads((folder / "failure_summary.json").read_text())
    report = (folder / "report.md").read_text()
    for name in ("failure_stress_strain.png", "failure_torn_bag.png"):
        assert (folder / name).stat().st_size > 10_000
    run = FailureRun.load(folder)
    sigma = 0.5 * (run.data["F_top[N/m]"] + run.data["F_floor[N/m]"]) / 0.2
    assert summary["peak_sigma_raw[Pa]"] == pytest.approx(sigma.max())
    assert summary["peak_sigma[Pa]"] <= sigma.max()
    assert "peak plate stress" in report and "first break" in report
    # the stress after the tear has fallen below the peak: the bag lost its strength
    assert sigma[-3:].mean() < summary["peak_sigma[Pa]"]
    # the predictions, by hand from the table at the peak row
    pred = summary["predicted"]
    k = int(np.argmin(np.abs(run.strain - summary["strain_at_peak[-]"])))
    soil = json.loads((ROOT / "postproc/soilbag/data/soil_strength.json").read_text())
    phi, c_s = math.radians(soil["phi_deg"]), soil["c_Pa"]
    kp = (1 + math.sin(phi)) / (1 - math.sin(phi))
    cohesion = 2 * c_s * math.sqrt(kp)                     # the soil's own part of sigma_1f
    B1, H1 = run.data["width[m]"][k], run.data["height[m]"][k]
    assert pred["limit"] == pytest.approx(matsuoka_limit(0.0, T_F, B1, H1, phi) + cohesion, rel=1e-9)
    T = run.data["T_mean[N/m]"][k]
    assert pred["eq7"] == pytest.approx(2 * T * (kp / H1 - 1 / B1) + cohesion, rel=1e-9)
    # Eq. 16: the tension the constant-area bag would carry at that strain (Eq. 14-15 by hand)
    r0, l0, eps = 0.03, 0.14, summary["strain_at_peak[-]"]
    dL = (math.pi * eps ** 2 * r0 + 2 * eps * l0) / (1 - eps)
    n_bonds = json.loads((folder / "scene.json").read_text())["n_bag"]   # a closed chain: as many bonds
    k_bag = 1e8 * 0.005 / n_bonds                                          # kn A / n, A = d_bag x 1 m
    Bs, Hs = f.shape_dimensions(eps, r0, l0)
    assert pred["eq16"] == pytest.approx(2 * k_bag * dL * (kp / Hs - 1 / Bs) + cohesion, rel=1e-9)

"""A stack of two bags (soilbag.io.generator --bags 2) through the paper's decks:
sample preparation and one load cycle, at 2 ranks.

Independent answers: every soil disk stays inside one of the two bag polygons
(containment), the porosity the generator targets over both bags, static
equilibrium of the stack at the peak hold (top and bottom plate forces), the two
bags in series carry the same load, so their mean bond tensions are alike, and the
plates touch the outer bag particles (gap - d_bag = extent of the bag centres,
up to the plate overlaps F / k_n).
"""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from soilbag.analysis.prep import summarize
from soilbag.io.readers import read_dump, read_table
from soilbag.io.runner import ROOT, run_deck
from soilbag.io.scene import load as load_scene

D_BAG, H = 0.005, 0.06
GEN = ["--B", "0.2", "--H", str(H), "--count", "100", "--seed", "3", "--bags", "2"]
PREP = {"stages_rigid": 3, "stages": 3, "stage_steps": 2000, "tol": 1e-4}
TEST = {"preload": 400, "fmin": 400, "fmax": 6000, "cycles": 1, "rate": 2e4, "hold_peak": 0.05, "every": 1000,
        "r_dom": 0.012, "x_side": 0.05}
KN_BW = 9.9e6


@pytest.fixture(scope="module")
def stack(tmp_path_factory):
    folder = tmp_path_factory.mktemp("stack")
    subprocess.run([sys.executable, "-m", "soilbag", "generate", "--out", str(folder / "bag.data"), *GEN],
                   check=True, capture_output=True)
    scene = load_scene(folder)
    assert scene.nbags == 2 and scene.chains == [(1, 92), (93, 184)] and scene.pitch == pytest.approx(H + D_BAG)
    run_deck(ROOT / "decks/sample_prep/in.sample_prep", folder, np=2, timeout=600,
             variables={"libdir": ROOT / "decks/lib", "out": folder, **PREP})
    res = run_deck(ROOT / "decks/soilbag_cyclic/in.soilbag_cyclic", folder, np=2, timeout=600,
                   variables={"libdir": ROOT / "decks/lib", "out": folder, **TEST})
    assert "DONE load program finished" in res.output
    return folder


def test_prepared_stack_keeps_its_soil_in_two_bags(stack):
    s = summarize(stack)
    assert s.n_bag == 184 and s.n_soil == 200
    assert s.outside == 0
    assert s.porosity == pytest.approx(0.18, abs=0.005)
    assert s.force_ratio < 1e-4


def test_stack_equilibrium_and_plate_contact_at_the_peak(stack):
    d = read_table(stack / "cyclic.txt")
    hold = d["phase[-]"] == 3
    top, floor = d["F_top[N/m]"][hold][-3:], d["F_floor[N/m]"][hold][-3:]
    assert np.all(np.abs(top / d["target[N/m]"][hold][-3:] - 1) < 0.03)
    assert np.all(np.abs(floor / top - 1) < 0.1)
    # the plates rest on the outer bag particles: gap - d_bag = extent of the centres + overlaps
    gap, height = d["gap[m]"][hold][-1], d["height[m]"][hold][-1]
    overlaps = 2 * top[-1] / KN_BW
    assert abs((gap - D_BAG) - height) < overlaps + 1e-4
    # the strain of a stack: of both bags' centrelines together
    eps = 1 - (d["gap[m]"] - 2 * D_BAG) / (2 * H)
    assert np.allclose(d["strain[-]"], eps, atol=1e-12)


def test_bags_in_series_carry_the_same_tension(stack):
    snaps = read_table(stack / "snapshots.txt")
    peak = int(np.argmax(snaps["target[N/m]"]))
    bonds = read_dump(stack / f"snap_{peak}_bonds.dump")[-1]
    chain, tension = bonds["f_bag[2]"], bonds["f_bag[10]"]
    t1, t2 = tension[chain == 1].mean(), tension[chain == 2].mean()
    print(f"mean bond tension at the peak: bag 1 {t1:.1f} N, bag 2 {t2:.1f} N")
    assert t1 > 100 and t2 > 100
    # the same load, but each bag's 100 disks are their own packing, so the bags flatten
    # differently: 5 % and 19 % apart in two preparations (the tension is not the load)
    assert abs(t1 / t2 - 1) < 0.3

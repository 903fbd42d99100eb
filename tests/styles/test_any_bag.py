"""Any bag, end to end: the main job (`python3 -m soilbag run`) on a bag that is
not the paper's (B = 0.24 m, H = 0.09 m, 100 soil disks, one fast cycle) at 2
ranks, then `soilbag post`, a forced leak (the same test on the same sample with
bonds so soft that the soil's pressure opens them) and `soilbag compare`.

Independent answers: the closed forms of this bag's geometry (r0 = H/2,
l0 = B - H, Eq. 8-9; Eq. 13-15 with these r0, l0 and the bond count read from
the data file), the plate stress on this B (sigma_max B as the deck's load, the
plate force over B as the stress), the domain positions H/4 and (B - H)/2, the
porosity the generator targets in this bag's inner area.  Each fails if the
paper's bag (B 0.40, H 0.10, 180 bonds) stands in anywhere.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from soilbag.io.readers import read_table
from soilbag.io.runner import ROOT, run_deck

B, H, D_BAG, COUNT = 0.24, 0.09, 0.005, 100
R0, L0 = H / 2, B - H
SIGMA_MAX = 30000.0
PREP = {"stages_rigid": 3, "stages": 3, "stage_steps": 2000, "tol": 1e-3, "relax_max": 150}
# one fast cycle (about 6 blocks of 10000 steps); the forced leak runs all max_blocks (its plate never reaches the
# preload: the soft bag gives way), its first soil disk out after about 7 blocks at 2 ranks
# continuous loading: this test follows the geometry through every step in a few blocks (max_blocks);
# the deck's default equilibrium holds would need several times the steps, and the default program
# is run by test_soilbag_paper in both engines
TEST = {"sigma_max": SIGMA_MAX, "hold_peak": 0.05, "every": 1000, "max_blocks": 11, "vmax": 0.5, "eq_ratio": 0,
        "eq_stages": 1}
LEAK_PB_KN = 3e5         # 1/330 of the paper's bonds: the plate squeezes soil through the opened gaps


def soilbag(*args, check=True):
    res = subprocess.run([sys.executable, "-m", "soilbag", *map(str, args)], capture_output=True, text=True,
                         cwd=ROOT)
    if check:
        assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    return res


@pytest.fixture(scope="module")
def job(tmp_path_factory):
    out = tmp_path_factory.mktemp("any_bag")
    args = ["run", "--np", 2, "--out", out, "--B", B, "--H", H, "--count", COUNT, "--seed", 3, "--tries", 1,
            "--cycles", 1, "--rate", 1.2e5, "--no-friction"]
    for k, v in {**PREP, **TEST}.items():
        args += ["--var", k, v]
    soilbag(*args)
    return out


@pytest.fixture(scope="module")
def leak(job):
    """The smooth case again, with only pb_kn changed (soft bonds): soil leaves the bag."""
    smooth = json.loads((job / "cyclic_smooth" / "run_soilbag_cyclic.json").read_text())["given"]
    folder = job.parent / (job.name + "_leak")
    given = {k: v for k, v in smooth.items() if k != "out"} | {"out": folder, "pb_kn": LEAK_PB_KN}
    soilbag("deck", ROOT / "decks/soilbag_cyclic/in.soilbag_cyclic", "-np", 2, "--in", folder,
            *[f"{k}={v}" for k, v in given.items()])
    return folder


def _bonds_in_data_file(folder) -> int:
    lines = (folder / "bag.data").read_text().split("Atoms")[1].strip().splitlines()
    return sum(1 for l in lines if l.split()[1] == "1")


def test_the_report_and_summary_have_this_bags_geometry(job):
    s = json.loads((job / "summary.json").read_text())
    prep = job / "prep_seed3"
    sc = s["scene"]
    assert (sc["B[m]"], sc["H[m]"], sc["r0[m]"], sc["l0[m]"]) == pytest.approx((B, H, R0, L0))
    assert sc["perimeter_L0[m]"] == pytest.approx(2 * math.pi * R0 + 2 * L0)                    # Eq. 8
    assert sc["area_S0[m^2]"] == pytest.approx(math.pi * R0 ** 2 + 2 * R0 * L0)                 # Eq. 9
    n = _bonds_in_data_file(prep)
    assert sc["n_bonds[-]"] == n and n != 180
    run = s["runs"]["smooth"]
    k = 1e8 * D_BAG / n                                # kbar_n Abar / n, Abar = d_bag x 1 m (Eq. 15)
    assert run["k_bag[N/m]"] == pytest.approx(k)
    (t,) = run["tension_at_peaks"]
    e = t["strain[-]"]
    assert t["T_eq15_constant_area[N/m]"] == pytest.approx(k * (math.pi * e * e * R0 + 2 * e * L0) / (1 - e))
    # the load on this B and the plate stress over this B
    assert run["peak_target[N/m]"] == pytest.approx(SIGMA_MAX * B)
    (c,) = run["cycles"]
    assert c["stress_peak[Pa]"] == pytest.approx(SIGMA_MAX, rel=0.05)       # the servo near its target
    d = read_table(job / "cyclic_smooth" / "cyclic.txt")
    np.testing.assert_allclose(d["sigma_plate[Pa]"], d["F_top[N/m]"] / B, rtol=1e-9)
    np.testing.assert_allclose(d["strain[-]"], 1 - (d["gap[m]"] - D_BAG) / H, atol=1e-12)
    assert d["t[s]"][0] < 0.01                      # the test's clock starts with the test
    # the measurement domains and the porosity of this bag's inner area (stadium inset by d_bag / 2)
    v = run["variables"]
    assert (float(v["r_dom"]), float(v["x_side"])) == pytest.approx((H / 4, (B - H) / 2))
    assert s["preparation"]["porosity[-]"] == pytest.approx(0.18, abs=0.005)
    # the report's model section says this bag and no other
    text = (job / "report.md").read_text()
    model = text.split("## The model")[1].split("\n## ")[0]
    assert f"B = {B:g} m, H = {H:g} m (r0 = {R0:g} m, l0 = {L0:g} m" in model
    assert f"{n} disks of 5 mm" in model and f"k = kbar_n Abar / n = {k:.1f} N/m" in model
    assert "0.4 m" not in model and "180" not in model and "60 kPa" not in model
    assert f"{SIGMA_MAX / 1e3:.3g} kPa on B" in model
    # no leak in the paper's settings for this bag: the report says so, with the largest bond strain
    assert text.split("## The model")[0].count("No soil left the bag") == 1


def test_post_rewrites_the_main_jobs_outputs(job):
    before = json.loads((job / "summary.json").read_text())["runs"]["smooth"]["cycles"]
    res = soilbag("post", job)
    assert "report:" in res.stdout and "summary:" in res.stdout
    assert json.loads((job / "summary.json").read_text())["runs"]["smooth"]["cycles"] == before
    for fig in ("fig5_force_chains", "fig7_tension_strain", "fig9_12_hysteresis"):
        assert (job / f"{fig}.png").stat().st_size > 10000


def test_a_forced_leak_is_in_the_table_the_event_file_and_the_report_banner(leak):
    d = read_table(leak / "cyclic.txt")
    events = read_table(leak / "leaks.txt")
    particles = events["kind[-]"] == 1
    assert particles.any() and d["outside[-]"].max() >= 1
    # the first particle event is at a leak check (an output step) whose row counts it
    first = int(events["step[-]"][particles][0])
    row = int(np.nonzero(d["step[-]"] == first)[0][0])
    assert d["outside[-]"][row] >= 1 and np.all(d["outside[-]"][:row] == 0)
    assert d["strain_max[-]"].max() > 0.5
    soilbag("post", leak)
    text = (leak / "report.md").read_text()
    banner = text.split("## The model")[0]
    atom = int(events["id[-]"][particles][0])
    assert f"**Soil left the bag in `{leak.name}`.**" in banner and f"atom {atom} at t = " in banner
    s = json.loads((leak / "summary.json").read_text())["runs"][leak.name]["leaks"]
    assert s["outside_max[-]"] == int(d["outside[-]"].max())
    assert [e["id[-]"] for e in s["events"]] == [int(i) for i in events["id[-]"]]


def test_compare_names_the_one_variable_that_differs(job, leak, tmp_path):
    soilbag("compare", job / "cyclic_smooth", leak, "--label", "paper_bonds", "--label", "soft_bonds",
            "--out", tmp_path)
    c = json.loads((tmp_path / "compare.json").read_text())
    assert c["variable_differences"] == {"pb_kn": ["1.0e8", str(LEAK_PB_KN)]}
    assert c["scene_differences"] == {}
    text = (tmp_path / "compare.md").read_text()
    assert f"| pb_kn | 1.0e8 | {LEAK_PB_KN} |" in text
    assert "| `paper_bonds` | `soft_bonds` | `soft_bonds` - `paper_bonds` |" in text
    for name in ("compare_loops", "compare_tension", "compare_eq15"):
        assert (tmp_path / f"{name}.png").stat().st_size > 10000


DECKS = {"sample_prep": ROOT / "decks/sample_prep/in.sample_prep",
         "soilbag_cyclic": ROOT / "decks/soilbag_cyclic/in.soilbag_cyclic",
         "threshold": ROOT / "decks/extreme/in.threshold"}
CONTRADICTIONS = [("sample_prep", "B", 0.3, 1, f"the bag width B is {B:g} m, but the command line gives -var B 0.3"),
                  ("soilbag_cyclic", "B", 0.4, 1, f"the bag width B is {B:g} m, but the command line gives -var B 0.4"),
                  ("soilbag_cyclic", "B", 0.4, 2, f"the bag width B is {B:g} m, but the command line gives -var B 0.4"),
                  ("threshold", "B", 0.4, 1, f"the bag width B is {B:g} m, but the command line gives -var B 0.4"),
                  ("soilbag_cyclic", "H", 0.1, 1, f"the bag height H is {H:g} m, but the command line gives -var H 0.1"),
                  ("sample_prep", "nbags", 2, 1, "the number of stacked bags nbags is 1, but the command line gives "
                                                 "-var nbags 2")]


@pytest.mark.parametrize("deck,name,value,ranks,message", CONTRADICTIONS,
                         ids=[f"{c[0]}-{c[1]}-np{c[3]}" for c in CONTRADICTIONS])
def test_a_contradicting_var_stops_the_deck(job, tmp_path, deck, name, value, ranks, message):
    """The deck prints the message and quits (exit status 1 in LIGGGHTS 3.8, on every rank: no hang)."""
    prep = job / "prep_seed3"
    res = run_deck(DECKS[deck], tmp_path, np=ranks, check=False, record=False, timeout=120,
                   variables={"libdir": ROOT / "decks/lib", "out": tmp_path, "scenedir": prep, name: value})
    assert res.returncode != 0
    errors = res.errors()
    assert errors and errors[0] == (f"ERROR: scene {prep}/scene.json: {message}; the geometry comes from the scene "
                                    "(generate another sample to change it)"), res.output[-2000:]


def test_post_refuses_a_folder_without_a_scene(job, tmp_path):
    (tmp_path / "cyclic.txt").write_text((job / "cyclic_smooth" / "cyclic.txt").read_text())
    res = soilbag("post", tmp_path, check=False)
    assert res.returncode == 2
    assert "no scene description (scene.json)" in res.stderr and "never assumes the paper's bag" in res.stderr
    assert f"python3 -m soilbag generate --out {tmp_path}/bag.data" in res.stderr

"""A small structure of soilbags (issue 15): two small bags prepared (decks/sample_prep),
placed five times as a wall of two courses in running bond (python3 -m soilbag assemble), settled
under gravity on the floor of decks/soilbag_structure at 1 and 2 ranks, and loaded by a strip
footing at 1 rank.

Independent answers: the floor carries the weight (static equilibrium: floor force = g sum(m)
within 1 %, and with the footing's force at its peak hold); every soil disk stays in its bag;
the per-bag outputs of fix bag/chain (bags.txt) equal the mean over that chain's bonds of the
per-bond local data; the bags carry their prepared tension from the first step (the reference
lengths from the assembly: a bag restarted at zero tension would show a mean tension near 0
at the first output); the per-bag outputs at 2 ranks, where chains cross the rank boundary,
equal those at 1 rank in the first steps (before the chaos of the contacts grows round-off).
"""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from soilbag.io.readers import read_dump, read_table
from soilbag.io.runner import ROOT, run_deck
from soilbag.io.scene import load as load_scene

GEN = ["--B", "0.2", "--H", "0.06", "--count", "100"]
PREP = {"stages_rigid": 3, "stages": 3, "stage_steps": 2000, "tol": 1e-4}
SETTLE = {"every": 100, "settle_max": 150, "tol": 1e-3}
DECK = ROOT / "decks/soilbag_structure/in.soilbag_structure"


@pytest.fixture(scope="module")
def structure(tmp_path_factory):
    base = tmp_path_factory.mktemp("structure")
    sources = []
    for seed in (1, 2):
        src = base / f"prep{seed}"
        subprocess.run([sys.executable, "-m", "soilbag", "generate", "--out", str(src / "bag.data"), *GEN,
                        "--seed", str(seed)], check=True, capture_output=True)
        run_deck(ROOT / "decks/sample_prep/in.sample_prep", src, np=1, timeout=600,
                 variables={"libdir": ROOT / "decks/lib", "out": src, **PREP})
        sources.append(src)
    wall = base / "wall"
    subprocess.run([sys.executable, "-m", "soilbag", "assemble", "--from", *map(str, sources), "--courses", "2",
                    "--per-course", "3", "--bond", "running", "--gap", "0.001", "--seed", "4",
                    "--out", str(wall / "structure.data")], check=True, capture_output=True)
    return base, wall


def settle(base, wall, np_):
    out = base / f"settle_np{np_}"
    res = run_deck(DECK, out, np=np_, timeout=600,
                   variables={"libdir": ROOT / "decks/lib", "out": out, "scenedir": wall, **SETTLE})
    assert "DONE soilbag_structure: 5 bags, load none" in res.output
    return out


@pytest.fixture(scope="module")
def settled(structure):
    base, wall = structure
    return {n: settle(base, wall, n) for n in (1, 2)}


def test_the_floor_carries_the_weight_and_every_bag_its_soil(settled):
    for np_, out in settled.items():
        d = read_table(out / "structure.txt")
        F, W = d["F_floor[N/m]"][-1], d["W[N/m]"][-1]
        print(f"{np_} rank(s): floor {F:.2f} N/m, weight {W:.2f} N/m, force ratio {d['force_ratio[-]'][-1]:.2e}")
        assert W > 0 and abs(F / W - 1) < 0.01
        assert np.all(d["outside[-]"] == 0)
        assert d["strain_max[-]"][-1] < 0.2


def test_bags_keep_their_prepared_tension_and_report_it_per_bag(structure, settled):
    base, wall = structure
    out = settled[1]
    bags = read_table(out / "bags.txt")
    first = bags["step[-]"] == bags["step[-]"].min()
    # prepared bags of this size carry about 70 N/m (prep_state.txt); a reset would give ~0
    prepared = [np.loadtxt(base / f"prep{s}" / "prep_state.txt")[4] for s in (1, 2)]
    print("first per-bag mean tensions", bags["T_mean[N/m]"][first], "prepared", prepared)
    assert np.all(bags["T_mean[N/m]"][first] > 0.5 * min(prepared))
    # the per-bag table against the per-bond local data of the same step (the final dump)
    frame = read_dump(out / "final_bonds.dump")[-1]
    last = bags["step[-]"] == frame.step
    assert last.sum() == 5
    chain, tension = frame["f_bag[2]"], frame["f_bag[10]"]
    for c, t_mean, t_max in zip(bags["chain[-]"][last], bags["T_mean[N/m]"][last], bags["T_max[N/m]"][last]):
        mine = tension[chain == c]
        assert len(mine) == load_scene(wall).n_bag
        assert t_mean == pytest.approx(mine.mean(), rel=1e-8)
        assert t_max == pytest.approx(mine.max(), rel=1e-8)


def test_per_bag_outputs_do_not_depend_on_the_ranks_in_the_first_steps(settled):
    one, two = (read_table(settled[n] / "bags.txt") for n in (1, 2))
    e1, e2 = one["step[-]"] <= 300, two["step[-]"] <= 300
    assert e1.sum() == e2.sum() == 15 and np.array_equal(one["step[-]"][e1], two["step[-]"][e2])
    for key in ("T_mean[N/m]", "T_max[N/m]", "L[m]", "area[m^2]", "xc[m]", "yc[m]"):
        np.testing.assert_allclose(two[key][e2], one[key][e1], rtol=1e-8, atol=1e-12, err_msg=key)


def test_a_strip_footing_loads_the_wall(structure):
    base, wall = structure
    out = base / "footing"
    top = [b for b in load_scene(wall).layout["bags"] if b["course"] == 1][0]     # on the middle of a top bag
    res = run_deck(DECK, out, np=1, timeout=600,
                   variables={"libdir": ROOT / "decks/lib", "out": out, "scenedir": wall, "settle_max": 150,
                              "tol": 1e-3, "load": "footing", "footing_b": 0.1, "footing_x": top["xc[m]"],
                              "preload": 100, "fmax": 1000, "rate": 2e4, "hold_peak": 0.1})
    assert "LOADED" in res.output
    d = read_table(out / "structure.txt")
    hold = (d["phase[-]"] == 2) & (d["lphase[-]"] == 3)
    assert hold.sum() >= 2
    F, W, floor = d["F_load[N/m]"][hold][-1], d["W[N/m]"][hold][-1], d["F_floor[N/m]"][hold][-1]
    s = d["s_load[m]"][hold][-1]
    print(f"footing {F:.1f} N/m, weight {W:.1f} N/m, floor {floor:.1f} N/m, settlement {1e3 * s:.2f} mm")
    assert F == pytest.approx(1000, rel=0.03)
    assert floor == pytest.approx(W + F, rel=0.02)
    assert s > 0
    assert np.all(d["outside[-]"] == 0)
    # soilbag post: the report, the figures and the summary of the structure
    res = subprocess.run([sys.executable, "-m", "soilbag", "post", str(out)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    for name in ("report.md", "structure.png", "bags.png", "load_settlement.png", "structure_summary.json"):
        assert (out / name).is_file(), name
    import json
    summ = json.loads((out / "structure_summary.json").read_text())
    assert summ["nbags"] == 5 and len(summ["bags"]) == 5
    assert summ["settling"]["floor_over_weight[-]"] == pytest.approx(1, abs=0.01)
    assert summ["loading"]["F_max[N/m]"] == pytest.approx(1000, rel=0.05)
    report = (out / "report.md").read_text()
    assert "No soil left its bag" in report and "| 5 | 1 |" in report


def first_rows(out, last_step=300):
    d = read_table(out / "bags.txt")
    keep = d["step[-]"] <= last_step
    return {k: v[keep] for k, v in d.items()}


@pytest.mark.parametrize("np_,px,py", [(2, 1, 2), (2, 2, 1), (4, 2, 2)], ids=["np2_1x2", "np2_2x1", "np4_2x2"])
def test_processor_grids_give_the_per_bag_outputs_of_one_rank(structure, settled, np_, px, py):
    """procs_x / procs_y set the grid the engine uses (its screen line), and the chains cut by
    any grid, at 2 and 4 ranks (4 oversubscribed), give the 1-rank per-bag outputs in the
    first steps."""
    base, wall = structure
    out = base / f"grid_np{np_}_{px}x{py}"
    res = run_deck(DECK, out, np=np_, timeout=600,
                   variables={"libdir": ROOT / "decks/lib", "out": out, "scenedir": wall, **SETTLE,
                              "settle_max": 1, "procs_x": px, "procs_y": py, "dump_final": 0})
    assert f"{px} by {py} by 1 MPI processor grid" in res.output
    one, this = first_rows(settled[1]), first_rows(out)
    assert len(this["step[-]"]) == len(one["step[-]"]) == 15
    for key in ("T_mean[N/m]", "T_max[N/m]", "L[m]", "area[m^2]", "xc[m]", "yc[m]"):
        np.testing.assert_allclose(this[key], one[key], rtol=1e-8, atol=1e-12, err_msg=key)


@pytest.mark.parametrize("np_", [1, 2])
def test_load_balancing_is_refused_in_liggghts_by_name(structure, np_):
    base, wall = structure
    out = base / f"balance_liggghts_np{np_}"
    res = run_deck(DECK, out, np=np_, timeout=120, check=False,
                   variables={"libdir": ROOT / "decks/lib", "out": out, "scenedir": wall, "balance_every": 100})
    assert res.returncode != 0 and "Loop time" not in res.output
    assert res.errors()[0] == (
        "ERROR: soilbag_structure: balance_every = 100, but LIGGGHTS 3.8 has no load balancing (no fix balance); "
        "run the deck in LAMMPS (python3 -m soilbag deck ... --engine lammps), or set the processor grid with "
        "procs_x and procs_y (docs/large_scenes.md)")


def test_a_processor_grid_that_is_not_the_ranks_stops_the_deck(structure):
    base, wall = structure
    out = base / "grid_mismatch"
    res = run_deck(DECK, out, np=2, timeout=120, check=False,
                   variables={"libdir": ROOT / "decks/lib", "out": out, "scenedir": wall, "procs_x": 2, "procs_y": 2})
    assert res.returncode != 0 and "Loop time" not in res.output
    assert any("processors" in e.lower() for e in res.errors()), res.errors()


def test_lammps_balances_the_structure_and_refuses_per_fix_timing(structure):
    from soilbag.io.runner import engine_available
    if not engine_available("lammps"):
        pytest.skip("lammps driver not built (CMake found no LAMMPS: apt-get install lammps liblammps-dev libfmt-dev)")
    base, wall = structure
    out = base / "balance_lammps"
    res = run_deck(DECK, out, np=2, timeout=600, engine="lammps",
                   variables={"libdir": ROOT / "decks/lib", "out": out, "scenedir": wall, **SETTLE, "settle_max": 1,
                              "balance_every": 100, "dump_final": 0})
    log = (out / "log.lammps").read_text()
    assert "fix balance all balance 100 1.05 shift xy 10 1.05" in log
    d = read_table(out / "structure.txt")
    assert d["step[-]"][-1] == 2000 and np.all(d["outside[-]"] == 0)
    out = base / "timing_lammps"
    res = run_deck(DECK, out, np=1, timeout=120, check=False, engine="lammps",
                   variables={"libdir": ROOT / "decks/lib", "out": out, "scenedir": wall, "timing": 1})
    assert res.returncode != 0 and res.errors()[0].startswith("ERROR: soilbag_structure: timing = 1 needs LIGGGHTS")


def test_the_structure_with_segment_contacts_in_either_engine(structure, engine):
    """segments 1 (bag on bag through the segments, half weight each; soil against its own
    bag's membrane), settled at 2 ranks in each engine: the floor carries the weight (to 1 %,
    as without segments), the settling criterion is met, and no soil leaves its bag."""
    base, wall = structure
    out = base / f"segments_{engine}"
    run_deck(DECK, out, np=2, timeout=600, engine=engine,
             variables={"libdir": ROOT / "decks/lib", "out": out, "scenedir": wall, **SETTLE,
                        "segments": 1, "dump_final": 0})
    d = read_table(out / "structure.txt")
    F, W = d["F_floor[N/m]"][-1], d["W[N/m]"][-1]
    print(f"{engine} with segments: floor {F:.2f} N/m, weight {W:.2f} N/m, force ratio "
          f"{d['force_ratio[-]'][-1]:.2e} after {d['step[-]'][-1]:.0f} steps")
    assert W > 0 and abs(F / W - 1) < 0.01
    assert d["force_ratio[-]"][-1] < SETTLE["tol"]
    assert np.all(d["outside[-]"] == 0)


def test_a_run_without_a_record_is_post_processed_from_its_scene_note(structure, tmp_path):
    """A batch job runs the driver itself (srun, no python3 -m soilbag deck, so no run record)
    with the scene elsewhere: the deck's scene_used.txt (the run's working directory and
    scenedir as given, here relative) leads soilbag post to the scene."""
    import os
    from soilbag.io.runner import driver_path, mpirun_path
    base, wall = structure
    out = tmp_path / "job"
    rel = os.path.relpath(wall, tmp_path)
    cmd = [str(mpirun_path()), "-np", "2", str(driver_path(None, "liggghts")), "-in", str(DECK),
           "-var", "libdir", str(ROOT / "decks/lib"), "-var", "out", "job", "-var", "scenedir", rel,
           "-var", "settle_max", "1", "-var", "every", "1000", "-var", "tol", "1e-12"]
    res = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout[-2000:]
    assert not (out / "run_soilbag_structure.json").exists()
    assert (out / "scene_used.txt").read_text().split() == [str(tmp_path), rel]
    res = subprocess.run([sys.executable, "-m", "soilbag", "post", str(out)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    import json
    assert json.loads((out / "structure_summary.json").read_text())["nbags"] == 5


def test_a_settled_structure_is_loaded_without_settling_again(structure, settled):
    """settled = an earlier run's structure.restart: the loading starts from that state (the
    bag bonds' state read back from the restart: the mean tension at the first step is the
    settled one), settles nothing, and the report takes the settling from that run."""
    base, wall = structure
    src = settled[1]
    out = base / "from_settled"
    top = [b for b in load_scene(wall).layout["bags"] if b["course"] == 1][0]
    res = run_deck(DECK, out, np=2, timeout=600,
                   variables={"libdir": ROOT / "decks/lib", "out": out, "scenedir": wall,
                              "settled": src / "structure.restart", "load": "footing", "footing_b": 0.1,
                              "footing_x": top["xc[m]"], "preload": 100, "fmax": 1000, "rate": 2e4,
                              "hold_peak": 0.1})
    assert "SETTLED (by an earlier run" in res.output and "LOADED" in res.output
    d, s = read_table(out / "structure.txt"), read_table(src / "structure.txt")
    assert np.all(d["phase[-]"] == 2) and d["step[-]"][0] > s["step[-]"][-1]
    # the settled state: the first loading row's bag tension and weight are the settling's last
    assert d["W[N/m]"][0] == pytest.approx(s["W[N/m]"][-1], rel=1e-12)
    assert d["T_mean[N/m]"][0] == pytest.approx(s["T_mean[N/m]"][-1], rel=0.05)
    hold = d["lphase[-]"] == 3
    assert d["F_floor[N/m]"][hold][-1] == pytest.approx(d["W[N/m]"][hold][-1] + d["F_load[N/m]"][hold][-1],
                                                        rel=0.02)
    res = subprocess.run([sys.executable, "-m", "soilbag", "post", str(out)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    import json
    summ = json.loads((out / "structure_summary.json").read_text())
    assert summ["settling"]["by"] == str(src) and summ["settling"]["steps[-]"] == int(s["step[-]"][-1])
    assert "Settled by an earlier run" in (out / "report.md").read_text()


@pytest.mark.parametrize("what", ["missing", "same folder"])
def test_a_bad_settled_file_stops_the_deck_by_name(structure, settled, tmp_path, what):
    base, wall = structure
    src = settled[1]
    path, out = ((tmp_path / "nothing.restart", tmp_path / "out") if what == "missing"
                 else (src / "structure.restart", src))
    res = run_deck(DECK, out, np=1, timeout=120, check=False, record=False,
                   variables={"libdir": ROOT / "decks/lib", "out": out, "scenedir": wall, "settled": path})
    assert res.returncode != 0 and "Loop time" not in res.output
    first = res.errors()[0]
    assert first.startswith(f"ERROR: soilbag_structure: settled = {path}: "), first
    assert ("no such readable file" in first) if what == "missing" else ("whose tables this run would overwrite" in first)

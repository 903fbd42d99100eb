"""Assemblies of prepared bags (soilbag.io.assembly, python3 -m soilbag assemble), without an
engine: the sources here are generated bags taken as "prepared" as generated (their
prep_atoms.dump is the data file's positions), so every bond of every placed copy must have
exactly the reference length written for it (an independent check of the renumbering and the
symmetries: the data file's distances against the .r0 file), every chain must run
counter-clockwise from the middle of its bottom, the bags must keep the gap, each bag's soil
must lie in its own chain's polygon, and the layout must be the one asked for."""
from __future__ import annotations

import math

import numpy as np
import pytest

from soilbag.io.assembly import main, read_data_atoms
from soilbag.io.generator import main as generate
from soilbag.io.scene import load as load_scene

B, H, COUNT = 0.2, 0.06, 40


def fake_prepared(folder, seed):
    """A generated bag whose 'prepared' state is the generated one."""
    assert generate(["--B", str(B), "--H", str(H), "--count", str(COUNT), "--seed", str(seed),
                     "--out", str(folder / "bag.data")]) == 0
    atoms = read_data_atoms(folder / "bag.data")
    rows = "\n".join(f"{i} {t} {0.5 * d!r} {x!r} {y!r}" for i, (t, d, x, y) in sorted(atoms.items()))
    (folder / "prep_atoms.dump").write_text(
        f"ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{len(atoms)}\nITEM: BOX BOUNDS ff ff pp\n-1 1\n-1 1\n-1 1\n"
        f"ITEM: ATOMS id type radius x y\n{rows}\n")
    (folder / "prep_state.txt").write_text("1 1000 5e-5 1000 40 0 0 0.01\n")
    return folder


@pytest.fixture(scope="module")
def sources(tmp_path_factory):
    base = tmp_path_factory.mktemp("sources")
    return [fake_prepared(base / f"s{k}", k) for k in (1, 2)]


def assemble(out, sources, *args):
    return main(["--from", *map(str, sources), "--out", str(out / "structure.data"), *args])


def polygon_contains(poly, pts):
    from matplotlib.path import Path
    return Path(poly).contains_points(pts)


@pytest.mark.parametrize("bond,courses,per_course,batter", [("running", 3, 3, 0.0), ("stack", 2, 2, 10.0),
                                                             ("stack", 4, 1, 0.0)])
def test_assembly_geometry(tmp_path, sources, bond, courses, per_course, batter):
    gap = 0.002
    assert assemble(tmp_path, sources, "--courses", str(courses), "--per-course", str(per_course), "--bond", bond,
                    "--gap", str(gap), "--batter", str(batter), "--seed", "5") == 0
    scene = load_scene(tmp_path)
    lay = scene.layout
    expected = sum(per_course - (1 if bond == "running" and c % 2 else 0) for c in range(courses))
    assert scene.nbags == expected == len(lay["bags"]) == len(scene.chains)
    atoms = read_data_atoms(tmp_path / "structure.data")
    assert len(atoms) == scene.atoms
    xy = np.array([[atoms[i][2], atoms[i][3]] for i in sorted(atoms)])
    r = np.array([0.5 * atoms[i][1] for i in sorted(atoms)])
    r0 = np.loadtxt(tmp_path / scene.chain_lengths)
    assert len(r0) == sum(b - a + 1 for a, b in scene.chains)
    owner = np.full(len(atoms), -1)
    k0 = 0
    for k, ((a, b), rec) in enumerate(zip(scene.chains, lay["bags"])):
        ids = np.arange(a, b + 1) - 1
        ring = xy[ids]
        owner[ids] = k
        # every bond has its reference length (the "prepared" state is the generated one)
        bonds = np.hypot(*(np.roll(ring, -1, axis=0) - ring).T)
        np.testing.assert_allclose(bonds, r0[k0:k0 + len(ids)], rtol=1e-12)
        k0 += len(ids)
        # counter-clockwise, from the particle nearest the middle of the bottom
        area = 0.5 * np.sum(ring[:, 0] * np.roll(ring[:, 1], -1) - np.roll(ring[:, 0], -1) * ring[:, 1])
        assert area > 0
        bottom = np.array([rec["xc[m]"], ring[:, 1].min()])
        assert np.argmin(np.hypot(*(ring - bottom).T)) == 0
        # the bag's soil is inside its own chain
        s0, s1 = rec["soil_ids"]
        soil = np.arange(s0, s1 + 1) - 1
        owner[soil] = k
        assert polygon_contains(ring, xy[soil]).all()
        assert s1 - s0 + 1 == COUNT
    assert (owner >= 0).all()
    # the layout: courses from y = 0 up, one pitch apart, set back by the batter, the gap kept
    w, h = lay["bag_extent[m]"]
    assert (xy[:, 1] - r).min() == pytest.approx(0.0, abs=1e-12)
    for rec in lay["bags"]:
        assert rec["yc[m]"] == pytest.approx(0.5 * h + rec["course"] * (h + gap))
    first_of_course = {}
    for rec in lay["bags"]:
        first_of_course.setdefault(rec["course"], rec["xc[m]"])
    for c in range(courses):
        ends_in = 0.5 * (w + gap) if (bond == "running" and c % 2) else 0.0
        start = -0.5 * (per_course - 1) * (w + gap) + ends_in + c * (h + gap) * math.tan(math.radians(batter))
        assert first_of_course[c] == pytest.approx(start)
    for k in range(scene.nbags):
        mine, other = owner == k, owner > k
        if not other.any():
            continue
        d = np.hypot(*(xy[mine][:, None, :] - xy[other][None, :, :]).transpose(2, 0, 1))
        clearance = d - r[mine][:, None] - r[other][None, :]
        assert clearance.min() >= gap * (1 - 1e-9)
    # the deck include: the chains, every bond's reference length, the extent
    inc = (tmp_path / "scene.in").read_text()
    assert "variable scene_prepared index 1" in inc
    assert f"variable scene_lengths string ${{scenedir}}/{scene.chain_lengths}" in inc
    assert inc.count("chain ids") == scene.nbags


def test_symmetries_keep_the_bag_and_its_soil(tmp_path, sources):
    """A copy is the source turned rigidly: its soil's distances to the bag's centre
    and its enclosed area are the source's."""
    assert assemble(tmp_path, sources[:1], "--courses", "2", "--per-course", "4", "--bond", "stack",
                    "--gap", "0.001", "--seed", "3") == 0
    scene = load_scene(tmp_path)
    used = {rec["symmetry"] for rec in scene.layout["bags"]}
    assert len(used) >= 3                        # 8 draws of 4 symmetries (seed 3)
    src = read_data_atoms(sources[0] / "bag.data")
    src_xy = np.array([[v[2], v[3]] for _, v in sorted(src.items())])
    n_bag = scene.n_bag
    ring0 = src_xy[:n_bag]
    area0 = 0.5 * abs(np.sum(ring0[:, 0] * np.roll(ring0[:, 1], -1) - np.roll(ring0[:, 0], -1) * ring0[:, 1]))
    radial0 = np.sort(np.hypot(*(src_xy[n_bag:] - ring0.mean(axis=0)).T))
    atoms = read_data_atoms(tmp_path / "structure.data")
    xy = np.array([[atoms[i][2], atoms[i][3]] for i in sorted(atoms)])
    for (a, b), rec in zip(scene.chains, scene.layout["bags"]):
        ring = xy[a - 1:b]
        area = 0.5 * np.sum(ring[:, 0] * np.roll(ring[:, 1], -1) - np.roll(ring[:, 0], -1) * ring[:, 1])
        assert area == pytest.approx(area0, rel=1e-12)
        s0, s1 = rec["soil_ids"]
        radial = np.sort(np.hypot(*(xy[s0 - 1:s1] - ring.mean(axis=0)).T))
        np.testing.assert_allclose(radial, radial0, rtol=1e-9, atol=1e-12)


def test_bad_options_are_one_line_errors(tmp_path, sources, capsys):
    cases = [
        (["--courses", "2", "--per-course", "1", "--bond", "running", "--gap", "0"],
         "--bond running needs --per-course >= 2"),
        (["--courses", "0", "--per-course", "2", "--bond", "stack", "--gap", "0"], "--courses"),
        (["--courses", "1", "--per-course", "2", "--bond", "stack", "--gap", "-1"], "--gap"),
        (["--courses", "1", "--per-course", "2", "--bond", "stack", "--gap", "0", "--batter", "75"],
         "--batter must be in (-60, 60) degrees, got 75"),
        (["--courses", "1", "--per-course", "2", "--bond", "zigzag", "--gap", "0"], "--bond"),
    ]
    for args, expect in cases:
        with pytest.raises(SystemExit) as e:
            assemble(tmp_path / "x", sources, *args)
        assert e.value.code == 2
        assert expect in capsys.readouterr().err
    # a source that is not a prepared bag: no prep_atoms.dump
    bare = tmp_path / "bare"
    assert generate(["--B", str(B), "--H", str(H), "--count", "10", "--out", str(bare / "bag.data")]) == 0
    from soilbag.io.readers import ReaderError
    with pytest.raises(ReaderError, match="no prep_atoms.dump, so not a prepared sample"):
        assemble(tmp_path / "y", [bare], "--courses", "1", "--per-course", "2", "--bond", "stack", "--gap", "0")
    # a leaking source
    leaky = fake_prepared(tmp_path / "leaky", 9)
    (leaky / "prep_state.txt").write_text("1 1000 5e-5 1000 40 2 0 0.01\n")
    with pytest.raises(SystemExit):
        assemble(tmp_path / "z", [leaky], "--courses", "1", "--per-course", "2", "--bond", "stack", "--gap", "0")
    assert "2 soil disk(s) left the bag in its preparation" in capsys.readouterr().err
    # a stack of two generated bags is not a source
    two = tmp_path / "two"
    assert generate(["--B", str(B), "--H", str(H), "--count", "10", "--bags", "2", "--out", str(two / "bag.data")]) == 0
    from soilbag.io.scene import SceneError
    with pytest.raises(SceneError, match="a sample of 2 bags"):
        assemble(tmp_path / "w", [two], "--courses", "1", "--per-course", "2", "--bond", "stack", "--gap", "0")

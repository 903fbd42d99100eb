"""Soilbag geometry generator: the stadium, the bag chain, the soil placement."""
import math

import numpy as np
import pytest

from soilbag.io.generator import (BagSpec, SampleSpec, build, rectangle_sample, write_data, write_growth,
                                  write_rectangle)
from soilbag.model.geometry import Stadium, default_bag_count


def test_stadium_matches_paper_eq8_eq9():
    st = Stadium(0.4, 0.1)
    assert (st.r0, st.l0) == pytest.approx((0.05, 0.30))
    assert st.perimeter == pytest.approx(2 * math.pi * 0.05 + 0.6)
    assert st.area == pytest.approx(math.pi * 0.05 ** 2 + 2 * 0.05 * 0.3)
    with pytest.raises(ValueError):
        Stadium(0.1, 0.2)


def test_points_lie_on_the_stadium_and_close_the_loop():
    st = Stadium(0.5, 0.15, xc=0.1, yc=-0.2)
    s = np.linspace(0, st.perimeter, 2001)
    pts = np.array([st.point(v) for v in s])
    # distance from the centre segment equals r0 everywhere
    dx = np.maximum(np.abs(pts[:, 0] - st.xc) - 0.5 * st.l0, 0)
    np.testing.assert_allclose(np.hypot(dx, pts[:, 1] - st.yc), st.r0, atol=1e-12)
    # polyline length converges to the perimeter; the loop closes
    seg = np.hypot(*np.diff(pts, axis=0).T)
    assert seg.sum() == pytest.approx(st.perimeter, rel=1e-5)   # chords on the arcs: -h^2/(24 r^2)
    np.testing.assert_allclose(pts[0], pts[-1], atol=1e-12)


def test_paper_bag_has_180_particles_evenly_spaced():
    spec = BagSpec()
    assert default_bag_count(spec.stadium(), spec.d_bag) == 180
    p = build([spec], seed=3)
    bag = p.type == 1
    assert bag.sum() == 180 and (p.type == 2).sum() == 479
    assert p.chains == [(1, 180)]
    x, y = p.x[bag], p.y[bag]
    chord = np.hypot(np.diff(np.r_[x, x[0]]), np.diff(np.r_[y, y[0]]))
    spacing = spec.stadium().perimeter / 180
    assert chord.max() == pytest.approx(spacing, rel=1e-12)       # straight parts: exact
    assert chord.min() > spacing * 0.999                           # arcs: chord a little shorter
    assert chord.min() > spec.d_bag                                # bag disks do not touch at rest


def test_soil_inside_without_overlap_and_at_target_porosity():
    spec = BagSpec(porosity=0.2)
    p = build([spec], seed=11)
    s = p.type == 2
    inner = spec.stadium().inset(0.5 * spec.d_bag)
    assert np.all(inner.contains(p.x[s], p.y[s], 0.5 * p.d[s]))
    xs, ys, ds = p.x[s], p.y[s], p.d[s]
    dist = np.hypot(xs[:, None] - xs[None, :], ys[:, None] - ys[None, :])
    np.fill_diagonal(dist, np.inf)
    assert np.all(dist >= 0.5 * (ds[:, None] + ds[None, :]))
    solid = np.sum(math.pi / 4 * p.d_final[s] ** 2)
    assert 1 - solid / inner.area == pytest.approx(0.2, rel=1e-12)
    np.testing.assert_allclose(p.d[s], spec.start_scale * p.d_final[s])
    ratio = p.d_final[s].max() / p.d_final[s].min()
    assert 3.0 < ratio <= 4.0                                      # the paper's 4-16 mm range, scaled


def test_same_seed_same_sample_other_seed_other_sample():
    a, b, c = build([BagSpec()], 5), build([BagSpec()], 5), build([BagSpec()], 6)
    np.testing.assert_array_equal(a.x, b.x)
    assert not np.array_equal(a.x, c.x)


def test_other_geometry_and_a_stack_of_two_bags():
    spec = [BagSpec(0.5, 0.15, yc=0.0), BagSpec(0.5, 0.15, yc=0.155)]
    p = build(spec, seed=2)
    n = default_bag_count(spec[0].stadium(), 0.005)
    assert p.chains == [(1, n), (n + 1, 2 * n)]
    assert np.all(p.type[: 2 * n] == 1) and np.all(p.bag_of[n:2 * n] == 1)
    # bags touch but their particles do not overlap
    b0, b1 = (p.bag_of == 0) & (p.type == 1), (p.bag_of == 1) & (p.type == 1)
    gap = np.hypot(p.x[b0][:, None] - p.x[b1][None, :], p.y[b0][:, None] - p.y[b1][None, :]).min()
    assert gap >= 0.005 * (1 - 1e-9)


def test_data_file_and_growth_file(tmp_path):
    p = build([BagSpec(count=20)], seed=1)
    write_data(p, tmp_path / "b.data", (-0.3, 0.3, -0.1, 0.1), 0.005, "t")
    write_growth(p, tmp_path / "b.growth")
    text = (tmp_path / "b.data").read_text().splitlines()
    assert f"{len(p)} atoms" in text and "2 atom types" in text
    atoms = [l.split() for l in text[text.index("Atoms") + 2:] if l.strip()]
    assert len(atoms) == len(p) and atoms[0][:4] == ["1", "1", "0.005", "440"]
    g = (tmp_path / "b.growth").read_text().splitlines()
    assert g[1] == "20" and len(g) == 22 and g[2].split()[0] == str(p.chains[0][1] + 1)


# --- rectangular sample of the soil alone (biaxial test) -------------------------------

def test_rectangle_sample_inside_without_overlap_at_target_porosity():
    spec = SampleSpec(count=300, aspect=2.0, porosity=0.2)
    p, rect = rectangle_sample(spec, seed=4)
    assert len(p) == 300 and np.all(p.type == 1) and p.chains == []
    assert rect.height == pytest.approx(2 * rect.width, rel=1e-14)
    assert rect.edges[2] == 0.0 and rect.edges[0] == pytest.approx(-rect.edges[1])
    assert np.all(rect.contains(p.x, p.y, 0.5 * p.d))
    dist = np.hypot(p.x[:, None] - p.x[None, :], p.y[:, None] - p.y[None, :])
    np.fill_diagonal(dist, np.inf)
    assert np.all(dist >= 0.5 * (p.d[:, None] + p.d[None, :]))
    assert 1 - np.sum(math.pi / 4 * p.d_final ** 2) / rect.area == pytest.approx(0.2, rel=1e-12)
    np.testing.assert_allclose(p.d, 0.5 * p.d_final)
    assert 3.0 < p.d_final.max() / p.d_final.min() <= 4.0


def test_rectangle_default_size_gives_the_bag_soils_disks():
    """Default W: the mean disk area equals the bag soil's, (1 - n_bag) S_inner / count_bag."""
    bag = BagSpec()
    p, rect = rectangle_sample(SampleSpec(count=800, porosity=0.16, bag=bag), seed=1)
    bag_mean = (1 - bag.porosity) * bag.stadium().inset(0.5 * bag.d_bag).area / bag.count
    assert np.mean(math.pi / 4 * p.d_final ** 2) == pytest.approx(bag_mean, rel=1e-12)
    q, _ = rectangle_sample(SampleSpec(count=800, width=0.3), seed=1)
    assert q.d_final.mean() > p.d_final.mean()             # same count in a larger rectangle


def test_rectangle_files(tmp_path):
    p, rect = write_rectangle(SampleSpec(count=50), 9, tmp_path / "s.data")
    again, _ = rectangle_sample(SampleSpec(count=50), 9)
    np.testing.assert_array_equal(p.x, again.x)
    text = (tmp_path / "s.data").read_text()
    assert "50 atoms" in text and "1 atom types" in text
    walls = dict(line.split()[1::2] for line in (tmp_path / "s.walls").read_text().splitlines()[1:])
    assert [float(walls[k]) for k in ("x_left0", "x_right0", "y_floor0", "y_top0")] == \
        pytest.approx(list(rect.edges), abs=1e-14)
    growth = (tmp_path / "s.growth").read_text().splitlines()
    assert growth[1] == "50" and len(growth) == 52
    assert float(growth[2].split()[1]) == pytest.approx(p.d_final[0], rel=1e-11)

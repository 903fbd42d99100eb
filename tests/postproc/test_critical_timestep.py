"""soilbag-critical-timestep (the shared estimate of core/timestep.h for a scene
file) against the exact limit 2 / sqrt(lambda_max(M^-1/2 K M^-1/2)) of velocity
Verlet, with K assembled here independently from each spring's energy, and the
study's scene assembly (soilbag.studies.accuracy.scene_records) on a hand-made sample."""
from __future__ import annotations

import math
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from soilbag.studies import accuracy as study

TOOL = Path(os.environ.get("SOILBAG_DRIVER", study.ROOT / "build" / "liggghts-soilbag")).parent / study.TOOL
pytestmark = pytest.mark.skipif(not TOOL.exists(), reason=f"{TOOL} not built")


def tool(records: str) -> float:
    return study.critical_timestep(records, TOOL.parent)[0]


def exact(masses, inertias, links) -> float:
    """links: (i, j or None, kn, kt, li, lj, kb, normal) with DOFs x, y, theta per body."""
    n = len(masses)
    K = np.zeros((3 * n, 3 * n))
    for i, j, kn, kt, li, lj, kb, nrm in links:
        nx, ny = nrm
        tx, ty = -ny, nx
        a = np.zeros(3 * n)
        b = np.zeros(3 * n)
        c = np.zeros(3 * n)
        a[3 * i:3 * i + 2] = (nx, ny)
        b[3 * i:3 * i + 3] = (tx, ty, -li)
        c[3 * i + 2] = 1.0
        if j is not None:
            a[3 * j:3 * j + 2] = (-nx, -ny)
            b[3 * j:3 * j + 3] = (-tx, -ty, -lj)
            c[3 * j + 2] = -1.0
        K += kn * np.outer(a, a) + kt * np.outer(b, b) + kb * np.outer(c, c)
    m = np.repeat(np.column_stack([masses, masses, inertias]).ravel()[None, :], 1, axis=0).ravel()
    s = 1 / np.sqrt(m)
    lam = np.linalg.eigvalsh(s[:, None] * K * s[None, :]).max()
    return 2 / math.sqrt(lam)


def test_one_spring_to_a_wall_and_two_masses_are_exact():
    assert tool("particle 1 2.0 0.5\nwall 1 8.0 0 0 0.1\n") == pytest.approx(1.0, rel=1e-8)
    assert tool("particle 1 2.0 0.5\nparticle 2 2.0 0.5\ncontact 1 2 8.0 0 0 0.1 0.1\n") == \
        pytest.approx(2 * math.sqrt(1.0 / 8.0), rel=1e-8)


def test_damping_lowers_the_limit_as_verlet_with_a_dashpot():
    # one spring to a wall, damping ratio 0.3: (2/omega)(sqrt(1 + b^2) - b)
    got = tool("particle 1 2.0 0.5\nwall 1 8.0 0 0.3 0.1\n")
    assert got == pytest.approx(1.0 * (math.sqrt(1.09) - 0.3), rel=1e-8)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_bound_on_random_scenes(seed):
    """Disks with contacts (normal and tangential), bonds with bending, a wall:
    the estimate never exceeds the exact limit and is within a factor 3 of it."""
    rng = np.random.default_rng(seed)
    n = 6
    r = rng.uniform(0.002, 0.006, n)
    m = math.pi * r * r * rng.uniform(400, 2700, n)
    inertia = 0.5 * m * r * r
    rec = [f"particle {k + 1} {m[k]!r} {inertia[k]!r}" for k in range(n)]
    links = []
    for i, j in [(0, 1), (1, 2), (2, 3), (0, 3), (3, 4), (4, 5), (1, 4)]:
        ang = rng.uniform(0, 2 * math.pi)
        kn, kt = rng.uniform(1e6, 5e8), rng.uniform(0, 5e7)
        li, lj = r[i] * rng.uniform(0.9, 1), r[j] * rng.uniform(0.9, 1)
        if (i, j) in [(3, 4), (4, 5)]:
            kb = rng.uniform(0.1, 10)
            rec.append(f"bond {i + 1} {j + 1} {kn!r} {kt!r} {kb!r} {li!r} {lj!r}")
        else:
            kb = 0.0
            rec.append(f"contact {i + 1} {j + 1} {kn!r} {kt!r} 0 {li!r} {lj!r}")
        links.append((i, j, kn, kt, li, lj, kb, (math.cos(ang), math.sin(ang))))
    rec.append(f"wall 6 {1e7!r} {1e6!r} 0 {r[5]!r}")
    links.append((5, None, 1e7, 1e6, r[5], 0.0, 0.0, (0.0, 1.0)))
    est, ref = tool("\n".join(rec) + "\n"), exact(m, inertia, links)
    print(f"seed {seed}: estimate {est:.4g} s, exact {ref:.4g} s (ratio {est / ref:.3f})")
    assert est <= ref * (1 + 1e-12)
    assert est > ref / 3


def test_bad_input_is_reported():
    res = subprocess.run([str(TOOL)], input="particle 1 2.0 0.5\ncontact 1 7 1 1 0 1 1\n", capture_output=True,
                         text=True)
    assert res.returncode == 1
    assert "line 2: particle 7 not defined" in res.stderr


def test_scene_of_a_small_sample():
    """Two soil disks touching each other, one bag disk on the floor: the
    records carry the paper's masses and the contacts and bonds there are."""
    mat = study.materials()
    ids, types = [1, 2, 3, 4], [1, 1, 2, 2]
    radius = [0.0025, 0.0025, 0.004, 0.004]
    x = [0.0, 0.00508, 0.02, 0.028 - 1e-7]
    y = [-0.0525, -0.0525 + 0.001, 0.0, 0.0]
    text = study.scene_records(ids, types, radius, x, y, y_floor=-0.055, y_top=0.055, bag_ids=[1, 2], mat=mat)
    lines = text.splitlines()
    parts = {int(l.split()[1]): float(l.split()[2]) for l in lines if l.startswith("particle")}
    assert parts[3] == pytest.approx(math.pi * 0.004 ** 2 * 2650)
    assert parts[1] == pytest.approx(math.pi * 0.0025 ** 2 * 440)
    contacts = [l.split() for l in lines if l.startswith("contact")]
    assert [(c[1], c[2]) for c in contacts] == [("3", "4")]
    assert float(contacts[0][3]) == mat["kn_ss"] and float(contacts[0][4]) == mat["kt_ss"]
    # damping ratio of equal disks of the materials' representative size d_rep scales as sqrt(m_eff)
    meff = 0.5 * parts[3]
    meff_rep = 0.5 * math.pi * 0.25 * mat["d_rep"] ** 2 * mat["rho_soil"]
    assert float(contacts[0][5]) == pytest.approx(mat["beta_ss"] * math.sqrt(meff / meff_rep))
    bonds = [l.split() for l in lines if l.startswith("bond")]
    assert len(bonds) == 2 and float(bonds[0][3]) == pytest.approx(mat["pb_kn"] * 0.005)
    walls = [l.split() for l in lines if l.startswith("wall")]
    assert [w[1] for w in walls] == ["1"] and float(walls[0][2]) == mat["kn_bw"]

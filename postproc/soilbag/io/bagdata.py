"""Particle sets for bag tests and benchmarks: bag outlines, a lattice of soil
inside, and LIGGGHTS data files with velocities, spins and stock bonds.

The paper's sample itself (soil grown to a target porosity) comes from
``soilbag.io.generator``; this module writes the simpler scenes that the tests and
benchmarks of ``fix bag/chain`` need: particles with initial velocities and
spins, and (``atom_style hybrid granular molecular``) a ``Bonds`` section for
the comparison with LIGGGHTS' ``bond_style harmonic``.  ``fix insert`` refuses
2D, so 2D decks read their particles from such files.
"""
from __future__ import annotations

import math
import os
from typing import Iterable, Sequence

import numpy as np

from ..model.geometry import Stadium


def outline(n: int, stadium: Stadium) -> np.ndarray:
    """n points (n x 2) evenly spaced in arc length on the stadium, in the order of
    ``Stadium.point`` (counterclockwise from the middle of the bottom side)."""
    return np.array([stadium.point(k * stadium.perimeter / n) for k in range(n)])


def hex_fill(stadium: Stadium, spacing: float, margin: float) -> np.ndarray:
    """Centres of a hexagonal lattice of the given spacing inside the stadium, at
    least `margin` from its outline."""
    r0, half = stadium.r0, 0.5 * stadium.l0
    rows = np.arange(-r0, r0 + 1e-12, spacing * math.sqrt(3) / 2)
    pts = []
    for j, y in enumerate(rows):
        xs = np.arange(-half - r0, half + r0 + 1e-12, spacing) + (0.5 * spacing if j % 2 else 0.0)
        pts.extend((stadium.xc + x, stadium.yc + y) for x in xs)
    p = np.array(pts)
    return p[stadium.contains(p[:, 0], p[:, 1], margin)]


def write_data(path: str | os.PathLike, x: np.ndarray, diameter: float | Sequence[float],
               density: float | Sequence[float], box: Sequence[Sequence[float]],
               types: Iterable[int] | None = None, velocities: np.ndarray | None = None,
               omegas: np.ndarray | None = None, bonds: Sequence[tuple[int, int]] | None = None,
               ntypes: int | None = None, title: str = "soilbag particles") -> None:
    """A LIGGGHTS data file for ``atom_style granular`` (no bonds) or
    ``atom_style hybrid granular molecular`` (with ``bonds``: pairs of 1-based
    atom IDs, all of bond type 1).  ``x``: m x 2 or m x 3 positions (z = 0 in
    2D); ``box``: ((xlo, xhi), (ylo, yhi), (zlo, zhi)); ``velocities``: m x 2/3;
    ``omegas``: m (about z) or m x 3.  Atom IDs are 1..m in the order given.
    In 2D, ``read_data`` gives granular atoms the disk mass pi r^2 rho, but
    hybrid granular molecular atoms the sphere mass: re-set it in such decks
    with ``set group all density ...`` after ``read_data``."""
    x = np.asarray(x, dtype=float)
    m = len(x)
    pos = np.zeros((m, 3))
    pos[:, : x.shape[1]] = x
    diam = np.broadcast_to(np.asarray(diameter, dtype=float), (m,))
    dens = np.broadcast_to(np.asarray(density, dtype=float), (m,))
    typ = np.ones(m, dtype=int) if types is None else np.asarray(list(types), dtype=int)
    nt = ntypes or int(typ.max())
    vel = np.zeros((m, 3))
    if velocities is not None:
        v = np.asarray(velocities, dtype=float)
        vel[:, : v.shape[1]] = v
    om = np.zeros((m, 3))
    if omegas is not None:
        w = np.asarray(omegas, dtype=float)
        if w.ndim == 1:
            om[:, 2] = w
        else:
            om[:, :] = w
    lines = [title, "", f"{m} atoms"]
    if bonds is not None:
        lines.append(f"{len(bonds)} bonds")
    lines.append(f"{nt} atom types")
    if bonds is not None:
        lines.append("1 bond types")
    lines += ["", f"{box[0][0]!r} {box[0][1]!r} xlo xhi", f"{box[1][0]!r} {box[1][1]!r} ylo yhi",
              f"{box[2][0]!r} {box[2][1]!r} zlo zhi", "", "Atoms", ""]
    for i in range(m):
        p = " ".join(repr(float(c)) for c in pos[i])
        if bonds is None:
            lines.append(f"{i + 1} {typ[i]} {diam[i]!r} {dens[i]!r} {p}")
        else:
            lines.append(f"{i + 1} {typ[i]} {p} {diam[i]!r} {dens[i]!r} 1")
    lines += ["", "Velocities", ""]
    for i in range(m):
        lines.append(f"{i + 1} " + " ".join(repr(float(c)) for c in (*vel[i], *om[i])))
    if bonds is not None:
        lines += ["", "Bonds", ""]
        lines += [f"{k + 1} 1 {a} {b}" for k, (a, b) in enumerate(bonds)]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")

"""Exact critical time step of a 2D disk scene, linearised: an independent
check of ``fix timestep/critical``.

The scene's springs (granular contacts, plate contacts, parallel bonds) are
assembled into the stiffness matrix K over the degrees of freedom x, y, theta of
every disk; velocity Verlet is stable while dt < 2 / sqrt(lambda_max) with
lambda_max the largest eigenvalue of M^-1/2 K M^-1/2 (M: masses and the disks'
moments of inertia m r^2 / 2, as ``fix nve/sphere``).  The fix bounds the same
eigenvalue from above by block Gershgorin rows; here it is computed exactly
(dense symmetric eigensolver), so the fix's estimate must not exceed this limit.

Links (each a spring set between two disks or a disk and a plate):
* contact: normal kn along the line of centres, tangential kt at the contact
  point, lever arms li, lj from the centres;
* bond: normal kn A, shear ks A at the bond centre (lever arms la, lb), bending
  kn I on the relative rotation;
* wall: normal kn along the plate normal, tangential kt at lever arm l.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass
class Link:
    i: int
    j: int                 # -1 for a wall
    kn: float
    ks: float
    li: float
    lj: float = 0.0
    kb: float = 0.0        # bending stiffness on the relative rotation (bonds)
    normal: tuple[float, float] | None = None   # walls: unit normal into the particle's side


def stiffness(x: np.ndarray, y: np.ndarray, links: list[Link]) -> np.ndarray:
    """K over the DOFs (x, y, theta) of every disk (3n x 3n)."""
    n = len(x)
    k = np.zeros((3 * n, 3 * n))
    for ln in links:
        if ln.j < 0:  # from the particle towards the plate
            nx, ny = -ln.normal[0], -ln.normal[1]
        else:
            dx, dy = x[ln.j] - x[ln.i], y[ln.j] - y[ln.i]
            d = math.hypot(dx, dy)
            nx, ny = dx / d, dy / d
        tx, ty = -ny, nx
        # relative displacement of B against A: normal (uB - uA).n, slip (uB - uA).t - lA thA - lB thB
        idx = [3 * ln.i, 3 * ln.i + 1, 3 * ln.i + 2]
        gn, gt, gb = [-nx, -ny, 0.0], [-tx, -ty, -ln.li], [0.0, 0.0, -1.0]
        if ln.j >= 0:
            idx += [3 * ln.j, 3 * ln.j + 1, 3 * ln.j + 2]
            gn += [nx, ny, 0.0]
            gt += [tx, ty, -ln.lj]
            gb += [0.0, 0.0, 1.0]
        gn, gt, gb = np.array(gn), np.array(gt), np.array(gb)
        k[np.ix_(idx, idx)] += ln.kn * np.outer(gn, gn) + ln.ks * np.outer(gt, gt) + ln.kb * np.outer(gb, gb)
    return k


def critical_timestep(k: np.ndarray, mass: np.ndarray, radius: np.ndarray) -> float:
    """2 / sqrt(lambda_max(M^-1/2 K M^-1/2)) with disk inertia m r^2 / 2."""
    m = np.repeat(mass, 3).astype(float)
    m[2::3] = 0.5 * mass * radius ** 2
    s = 1.0 / np.sqrt(m)
    lam = np.linalg.eigvalsh(k * np.outer(s, s))[-1]
    return 2.0 / math.sqrt(lam) if lam > 0 else math.inf


def contact_links(x, y, r, types, kn, kt, reach: float) -> list[Link]:
    """Disk pairs whose gap is below `reach`, with kn[ti][tj], kt[ti][tj] (1-based
    types; the fix's rule, lever arms = radii)."""
    out = []
    n = len(x)
    for i in range(n):
        d = np.hypot(x[i + 1:] - x[i], y[i + 1:] - y[i]) - r[i] - r[i + 1:]
        for j in np.nonzero(d < reach)[0] + i + 1:
            a, b = types[i], types[j]
            if kn[a][b] > 0 or kt[a][b] > 0:
                out.append(Link(i, int(j), kn[a][b], kt[a][b], r[i], r[j]))
    return out


def bond_links(x, y, r, pairs, kn: float, ks: float, thickness: float = 1.0) -> list[Link]:
    """Parallel bonds (2D): A = 2 R t, I = 2/3 R^3 t with R = min(rA, rB); the shear
    spring at the bond centre (middle of the gap)."""
    out = []
    for i, j in pairs:
        rb = min(r[i], r[j])
        area, inertia = 2 * rb * thickness, 2.0 / 3.0 * rb ** 3 * thickness
        d = math.hypot(x[j] - x[i], y[j] - y[i])
        half_gap = 0.5 * (d - r[i] - r[j])
        out.append(Link(i, j, kn * area, ks * area, r[i] + half_gap, r[j] + half_gap, kb=kn * inertia))
    return out


def wall_links(y, r, types, position: float, above: bool, kn, kt, reach: float) -> list[Link]:
    """A horizontal plate at y = position with the particles above (or below) it:
    kn[t], kt[t] per type, lever arm = radius."""
    out = []
    sign = 1.0 if above else -1.0
    for i in range(len(y)):
        if sign * (y[i] - position) - r[i] < reach:
            out.append(Link(i, -1, kn[types[i]], kt[types[i]], r[i], normal=(0.0, sign)))
    return out

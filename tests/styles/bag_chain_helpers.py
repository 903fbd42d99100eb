"""Particles and readers shared by the fix bag/chain tests."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from soilbag.bagdata import stadium, write_data
from soilbag.readers import read_dump, read_thermo

# The paper's bag particles (physics.md section 4)
R = 0.0025
D = 2 * R
RHO = 440.0
SPACING = 0.00508
KN, KS = 1e8, 1e7
AREA = 2 * R          # bond area per metre of thickness
INERTIA = 2 / 3 * R ** 3
MASS = math.pi * R * R * RHO
DISK_INERTIA = 0.5 * MASS * R * R
BOX2D = ((-0.3, 0.3), (-0.15, 0.15), (-0.0025, 0.0025))

LOCAL = ["bond", "chain", "id1", "id2", "x", "y", "z", "angle", "r", "T", "Fs", "M", "broken"]


def two_disks(path: Path, offset=(SPACING, 0.0, 0.0), v2=(0.0, 0.0, 0.0), w2=(0.0, 0.0, 0.0),
              box=BOX2D, r=R, origin=(0.0, 0.0, 0.0)) -> Path:
    x = np.array([origin, np.add(origin, offset)])
    write_data(path, x, 2 * r, RHO, box, velocities=np.array([(0, 0, 0), v2]),
               omegas=np.array([(0, 0, 0), w2]))
    return path


def straight_chain(path: Path, n: int, spacing: float = SPACING, velocities=None, omegas=None,
                   box=BOX2D, x0: float = 0.0, bonds: bool = False) -> Path:
    x = np.column_stack([x0 + spacing * np.arange(n), np.zeros(n)])
    write_data(path, x, D, RHO, box, velocities=velocities, omegas=omegas,
               bonds=[(k + 1, k + 2) for k in range(n - 1)] if bonds else None)
    return path


def local_frames(folder: Path, name: str = "bonds.dump"):
    """Per-bond rows of every dumped step, sorted by bond index, with named columns."""
    out = []
    for fr in read_dump(folder / name):
        cols = [fr.columns[k] for k in fr.columns]
        data = np.column_stack(cols) if cols else np.zeros((0, len(LOCAL)))
        data = data[np.argsort(data[:, 0])]
        out.append((fr.step, {k: data[:, j] for j, k in enumerate(LOCAL)}))
    return out


def thermo_blocks(folder: Path):
    return read_thermo(folder / "log.liggghts")

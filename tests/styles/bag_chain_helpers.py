"""Particles and readers shared by the fix bag/chain tests."""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from soilbag.io.bagdata import hex_fill, outline, write_data
from soilbag.model.geometry import Stadium
from soilbag.io.readers import read_dump, read_thermo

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

LIBDIR = Path(__file__).resolve().parents[2] / "decks" / "lib"

LOCAL = ["bond", "chain", "id1", "id2", "x", "y", "z", "angle", "r", "T", "Fs", "M", "broken"]


def two_disks(path: Path, offset=(SPACING, 0.0, 0.0), v2=(0.0, 0.0, 0.0), w2=(0.0, 0.0, 0.0),
              box=BOX2D, origin=(0.0, 0.0, 0.0)) -> Path:
    """Two bag disks, atom 2 at `offset` from atom 1 with velocity v2 and spin w2."""
    x = np.array([origin, np.add(origin, offset)])
    write_data(path, x, D, RHO, box, velocities=np.array([(0, 0, 0), v2]),
               omegas=np.array([(0, 0, 0), w2]))
    return path


def straight_chain(path: Path, n: int, spacing: float = SPACING, velocities=None, omegas=None,
                   box=BOX2D, x0: float = 0.0) -> Path:
    """n bag disks in a row along x from x0, IDs 1..n."""
    x = np.column_stack([x0 + spacing * np.arange(n), np.zeros(n)])
    write_data(path, x, D, RHO, box, velocities=velocities, omegas=omegas)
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
    """The thermo blocks of the run in `folder`, in either engine (log.lammps or
    log.liggghts), with LIGGGHTS' column names: LAMMPS keeps the f_/c_/v_
    prefixes ("f_bag[14]"), LIGGGHTS drops them ("bag[14]")."""
    lammps = folder / "log.lammps"
    blocks = read_thermo(lammps if lammps.is_file() else folder / "log.liggghts")
    strip = re.compile(r"^[fcv]_")
    return [{strip.sub("", k): v for k, v in b.items()} for b in blocks]


def bag_data(path: Path, drift: float = 2.0, seed: int = 1, soil: bool = False) -> Path:
    """The paper's bag (180 disks on the stadium B = 0.4, H = 0.1, type 1)
    with an outward push, random velocities and spins, and a drift along x that
    carries atoms across the rank boundary at x = 0; with `soil`, 9 mm disks
    (type 2, rho = 2650) on a hexagonal lattice inside, thrown at random."""
    bag = Stadium(0.40, 0.10)
    x = outline(180, bag)
    gen = np.random.default_rng(seed)
    outward = x / np.linalg.norm(x, axis=1)[:, None]
    v = 0.05 * outward + 0.02 * gen.uniform(-1, 1, (180, 2)) + np.array([drift, 0.0])
    w = 5.0 * gen.uniform(-1, 1, 180)
    diam, dens, types = [D] * 180, [RHO] * 180, [1] * 180
    if soil:
        s = hex_fill(bag, 0.0093, R + 0.0045 + 0.0005)
        x = np.vstack([x, s])
        v = np.vstack([v, 0.5 * gen.uniform(-1, 1, (len(s), 2)) + np.array([drift, 0.0])])
        w = np.concatenate([w, np.zeros(len(s))])
        diam += [0.009] * len(s)
        dens += [2650.0] * len(s)
        types += [2] * len(s)
    write_data(path, x, diam, dens, BOX2D, types=types, velocities=v, omegas=w, ntypes=2)
    return path


def final_state(folder: Path, name: str = "final.dump"):
    """The last frame of a dump, sorted by atom ID."""
    return read_dump(folder / name)[-1].sorted_by("id")

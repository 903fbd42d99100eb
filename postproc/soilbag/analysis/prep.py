"""Checks of a prepared soilbag sample (decks/sample_prep): porosity in the bag,
coordination number, fabric anisotropy of the soil contacts, force ratio,
soil pressure, and that every soil disk is inside the bag."""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..io.readers import read_dump
from ..model.geometry import Stadium


@dataclass
class PrepSummary:
    porosity: float          # 1 - soil disk area / bag inner area
    coordination: float      # 2 x soil-soil contacts / soil disks
    fabric: np.ndarray       # 2x2 fabric tensor of soil-soil contact normals, mean(n n)
    anisotropy: float        # (F_xx - F_yy) / ((F_xx + F_yy) / 2)
    size_factor: float       # final soil diameters / generator diameters
    p_soil: float            # Pa
    force_ratio: float
    steps: int
    outside: int             # soil disks whose centre is outside the polygon of the bag particles (leaked)
    d_min: float             # final soil diameters, m
    d_max: float
    n_soil: int = 0
    n_bag: int = 0
    anisotropy_interior: float = float("nan")   # the same, contacts farther than d_max from the bag

    def table(self) -> str:
        rows = [("porosity (2D) [-]", f"{self.porosity:.4f}"),
                ("coordination number, soil-soil [-]", f"{self.coordination:.2f}"),
                ("fabric F_xx, F_yy [-]", f"{self.fabric[0, 0]:.4f}, {self.fabric[1, 1]:.4f}"),
                ("fabric anisotropy (F_xx-F_yy)/mean [-]", f"{self.anisotropy:+.2%}"),
                ("the same, contacts farther than d_max from the bag [-]", f"{self.anisotropy_interior:+.2%}"),
                ("soil diameters [mm]", f"{1e3 * self.d_min:.2f} - {1e3 * self.d_max:.2f}"),
                ("soil size factor at the end (final / generated) [-]", f"{self.size_factor:.6f}"),
                ("mean soil pressure [Pa]", f"{self.p_soil:.0f}"),
                ("force ratio [-]", f"{self.force_ratio:.2e}"),
                ("steps", f"{self.steps}"),
                ("soil disks outside the bag", f"{self.outside}")]
        return "| quantity | value |\n|---|---|\n" + "\n".join(f"| {a} | {b} |" for a, b in rows) + "\n"


def fabric_tensor(x1, y1, x2, y2) -> np.ndarray:
    dx, dy = np.asarray(x2) - x1, np.asarray(y2) - y1
    n = np.hypot(dx, dy)
    nx, ny = dx / n, dy / n
    return np.array([[np.mean(nx * nx), np.mean(nx * ny)], [np.mean(nx * ny), np.mean(ny * ny)]])


def leaked(x, y, bag_x, bag_y) -> np.ndarray:
    """True for the points (soil centres) outside the polygon of the bag particle
    centres (given in chain order)."""
    from matplotlib.path import Path as Polygon
    poly = Polygon(np.column_stack([bag_x, bag_y]))
    return ~poly.contains_points(np.column_stack([x, y]))


def summarize(folder: str | Path, B: float = 0.40, H: float = 0.10, d_bag: float = 0.005,
              xc: float = 0.0, yc: float = 0.0, nbags: int | None = None) -> PrepSummary:
    """Checks of a sample of one bag or a stack of `nbags` touching bags (centres
    at yc + k (H + d_bag), as soilbag.io.generator stacks them; read from the
    folder's bag.chains when not given).  The bag particles are the type-1 atoms
    in ID order, bag by bag with equal counts; a soil disk is inside when its
    centre is inside the polygon of some bag's particle centres."""
    folder = Path(folder)
    if nbags is None:
        nbags = 1
        chains = folder / "bag.chains"
        if chains.exists():
            m = re.search(r"variable\s+nbags\s+index\s+(\d+)", chains.read_text())
            nbags = int(m.group(1)) if m else 1
    atoms = read_dump(folder / "prep_atoms.dump")[-1]
    contacts = read_dump(folder / "prep_contacts.dump")[-1]
    state = np.loadtxt(folder / "prep_state.txt", ndmin=1)
    soil = atoms["type"] == 2
    inners = [Stadium(B, H, xc, yc + k * (H + d_bag)).inset(0.5 * d_bag) for k in range(nbags)]
    r = atoms["radius"][soil]
    porosity = 1 - np.sum(np.pi * r ** 2) / sum(i.area for i in inners)
    x1, y1, x2, y2 = (contacts[f"c_pgl[{k}]"] for k in (1, 2, 4, 5))
    F = fabric_tensor(x1, y1, x2, y2)
    aniso = (F[0, 0] - F[1, 1]) / (0.5 * (F[0, 0] + F[1, 1]))
    # interior: contact midpoints more than one largest diameter inside a bag's inner boundary
    core = np.zeros(len(x1), bool)
    for inner in inners:
        if inner.height > 4 * r.max():
            core |= inner.inset(2 * r.max()).contains(0.5 * (x1 + x2), 0.5 * (y1 + y2), 0.0)
    Fi = fabric_tensor(x1[core], y1[core], x2[core], y2[core]) if core.sum() > 10 else np.full((2, 2), np.nan)
    aniso_i = (Fi[0, 0] - Fi[1, 1]) / (0.5 * (Fi[0, 0] + Fi[1, 1]))
    order = np.argsort(atoms["id"])
    bag = order[atoms["type"][order] == 1]
    inside = np.zeros(int(soil.sum()), bool)
    for part in np.array_split(bag, nbags):
        inside |= ~leaked(atoms["x"][soil], atoms["y"][soil], atoms["x"][part], atoms["y"][part])
    return PrepSummary(porosity, 2 * len(contacts["c_pgl[1]"]) / soil.sum(), F, aniso, float(state[0]),
                       float(state[1]), float(state[2]), int(state[3]), int(np.sum(~inside)),
                       2 * r.min(), 2 * r.max(), int(soil.sum()), int((atoms["type"] == 1).sum()), float(aniso_i))

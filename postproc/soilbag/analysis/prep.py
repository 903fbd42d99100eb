"""Checks of a prepared soilbag sample (decks/sample_prep): porosity in the bag,
coordination number, fabric anisotropy of the soil contacts, force ratio,
soil pressure, and that every soil disk is inside the bag."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..io.readers import read_dump
from ..io.scene import Scene
from ..io.scene import load as load_scene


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
    T_mean: float = float("nan")                # N/m, mean bag tension at the end
    leak_outside: int = -1                      # fix bag/chain's count at its last check (-1: not in the outputs)
    leak_stretched: int = -1                    # bonds beyond the leak limit at the last check
    strain_max: float = float("nan")            # largest bond strain at the last check
    leak_events: list = field(default_factory=list)   # prep_leaks.txt (soilbag.analysis.cyclic.read_leak_events)
    folder: Path | None = None

    @property
    def leaked(self) -> bool:
        return self.outside > 0 or self.leak_outside > 0 or self.leak_stretched > 0 or bool(self.leak_events)

    def rows(self) -> list[tuple[str, str, str, float]]:
        """(key, label with unit, text, value) of every quantity: the table and the summary file."""
        na = "not in the outputs"
        return [("porosity[-]", "porosity (2D) [-]", f"{self.porosity:.4f}", self.porosity),
                ("coordination[-]", "coordination number, soil-soil [-]", f"{self.coordination:.2f}",
                 self.coordination),
                ("fabric_xx[-]", "fabric F_xx [-]", f"{self.fabric[0, 0]:.4f}", float(self.fabric[0, 0])),
                ("fabric_yy[-]", "fabric F_yy [-]", f"{self.fabric[1, 1]:.4f}", float(self.fabric[1, 1])),
                ("anisotropy[-]", "fabric anisotropy (F_xx-F_yy)/mean [-]", f"{self.anisotropy:+.2%}",
                 self.anisotropy),
                ("anisotropy_interior[-]", "the same, contacts farther than d_max from the bag [-]",
                 f"{self.anisotropy_interior:+.2%}", self.anisotropy_interior),
                ("d_min[m]", "smallest soil diameter [m]", f"{self.d_min:.5f}", self.d_min),
                ("d_max[m]", "largest soil diameter [m]", f"{self.d_max:.5f}", self.d_max),
                ("size_factor[-]", "soil size factor at the end (final / generated) [-]", f"{self.size_factor:.6f}",
                 self.size_factor),
                ("p_soil[Pa]", "mean soil pressure [Pa]", f"{self.p_soil:.0f}", self.p_soil),
                ("T_mean[N/m]", "mean bag tension [N/m]", f"{self.T_mean:.1f}", self.T_mean),
                ("force_ratio[-]", "force ratio [-]", f"{self.force_ratio:.2e}", self.force_ratio),
                ("steps[-]", "steps [-]", f"{self.steps}", self.steps),
                ("outside_polygon[-]", "soil disks outside the bag polygons at the end (from the dump) [-]",
                 f"{self.outside}", self.outside),
                ("outside[-]", "soil disks outside every bag, fix bag/chain's leak check at the end [-]",
                 f"{self.leak_outside}" if self.leak_outside >= 0 else na, self.leak_outside),
                ("stretched[-]", "bonds beyond the leak limit at the end [-]",
                 f"{self.leak_stretched}" if self.leak_stretched >= 0 else na, self.leak_stretched),
                ("strain_max[-]", "largest bond strain at the end [-]",
                 f"{self.strain_max:.4f}" if self.strain_max == self.strain_max else na, self.strain_max),
                ("leak_events[-]", "leak events during the preparation (prep_leaks.txt) [-]",
                 f"{len(self.leak_events)}", len(self.leak_events))]

    def table(self) -> str:
        return ("| quantity | value |\n|---|---|\n" +
                "\n".join(f"| {label} | {text} |" for _, label, text, _ in self.rows()) + "\n")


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


def summarize(folder: str | Path, scene: Scene | None = None) -> PrepSummary:
    """Checks of a prepared sample of one bag or a stack of bags (decks/sample_prep),
    the geometry from the folder's scene description (SceneError without one)
    unless given.  The bag particles are the type-1 atoms in ID order, bag by bag
    with equal counts; a soil disk is inside when its centre is inside the
    polygon of some bag's particle centres."""
    from .cyclic import read_leak_events
    folder = Path(folder)
    scene = scene or load_scene(folder)
    nbags = scene.nbags
    atoms = read_dump(folder / "prep_atoms.dump")[-1]
    contacts = read_dump(folder / "prep_contacts.dump")[-1]
    state = np.loadtxt(folder / "prep_state.txt", ndmin=1)
    soil = atoms["type"] == 2
    inners = [scene.inner(k) for k in range(nbags)]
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
    fix = state[5:8] if len(state) >= 8 else None     # older preparations wrote no leak columns
    return PrepSummary(porosity, 2 * len(contacts["c_pgl[1]"]) / soil.sum(), F, aniso, float(state[0]),
                       float(state[1]), float(state[2]), int(state[3]), int(np.sum(~inside)),
                       2 * r.min(), 2 * r.max(), int(soil.sum()), int((atoms["type"] == 1).sum()), float(aniso_i),
                       float(state[4]) if len(state) > 4 else float("nan"),
                       int(fix[0]) if fix is not None else -1, int(fix[1]) if fix is not None else -1,
                       float(fix[2]) if fix is not None else float("nan"),
                       read_leak_events(folder / "prep_leaks.txt"), folder)

"""Comparison of a cyclic soilbag run (decks/soilbag_cyclic) with the paper's
formulas, and the paper's qualitative findings (physics.md §8) as numbers.

Everything here reads the run's files and returns plain numbers and tables;
figures are in `figures.py`, the report in `report.py`.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..io.decks import deck_variables
from ..io.readers import read_dump, read_table
from ..io.scene import Scene, SceneError
from ..io.scene import load as load_scene
from ..model import formulas as f
from ..model.geometry import Stadium
from .metrics import CycleMetrics, peak_row, per_cycle

LOADING, HOLD_PEAK, UNLOADING = 2, 3, 4


@dataclass
class Geometry:
    """The bag of a run, from its scene description (soilbag.io.scene) and the
    bond stiffness the run used: every quantity Eqs. 4-16 need.  No defaults:
    the paper's bag is one scene among others."""
    B: float
    H: float
    d_bag: float
    n_bonds: int                # bonds per bag
    pb_kn: float                # N/m^3, the bonds' normal stiffness per unit area
    nbags: int = 1
    lam: float = 1.0            # bond radius multiplier (fix bag/chain's lambda; the decks keep 1)
    thickness: float = 1.0      # m
    pb_kn_source: str = "given"

    @classmethod
    def of(cls, scene: Scene, variables: dict | None) -> "Geometry":
        """The geometry of `scene` with pb_kn from the run's recorded variables;
        without a record, the default of the scene's materials include (said so
        in `pb_kn_source`: a -var pb_kn of an unrecorded run is not seen)."""
        if variables and "pb_kn" in variables:
            pb_kn, source = float(variables["pb_kn"]), "the run record"
        else:
            declared = deck_variables(Path(scene.materials))
            if "pb_kn" not in declared:
                raise SceneError(f"no pb_kn: the run has no record of its variables and the scene's materials "
                                 f"include {scene.materials} declares none")
            pb_kn = declared["pb_kn"]
            source = (f"the default of {Path(scene.materials).name} (the run has no record of its variables: a "
                      "-var pb_kn would not be seen; run decks through `python3 -m soilbag deck`)")
        return cls(scene.B, scene.H, scene.d_bag, scene.n_bonds, pb_kn, scene.nbags, pb_kn_source=source)

    @property
    def stadium(self) -> Stadium:
        """The generated centreline (Eqs. 8-9): r0 = H/2, l0 = B - H."""
        return Stadium(self.B, self.H)

    @property
    def r0(self) -> float:
        return self.stadium.r0

    @property
    def l0(self) -> float:
        return self.stadium.l0

    @property
    def area0(self) -> float:
        """S0 of one bag (Eq. 9)."""
        return f.area0(self.r0, self.l0)

    @property
    def k_bag(self) -> float:
        """Eq. 15's bag stiffness: kbar_n Abar / n, Abar = 2 lambda R t (N/m per metre)."""
        return f.chain_stiffness(self.pb_kn * 2 * self.lam * 0.5 * self.d_bag * self.thickness, self.n_bonds)


# Columns of tables written before forces per metre were labelled N/m (and energies J/m)
LEGACY_COLUMNS = {"target[N]": "target[N/m]", "F_top[N]": "F_top[N/m]", "F_floor[N]": "F_floor[N/m]",
                  "T_mean[N]": "T_mean[N/m]", "T_min[N]": "T_min[N/m]", "T_max[N]": "T_max[N/m]",
                  "E_kin[J]": "E_kin[J/m]", "E_diss[J]": "E_diss[J/m]"}


def read_run_table(path: Path) -> dict[str, np.ndarray]:
    """read_table with the legacy labels of forces and energies per metre renamed."""
    return {LEGACY_COLUMNS.get(k, k): v for k, v in read_table(path, one_row_per_step=True).items()}


def run_record(folder: Path, deck: str = "soilbag_cyclic") -> dict | None:
    """The run record the runner wrote (run_<deck>.json), or None."""
    p = Path(folder) / f"run_{deck}.json"
    return json.loads(p.read_text()) if p.exists() else None


@dataclass
class Leaks:
    """Soil outside the bag and over-stretched bonds in a run's outputs: the
    table's columns (at every output row) and the leak events (fix bag/chain's
    leak_file: one record per particle or bond, at its first detection)."""
    outside_max: int                 # largest number of soil disks outside every bag at one output
    outside_end: int                 # at the last output
    stretched_max: int               # bonds beyond the leak limit
    strain_max: float                # largest bond strain over the run [-]
    events: list[dict]               # {step, kind, id, id1, id2, x, y, strain, limit, t, cycle, phase}
    recorded: bool                   # the outputs carry the leak columns

    @property
    def particles(self) -> list[dict]:
        return [e for e in self.events if e["kind"] == 1]

    @property
    def bonds(self) -> list[dict]:
        return [e for e in self.events if e["kind"] == 2]

    @property
    def any(self) -> bool:
        return self.outside_max > 0 or self.stretched_max > 0 or bool(self.events)


def read_leak_events(path: Path) -> list[dict]:
    if not path.exists():
        return []
    tab = read_table(path)
    keys = {"step[-]": "step", "kind[-]": "kind", "id[-]": "id", "id1[-]": "id1", "id2[-]": "id2", "x[m]": "x",
            "y[m]": "y", "strain[-]": "strain", "limit[-]": "limit"}
    n = len(tab["step[-]"])
    out = []
    for i in range(n):
        e = {v: float(tab[k][i]) for k, v in keys.items()}
        for k in ("step", "kind", "id", "id1", "id2"):
            e[k] = int(e[k])
        out.append(e)
    return out


@dataclass
class Run:
    """One cyclic run: its time series, snapshots, scene, record and leaks."""
    folder: Path
    data: dict[str, np.ndarray]
    geometry: Geometry
    scene: Scene | None = None
    record: dict | None = None
    snapshots: dict[int, dict] = field(default_factory=dict)
    leaks: Leaks | None = None

    @classmethod
    def load(cls, folder: str | Path, geometry: Geometry | None = None) -> "Run":
        """The run in `folder` (cyclic.txt of decks/soilbag_cyclic); the geometry
        from the folder's scene description (SceneError without one) unless
        given."""
        folder = Path(folder)
        table = folder / "cyclic.txt"
        if not table.exists():
            raise FileNotFoundError(f"{folder}: no cyclic.txt (the output of decks/soilbag_cyclic)")
        rec = run_record(folder)
        sc = load_scene(folder) if geometry is None else None
        geo = geometry or Geometry.of(sc, rec.get("variables") if rec else None)
        run = cls(folder, read_run_table(table), geo, sc, rec)
        snaps = folder / "snapshots.txt"
        if snaps.exists() and snaps.read_text().strip().count("\n") >= 1:
            s = read_run_table(snaps)
            for k, t, target, sig, eps in zip(s["snapshot[-]"], s["t[s]"], s["target[N/m]"], s["sigma_plate[Pa]"],
                                              s["strain[-]"]):
                run.snapshots[int(k)] = {"t": t, "target": target, "sigma": sig, "strain": eps}
        run.leaks = run._leaks()
        return run

    def _leaks(self) -> Leaks:
        d = self.data
        recorded = "outside[-]" in d
        events = read_leak_events(self.folder / "leaks.txt")
        steps = d["step[-]"]
        for e in events:
            i = int(np.clip(np.searchsorted(steps, e["step"]), 0, len(steps) - 1))
            e.update(t=float(d["t[s]"][i]), cycle=int(self.cycle[i]), phase=int(self.phase[i]))
        if not recorded:
            return Leaks(0, 0, 0, float("nan"), events, False)
        return Leaks(int(d["outside[-]"].max()), int(d["outside[-]"][-1]), int(d["stretched[-]"].max()),
                     float(d["strain_max[-]"].max()), events, True)

    @property
    def variables(self) -> dict:
        """The deck variables the run used (its record), {} when not recorded."""
        return dict(self.record.get("variables", {})) if self.record else {}

    @property
    def label(self) -> str:
        return self.folder.name

    def __getitem__(self, key: str) -> np.ndarray:
        return self.data[key]

    @property
    def strain(self) -> np.ndarray:
        return self.data["strain[-]"]

    @property
    def stress(self) -> np.ndarray:
        return self.data["sigma_plate[Pa]"]

    @property
    def tension(self) -> np.ndarray:
        return self.data["T_mean[N/m]"]

    @property
    def area_per_bag(self) -> np.ndarray:
        """The enclosed area of one bag (the fix sums over the bags of a stack)."""
        return self.data["area[m^2]"] / self.geometry.nbags

    @property
    def cycle(self) -> np.ndarray:
        return self.data["cycle[-]"].astype(int)

    @property
    def phase(self) -> np.ndarray:
        return self.data["phase[-]"].astype(int)

    @property
    def peak_target(self) -> float:
        """The load program's largest target force [N/m]."""
        return float(self.data["target[N/m]"].max())

    def loading(self, cycle: int | None = None) -> np.ndarray:
        m = self.phase == LOADING
        return m if cycle is None else m & (self.cycle == cycle)

    def peaks(self) -> list[int]:
        """Row index of each cycle's peak: the end of the hold at the peak when the
        cycle has one, else the row of the largest plate stress (metrics.peak_row)."""
        out = []
        for c in sorted(set(self.cycle[self.cycle > 0])):
            idx = np.nonzero((self.cycle == c) & np.isin(self.phase, (LOADING, HOLD_PEAK, UNLOADING)))[0]
            if len(idx):
                out.append(int(idx[peak_row(self.stress, self.phase, idx)]))
        return out

    def domain_stress(self, which: str = "mean") -> tuple[np.ndarray, np.ndarray]:
        """(sxx, syy) of the domains: 'L', 'M', 'R' or their mean."""
        if which == "mean":
            sxx = np.mean([self.data[f"sxx_{d}[Pa]"] for d in "LMR"], axis=0)
            syy = np.mean([self.data[f"syy_{d}[Pa]"] for d in "LMR"], axis=0)
            return sxx, syy
        return self.data[f"sxx_{which}[Pa]"], self.data[f"syy_{which}[Pa]"]

    def snapshot(self, k: int) -> tuple[dict, dict, dict]:
        """(contacts, atoms, bonds) columns of snapshot k."""
        c = read_dump(self.folder / f"snap_{k}_contacts.dump")[-1].columns
        a = read_dump(self.folder / f"snap_{k}_atoms.dump")[-1].sorted_by("id").columns
        b = read_dump(self.folder / f"snap_{k}_bonds.dump")[-1].columns
        return c, a, b


# --- tension against strain (Eqs. 14-15, Fig. 7) ------------------------------------

def tension_prediction(run: Run, eps: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """DEM tension with Eq. 15 on Eq. 14 (constant area) and on the measured area."""
    g = run.geometry
    e = run.strain if eps is None else eps
    constant = f.tension(e, g.r0, g.l0, g.k_bag)
    measured = g.k_bag * f.elongation_measured_area(e, g.r0, g.l0, run.area_per_bag)
    return {"constant_area": constant, "measured_area": measured}


@dataclass
class TensionComparison:
    cycle: int
    strain: float
    T_dem: float
    T_eq15: float           # constant area
    T_eq15_area: float      # measured area
    area_change: float      # (S - S0)/S0 at the peak, S0 of the generated stadium (Eq. 9), per bag
    T_start: float          # DEM tension at the start of the test (from the preparation)

    @property
    def ratio(self) -> float:
        return self.T_eq15 / self.T_dem

    @property
    def ratio_gained(self) -> float:
        """Eq. 15 against the tension the DEM gained since the start (T - T_start):
        the formula assumes a bag without tension at eps = 0."""
        return self.T_eq15 / (self.T_dem - self.T_start)

    @property
    def ratio_area(self) -> float:
        return self.T_eq15_area / self.T_dem


def tension_at_peaks(run: Run) -> list[TensionComparison]:
    pred = tension_prediction(run)
    s0 = run.geometry.area0
    out = []
    for i in run.peaks():
        out.append(TensionComparison(int(run.cycle[i]), float(run.strain[i]), float(run.tension[i]),
                                     float(pred["constant_area"][i]), float(pred["measured_area"][i]),
                                     float(run.area_per_bag[i] / s0 - 1), float(run.tension[0])))
    return out


@dataclass
class Nonlinearity:
    slope_small: float      # dT/deps, first loading, strains below eps_split [N/m]
    slope_large: float      # dT/deps, first loading, strains above 2 eps_split
    r2_linear: float        # R^2 of a straight line over the whole first loading
    eps_split: float

    @property
    def slope_ratio(self) -> float:
        return self.slope_large / self.slope_small


def tension_nonlinearity(run: Run, eps_split: float | None = None) -> Nonlinearity:
    """How far T(eps) of the first loading is from a straight line: the slopes
    of straight fits at small and at large strain, and R^2 of one line."""
    m = run.loading(1)
    e, T = run.strain[m], run.tension[m]
    if eps_split is None:
        eps_split = e.min() + 0.25 * (e.max() - e.min())
    lo = e <= eps_split
    hi = e >= e.min() + 0.6 * (e.max() - e.min())
    s_lo = np.polyfit(e[lo], T[lo], 1)[0]
    s_hi = np.polyfit(e[hi], T[hi], 1)[0]
    fit = np.polyval(np.polyfit(e, T, 1), e)
    r2 = 1 - np.sum((T - fit) ** 2) / np.sum((T - T.mean()) ** 2)
    return Nonlinearity(float(s_lo), float(s_hi), float(r2), float(eps_split))


# --- stresses of the wrapped soil (Eq. 4, Fig. 8) ---------------------------------------

def eq4_stress(run: Run) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 4 with the plate stress (sigma1), sigma3 = 0 (no lateral stress on the
    bag), the DEM mean tension and the bag's current width and height (extents of
    its particle centres)."""
    return f.soil_stress(run.stress, 0.0, run.tension, run["width[m]"], run["height[m]"])


@dataclass
class StressComparison:
    cycle: int
    sigma_plate: float
    sxx_calc: float
    syy_calc: float
    sxx_meas: float          # mean of the three domains
    syy_meas: float
    sxx_mid: float
    syy_mid: float

    @property
    def dxx(self) -> float:
        return self.sxx_meas / self.sxx_calc - 1

    @property
    def dyy(self) -> float:
        return self.syy_meas / self.syy_calc - 1


def stresses_at_peaks(run: Run, window: int = 2) -> list[StressComparison]:
    """Eq. 4 against the measured domain stresses at each peak, both averaged over
    the `window` output rows either side of it (the small domains are noisy)."""
    sxx_c, syy_c = eq4_stress(run)
    sxx_m, syy_m = run.domain_stress("mean")
    sxx_M, syy_M = run.domain_stress("M")
    out = []
    n = len(run.stress)
    for i in run.peaks():
        w = slice(max(0, i - window), min(n, i + window + 1))
        out.append(StressComparison(int(run.cycle[i]), float(run.stress[i]), float(np.mean(sxx_c[w])),
                                    float(np.mean(syy_c[w])), float(np.mean(sxx_m[w])), float(np.mean(syy_m[w])),
                                    float(np.mean(sxx_M[w])), float(np.mean(syy_M[w]))))
    return out


def domain_loading(run: Run, window: int = 2) -> list[tuple[int, float, float]]:
    """(cycle, p_middle, p_sides) at the peaks: mean stress (sxx + syy)/2 of the
    middle domain and of the mean of the two side domains."""
    out = []
    n = len(run.stress)
    for i in run.peaks():
        w = slice(max(0, i - window), min(n, i + window + 1))
        pm = 0.5 * np.mean(run["sxx_M[Pa]"][w] + run["syy_M[Pa]"][w])
        ps = 0.25 * np.mean(run["sxx_L[Pa]"][w] + run["syy_L[Pa]"][w] + run["sxx_R[Pa]"][w] + run["syy_R[Pa]"][w])
        out.append((int(run.cycle[i]), float(pm), float(ps)))
    return out


# --- strength (Eqs. 7, 16 and the Mohr-Coulomb strength) --------------------------------

@dataclass
class StrengthPrediction:
    cycle: int
    strain: float
    T: float                 # Eq. 15 tension at that strain (N/m)
    c_T: float               # Eq. 16 (Pa)
    sigma1f: float           # predicted uniaxial strength (Pa)
    sigma_applied: float     # the peak plate stress actually applied (Pa)
    c_T_dem: float           # Eq. 7 with the DEM tension and measured B, H


def strength_at_peaks(run: Run, phi_deg: float, c_s: float) -> list[StrengthPrediction]:
    g = run.geometry
    phi = math.radians(phi_deg)
    out = []
    for i in run.peaks():
        e = float(run.strain[i])
        B1, H1 = f.shape_dimensions(e, g.r0, g.l0)
        cT = float(f.tension_cohesion_strain(e, g.r0, g.l0, g.k_bag, B1, H1, phi))
        cT_dem = float(f.tension_cohesion(run.tension[i], run["width[m]"][i], run["height[m]"][i], phi))
        out.append(StrengthPrediction(int(run.cycle[i]), e, float(f.tension(e, g.r0, g.l0, g.k_bag)), cT,
                                      float(f.strength(0.0, c_s, cT, phi)), float(run.stress[i]), cT_dem))
    return out


# --- loops (Figs. 9, 12) ------------------------------------------------------------------

def cycles(run: Run) -> list[CycleMetrics]:
    return per_cycle(run.strain, run.stress, run.cycle, run.phase)


# --- snapshots (Figs. 5, 6) -------------------------------------------------------------

def strong_chain_orientation(contacts: dict) -> dict[str, float]:
    """Orientation of the strong force chains of a snapshot: contacts whose force
    exceeds the mean. Returns the fraction of strong contacts within 45 deg of the
    vertical, the force-weighted fabric anisotropy (F_yy - F_xx)/(F_yy + F_xx)
    of all contacts, and the strong fraction."""
    dx = contacts["c_cpl[4]"] - contacts["c_cpl[1]"]
    dy = contacts["c_cpl[5]"] - contacts["c_cpl[2]"]
    n = np.hypot(dx, dy)
    fmag = np.hypot(contacts["c_cpl[7]"], contacts["c_cpl[8]"])
    ok = n > 0
    nx, ny, fm = dx[ok] / n[ok], dy[ok] / n[ok], fmag[ok]
    strong = fm > fm.mean()
    vertical = np.abs(ny[strong]) > math.sqrt(0.5)
    wxx, wyy = np.sum(fm * nx * nx), np.sum(fm * ny * ny)
    return {"strong_vertical": float(np.mean(vertical)), "weighted_anisotropy": float((wyy - wxx) / (wyy + wxx)),
            "strong_fraction": float(np.mean(strong)), "contacts": int(ok.sum())}


def tension_distribution(bonds: dict) -> dict[str, float]:
    """Mean bond tension on the flat top and bottom of the bag and on its rounded
    ends (paper Fig. 5b). A bond is on the top or bottom when its midpoint lies
    over the straight part: |x - x_centre| <= (width - height)/2, with width and
    height the extents of the bond midpoints."""
    x, y, T = bonds["f_bag[5]"], bonds["f_bag[6]"], bonds["f_bag[10]"]
    w, h = x.max() - x.min(), y.max() - y.min()
    xc = 0.5 * (x.max() + x.min())
    flat = np.abs(x - xc) <= 0.5 * max(w - h, 0.0)
    return {"T_top_bottom": float(T[flat].mean()), "T_ends": float(T[~flat].mean()),
            "T_mean": float(T.mean()), "bonds_flat": int(flat.sum())}


def displacements(run: Run, k: int, ref: int = 0) -> tuple[np.ndarray, ...]:
    """x, y, dx, dy of the soil disks between snapshot `ref` and `k` (same IDs)."""
    _, a0, _ = run.snapshot(ref)
    _, a1, _ = run.snapshot(k)
    soil = a0["type"] == 2
    return a0["x"][soil], a0["y"][soil], (a1["x"] - a0["x"])[soil], (a1["y"] - a0["y"])[soil]


# --- Eq. 4 against the whole wrapped soil and larger domains (issue 13, item 5) ---------------
# decks/soilbag_cyclic writes the whole soil's Love-Weber average (fix stress/region rule
# particles over the soil's area) as sxx_S, syy_S of cyclic.txt and, with strips 1, central strips
# spanning the soil's height in soil_strips.txt.  Which of the measures agrees with Eq. 4 tells
# whether the small domains' disagreement is their sampling or the formula.

STRIP_FILE = "soil_strips.txt"
# The whole soil's round-off scatter of the Eq. 4 differences: the largest |d(run) - d(twin)| over
# the three peaks and both components of two runs of the paper's prepared sample (seed 1, smooth
# plates, 1 rank) whose time steps differ by 1e-9 (2.05e-6 s and 2.0500000021e-6 s), 2026-12-17
# (docs/paper_test.md).  The same pair gives 16 points for the three domains' mean, 58 for the
# middle domain alone, 12-34 for the strips.  One pair: a lower bound of the scatter.
SOIL_NOISE = 0.041
SOIL_NOISE_SOURCE = "one round-off twin pair of the paper's sample, time step x (1 + 1e-9): docs/paper_test.md"


def read_strips(folder: str | Path) -> dict[str, np.ndarray] | None:
    """The strips' table of a run (decks/soilbag_cyclic, strips 1), None when the run has none."""
    path = Path(folder) / STRIP_FILE
    if not path.exists() or path.read_text().strip().count("\n") < 1:
        return None
    return read_table(path, one_row_per_step=True)


@dataclass
class Measure:
    """One measured stress of the wrapped soil at a peak (window mean)."""
    name: str          # "domains" (mean of the three circles), "middle", "strip1".., "soil"
    label: str         # words for the report
    size: float        # m: the circle's radius or the strip's width; nan for the whole soil
    sxx: float
    syy: float


@dataclass
class SoilStressAtPeak:
    cycle: int
    sigma_plate: float
    sxx_eq4: float
    syy_eq4: float
    measures: list[Measure]

    def get(self, name: str) -> Measure | None:
        return next((m for m in self.measures if m.name == name), None)

    def diff(self, m: Measure) -> tuple[float, float]:
        """(dxx, dyy): measured / Eq. 4 - 1."""
        return m.sxx / self.sxx_eq4 - 1, m.syy / self.syy_eq4 - 1


def _window_mean(values: np.ndarray, i: int, window: int) -> float:
    """Mean over the rows i - window .. i + window, leaving out NaN (rows another table lacks)."""
    n = len(values)
    w = values[max(0, i - window):min(n, i + window + 1)]
    w = w[~np.isnan(w)]
    return float(np.mean(w)) if len(w) else math.nan


def soil_stresses_at_peaks(run: Run, window: int = 2, strips: dict[str, np.ndarray] | None = None,
                           r_dom: float | None = None) -> list[SoilStressAtPeak]:
    """Eq. 4 against every measure of the wrapped soil at each peak, all averaged over the
    `window` output rows either side of it (as stresses_at_peaks): the mean of the three
    domains, the middle domain (radius `r_dom`, default the run's recorded r_dom, nan if
    none), the strips (`strips`, default read from the run's folder; rows matched by step)
    and the whole soil (columns sxx_S, syy_S; left out for runs without them)."""
    sxx_c, syy_c = eq4_stress(run)
    sxx_m, syy_m = run.domain_stress("mean")
    sxx_M, syy_M = run.domain_stress("M")
    if r_dom is None:
        r_dom = float(run.variables.get("r_dom", math.nan))
    if strips is None:
        strips = read_strips(run.folder)
    steps = run["step[-]"]
    cols = []  # (name, label, width, sxx series, syy series) of the strips, on cyclic.txt's rows
    if strips is not None:
        rows = np.searchsorted(strips["step[-]"], steps)
        ok = (rows < len(strips["step[-]"]))
        ok[ok] &= strips["step[-]"][rows[ok]] == steps[ok]
        k = 1
        while f"W{k}[m]" in strips:
            def on_rows(key: str) -> np.ndarray:
                out = np.full(len(steps), math.nan)
                out[ok] = strips[key][rows[ok]]
                return out
            w = float(strips[f"W{k}[m]"][0])
            cols.append((f"strip{k}", f"strip {1e3 * w:.0f} mm wide", w, on_rows(f"sxx_W{k}[Pa]"),
                         on_rows(f"syy_W{k}[Pa]")))
            k += 1
    whole = "sxx_S[Pa]" in run.data
    out = []
    for i in run.peaks():
        wm = lambda a: _window_mean(a, i, window)  # noqa: E731
        ms = [Measure("domains", "three domains (mean)", r_dom, wm(sxx_m), wm(syy_m)),
              Measure("middle", "middle domain", r_dom, wm(sxx_M), wm(syy_M))]
        ms += [Measure(name, label, w, wm(sx), wm(sy)) for name, label, w, sx, sy in cols]
        if whole:
            ms.append(Measure("soil", "whole soil", math.nan, wm(run["sxx_S[Pa]"]), wm(run["syy_S[Pa]"])))
        out.append(SoilStressAtPeak(int(run.cycle[i]), float(run.stress[i]), wm(sxx_c), wm(syy_c), ms))
    return out


@dataclass
class Eq4Verdict:
    kind: str          # "sampling", "physics", "not decided" or "not measured"
    sentence: str


def eq4_verdict(rows: list[SoilStressAtPeak], noise_soil: float, noise_domains: tuple[float, float]) -> Eq4Verdict:
    """Whether Eq. 4's disagreement with the small domains is the domains' sampling or physics.

    physics:     the whole soil also differs from Eq. 4 by more than `noise_soil` (its
                 round-off scatter, as a fraction) in sxx or syy at some peak;
    sampling:    the whole soil agrees with Eq. 4 within `noise_soil` at every peak, and the
                 measures converge towards it: the widest strip (or, without strips, nothing
                 to converge) is closer to the whole soil than the middle domain in both
                 components at every peak;
    not decided: the whole soil agrees but the sizes do not converge towards it.
    `noise_domains` (dxx, dyy) is the small domains' scatter, quoted to say whether their own
    difference from Eq. 4 is beyond it."""
    if not rows or rows[0].get("soil") is None:
        return Eq4Verdict("not measured", "The run has no whole-soil average (a deck before issue 13): no verdict "
                                          "on Eq. 4's disagreement.")
    worst = max(max(abs(d) for d in r.diff(r.get("soil"))) for r in rows)
    small = max(max(abs(r.diff(r.get("domains"))[0]) - noise_domains[0],
                    abs(r.diff(r.get("domains"))[1]) - noise_domains[1]) for r in rows)
    beyond = ("beyond their round-off scatter" if small > 0 else
              "within their round-off scatter")
    lead = (f"the three small domains differ from Eq. 4 by up to "
            f"{100 * max(max(abs(d) for d in r.diff(r.get('domains'))) for r in rows):.0f} % ({beyond} of "
            f"{100 * noise_domains[0]:.0f} points in sxx, {100 * noise_domains[1]:.0f} in syy)")
    if worst > noise_soil:
        per = "; ".join(f"cycle {r.cycle}: syy {100 * r.diff(r.get('soil'))[1]:+.0f} %, sxx "
                        f"{100 * r.diff(r.get('soil'))[0]:+.0f} %" for r in rows)
        return Eq4Verdict("physics", f"Physics: {lead}, and the whole wrapped soil's exact average also differs by up "
                                     f"to {100 * worst:.0f} % ({per}), beyond its scatter of {100 * noise_soil:.0f} %: "
                                     "Eq. 4 does not give the soil's mean stress.")
    strips = [m for m in rows[0].measures if m.name.startswith("strip")]
    if not strips:
        return Eq4Verdict("sampling", f"Sampling: {lead}; the whole wrapped soil's exact average agrees with Eq. 4 "
                                      f"within {100 * worst:.0f} % (scatter {100 * noise_soil:.0f} %); no larger "
                                      "domains were measured (strips 0, or a round bag).")
    widest = max(strips, key=lambda m: m.size).name
    converge = all(abs(getattr(r.get(widest), c) - getattr(r.get("soil"), c)) <=
                   abs(getattr(r.get("middle"), c) - getattr(r.get("soil"), c))
                   for r in rows for c in ("sxx", "syy"))
    if converge:
        return Eq4Verdict("sampling", f"Sampling: {lead}, but the whole wrapped soil's exact average agrees with "
                                      f"Eq. 4 within {100 * worst:.0f} % (scatter {100 * noise_soil:.0f} %) and the "
                                      "larger domains come closer to it: the small domains' difference is where and "
                                      "how much soil they sample, not Eq. 4.")
    return Eq4Verdict("not decided", f"Not decided: {lead}; the whole wrapped soil agrees with Eq. 4 within "
                                     f"{100 * worst:.0f} % (scatter {100 * noise_soil:.0f} %), but the larger domains "
                                     "do not come closer to it than the middle domain at every peak.")


def boundary_stress(contacts: dict, atoms: dict, area: float, soil_type: int = 2) -> tuple[float, float, int]:
    """The statics of the wrapped soil's boundary in one snapshot (snap_<k>_contacts.dump and
    snap_<k>_atoms.dump of decks/soilbag_cyclic): (sxx, syy, n) = -(1/A) sum x_c (x) f_c over
    the n contacts between a soil disk (type `soil_type`) and another particle, f_c the force on
    the soil disk, x_c the middle of the overlap (r_soil - delta/2 from the soil centre).  In
    static equilibrium this is the whole soil's Love-Weber average (fix stress/region rule
    particles), from the boundary alone: an independent check of sxx_S, syy_S."""
    pos = np.column_stack([atoms["x"], atoms["y"]])
    index = {(float(x), float(y)): k for k, (x, y) in enumerate(pos)}

    def find(x, y) -> np.ndarray:
        out = np.empty(len(x), dtype=int)
        for n, (a, b) in enumerate(zip(x, y)):
            k = index.get((float(a), float(b)))
            out[n] = k if k is not None else int(np.argmin((pos[:, 0] - a) ** 2 + (pos[:, 1] - b) ** 2))
        return out

    x1, y1, x2, y2 = (np.asarray(contacts[f"c_cpl[{j}]"], float) for j in (1, 2, 4, 5))
    fx, fy = np.asarray(contacts["c_cpl[7]"], float), np.asarray(contacts["c_cpl[8]"], float)
    i, j = find(x1, y1), find(x2, y2)
    soil_i, soil_j = atoms["type"][i] == soil_type, atoms["type"][j] == soil_type
    edge = soil_i != soil_j
    # the soil disk's centre, the other centre, the force on the soil disk
    sx = np.where(soil_i, x1, x2)[edge]
    sy = np.where(soil_i, y1, y2)[edge]
    ox = np.where(soil_i, x2, x1)[edge]
    oy = np.where(soil_i, y2, y1)[edge]
    sign = np.where(soil_i, 1.0, -1.0)[edge]
    gx, gy = sign * fx[edge], sign * fy[edge]
    r_s = np.asarray(atoms["radius"], float)[np.where(soil_i, i, j)[edge]]
    r_o = np.asarray(atoms["radius"], float)[np.where(soil_i, j, i)[edge]]
    dist = np.hypot(ox - sx, oy - sy)
    arm = (r_s - 0.5 * (r_s + r_o - dist)) / dist
    cx, cy = sx + arm * (ox - sx), sy + arm * (oy - sy)
    return float(-np.sum(cx * gx) / area), float(-np.sum(cy * gy) / area), int(edge.sum())


def soil_boundary_check(run: Run, k: int = 2) -> dict | None:
    """boundary_stress at snapshot k (2: the first peak) against the whole-soil columns of
    the output row of the snapshot's step (the fix's mean over that output interval): None
    without the snapshot or the columns."""
    if k not in run.snapshots or "sxx_S[Pa]" not in run.data:
        return None
    contacts, atoms, _ = run.snapshot(k)
    step = int(read_dump(run.folder / f"snap_{k}_atoms.dump")[-1].step)
    rows = np.nonzero(run["step[-]"] == step)[0]
    if not len(rows):
        return None
    i = int(rows[0])
    sxx, syy, n = boundary_stress(contacts, atoms, float(run["A_S[m^2]"][i]))
    return {"snapshot": k, "step": step, "contacts": n, "sxx_boundary": sxx, "syy_boundary": syy,
            "sxx_soil": float(run["sxx_S[Pa]"][i]), "syy_soil": float(run["syy_S[Pa]"][i])}


def soil_statics_at_peaks(run: Run, window: int = 2) -> list[tuple[int, float, float]]:
    """(cycle, sxx, syy) at each peak (window means, as soil_stresses_at_peaks) of the statics of
    the soil's own shape: a cut across the middle of the flat part carries the bag's two
    tensions, sxx = 2T/h; a horizontal cut at mid-height carries the plate force and the two
    tensions of the (there vertical) bag sides, and if every horizontal cut did, the soil's mean
    syy = (F + 2T) h / A (h = (gap - 2 nbags d_bag)/nbags the soil's height in one bag, A = A_S/nbags
    its area).  Eq. 4 is the same statics with the bag's width B and height H in place of A/h and h.
    Empty for runs without A_S."""
    if "A_S[m^2]" not in run.data:
        return []
    g = run.geometry
    h = (run["gap[m]"] - 2 * g.nbags * g.d_bag) / g.nbags
    area = run["A_S[m^2]"] / g.nbags
    T, F = run.tension, run["F_top[N/m]"]
    sxx, syy = 2 * T / h, (F + 2 * T) * h / area
    return [(int(run.cycle[i]), _window_mean(sxx, i, window), _window_mean(syy, i, window)) for i in run.peaks()]

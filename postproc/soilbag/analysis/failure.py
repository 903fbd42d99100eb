"""A compression-to-failure run (decks/soilbag_failure) and the paper's strength
formula beside it (issue 18, docs/failure.md).

The run's own numbers: the peak plate stress and the strain at it, the first bond
break (step, strain, where), the soil that left the torn bag.  The predictions,
each sigma_1f = Kp sigma_3 + 2 (c_s + c_T) sqrt(Kp) with a different c_T:

  (a) ``eq16``   c_T from Eq. 16 at the DEM's strain at the peak (T = k Delta L, Eq. 14-15:
                 what a designer computes from the strain alone);
  (b) ``eq7``    c_T from Eq. 7 with the DEM's mean bag tension at the peak and the bag's
                 measured width and height there;
  (c) ``limit``  Matsuoka's limit formula: Eq. 7 with T at the fabric strength T_f (the bag
                 fails when its tension reaches the strength), B and H measured at the peak.

With c_s = 0, (c) is Matsuoka et al. (2003)'s sigma_1f = Kp sigma_3 + 2 T (Kp/H - 1/B)
(the identity is tested); c_s is the biaxial fit's, as it is (-0.39 +- 0.36 kPa).  Stresses in Pa, compression positive; T in N/m.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..io.readers import read_dump, read_table
from ..io.scene import Scene
from ..io.scene import load as load_scene
from ..model import formulas as f
from .cyclic import Geometry, read_leak_events, run_record
from .statistics import running_mean

DECK = "soilbag_failure"


@dataclass
class Peak:
    sigma: float          # plate stress at the peak (running mean), Pa
    strain: float         # vertical strain there
    sigma_raw: float      # largest single output of the plate stress, Pa
    T_mean: float         # mean tension of the intact bonds there, N/m
    T_max: float
    width: float          # extents of the bag particle centres there, m
    height: float
    row: int


@dataclass
class FailureRun:
    folder: Path
    data: dict[str, np.ndarray]
    scene: Scene
    geometry: Geometry
    settings: dict[str, float]             # T_f S_f sigma_c erate sigma3 (the deck's state file)
    state: dict[str, float]                # the deck's bookkeeping (failure_state.txt)
    breaks: list[dict] = field(default_factory=list)   # leak-file kind 3: the bonds that broke, in order
    window: float = 0.01                   # strain window of the running mean

    @classmethod
    def load(cls, folder: str | Path, window: float = 0.01) -> "FailureRun":
        folder = Path(folder)
        table = folder / "failure.txt"
        if not table.exists():
            raise FileNotFoundError(f"{folder}: no failure.txt (the output of decks/soilbag_failure)")
        state_file = folder / "failure_state.txt"
        if not state_file.exists():
            raise FileNotFoundError(f"{folder}: no failure_state.txt: the failure run did not finish")
        st = {k.split("[")[0]: float(v[-1]) for k, v in read_table(state_file).items()}
        scene = load_scene(folder)
        rec = run_record(folder, DECK)
        geo = Geometry.of(scene, rec.get("variables") if rec else None)
        events = [e for e in read_leak_events(folder / "leaks.txt") if e["kind"] == 3]
        settings = {k: st[k] for k in ("T_f", "S_f", "sigma_c", "erate", "sigma3")}
        return cls(folder, read_table(table, one_row_per_step=True), scene, geo, settings, st, events, window)

    # -- the run's numbers ----------------------------------------------------------
    @property
    def strain(self) -> np.ndarray:
        return self.data["strain[-]"]

    @property
    def sigma(self) -> np.ndarray:
        """Plate stress: the mean of the top and floor plate forces over B (the two
        differ by the plates' inertia and the bag's; their mean is the quieter)."""
        d = self.data
        return 0.5 * (d["F_top[N/m]"] + d["F_floor[N/m]"]) / (self.scene.B * 1.0)

    def smoothed(self, values: np.ndarray) -> np.ndarray:
        eps = self.strain
        step = float(np.median(np.diff(eps))) if len(eps) > 1 else 1.0
        n = max(1, int(round(self.window / step)) | 1) if step > 0 else 1
        return running_mean(values, n)

    @property
    def torn(self) -> bool:
        return bool(self.breaks) or self.state.get("torn", 0) > 0

    @property
    def peak(self) -> Peak:
        s = self.smoothed(self.sigma)
        k = int(np.argmax(s))
        d = self.data
        return Peak(float(s[k]), float(self.strain[k]), float(self.sigma.max()), float(d["T_mean[N/m]"][k]),
                    float(d["T_max[N/m]"][k]), float(d["width[m]"][k]), float(d["height[m]"][k]), k)

    @property
    def first_break(self) -> dict | None:
        """The first bond that broke: step, bond, position, strain of the bond, the
        bag's vertical strain and plate stress at the output row nearest it."""
        if not self.breaks:
            return None
        e = min(self.breaks, key=lambda b: (b["step"], b["id"]))
        i = int(np.clip(np.searchsorted(self.data["step[-]"], e["step"]), 0, len(self.strain) - 1))
        return {**e, "bag_strain": float(self.strain[i]), "sigma": float(self.sigma[i]),
                "T_max": float(self.data["T_max[N/m]"][max(i - 1, 0)])}

    @property
    def outside_end(self) -> int:
        """Soil disks outside the bag polygon at the end (spilled through the tear)."""
        return int(self.data["outside[-]"][-1])

    # -- the formula --------------------------------------------------------------
    def predictions(self, phi: float, c_s: float) -> dict[str, float]:
        """sigma_1f of (a) Eq. 16, (b) Eq. 7 with the DEM tension, (c) the limit
        formula with T = T_f; phi in radians, c_s in Pa."""
        pk, g, s3 = self.peak, self.geometry, self.settings["sigma3"]
        nb = g.nbags
        # the bag's centreline extents from the particle centres' (one bag: nbags = 1)
        B1, H1 = pk.width, pk.height / nb
        c_a = float(f.tension_cohesion_strain(pk.strain, g.r0, g.l0, g.k_bag, *f.shape_dimensions(pk.strain, g.r0,
                                                                                                   g.l0), phi))
        c_b = float(f.tension_cohesion(pk.T_mean, B1, H1, phi))
        c_c = float(f.tension_cohesion(self.settings["T_f"], B1, H1, phi))
        return {"eq16": float(f.strength(s3, c_s, c_a, phi)), "eq7": float(f.strength(s3, c_s, c_b, phi)),
                "limit": float(f.strength(s3, c_s, c_c, phi)), "c_T_eq16": c_a, "c_T_eq7": c_b, "c_T_limit": c_c,
                "B_peak": B1, "H_peak": H1}

    def summary(self, phi: float, c_s: float) -> dict:
        pk, fb = self.peak, self.first_break
        return {"folder": str(self.folder), "B[m]": self.scene.B, "H[m]": self.scene.H,
                "aspect_B/H[-]": self.scene.B / self.scene.H, "T_f[N/m]": self.settings["T_f"],
                "pb_kn[N/m^3]": self.geometry.pb_kn, "erate[1/s]": self.settings["erate"],
                "sigma3[Pa]": self.settings["sigma3"], "seed[-]": self.scene.seed,
                "peak_sigma[Pa]": pk.sigma, "peak_sigma_raw[Pa]": pk.sigma_raw, "strain_at_peak[-]": pk.strain,
                "T_mean_at_peak[N/m]": pk.T_mean, "T_max_at_peak[N/m]": pk.T_max, "torn[-]": int(self.torn),
                "first_break": fb, "broken_end[-]": int(self.data["broken[-]"][-1]),
                "outside_end[-]": self.outside_end, "predicted": self.predictions(phi, c_s)}


def matsuoka_limit(sigma3, T, B, H, phi):
    """Matsuoka et al. (2003): sigma_1f = Kp sigma_3 + 2 T (Kp/H - 1/B) (cohesionless soil),
    from Eq. 4 and sigma_1s = Kp sigma_3s.  The independent form of prediction (c)."""
    kp = f.passive_coefficient(phi)
    return kp * sigma3 + 2 * T * (kp / H - 1 / B)


def torn_bag_figure(run: FailureRun, path: Path, snapshot: int = 2) -> Path | None:
    """The torn bag: soil and bag disks at the end, the broken bonds marked."""
    atoms = run.folder / f"fsnap_{snapshot}_atoms.dump"
    if not atoms.exists():
        return None
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    fr = read_dump(atoms)[-1]
    c = fr.columns
    fig, ax = plt.subplots(figsize=(8, 3.2))
    for t, colour in ((2, "#c8a165"), (1, "#3b6ea8")):
        m = c["type"] == t
        ax.add_collection(PatchCollection([Circle((x, y), r) for x, y, r in zip(c["x"][m], c["y"][m], c["radius"][m])],
                                          facecolor=colour, edgecolor="none", alpha=0.9))
    for e in run.breaks:
        ax.plot(e["x"], e["y"], "x", color="crimson", ms=9, mew=2)
    pk = run.peak
    ax.set_title(f"torn bag at the end (strain {run.strain[-1]:.3f}); peak {pk.sigma / 1e3:.1f} kPa at strain "
                 f"{pk.strain:.3f}; x: broken bonds ({len(run.breaks)}), {run.outside_end} soil disks outside",
                 fontsize=9)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def stress_strain_figure(runs: list[tuple[str, FailureRun]], path: Path,
                         panels: list[tuple[str, list[tuple[str, FailureRun]]]] | None = None) -> Path:
    """Plate stress (running mean) against vertical strain for each run, its
    first break marked; `panels` (title, runs) draws one panel each instead."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    panels = panels or [("compression to failure", runs)]
    fig, axes = plt.subplots(1, len(panels), figsize=(6.5 * len(panels), 4.5), squeeze=False)
    for ax, (title, group) in zip(axes[0], panels):
        for label, r in group:
            smooth = r.smoothed(r.sigma) / 1e3
            line, = ax.plot(r.strain, smooth, lw=1.3, label=label)
            ax.plot(r.strain, r.sigma / 1e3, lw=0.5, alpha=0.3, color=line.get_color())
            fb = r.first_break
            if fb is not None:
                k = int(np.clip(np.searchsorted(r.data["step[-]"], fb["step"]) - 1, 0, len(r.strain) - 1))
                ax.plot(r.strain[k], r.sigma[k] / 1e3, "o", color=line.get_color(), ms=5)
        ax.set_xlabel("vertical strain [-]")
        ax.set_ylabel("plate stress [kPa]")
        ax.set_title(f"{title}\nthick: running mean over 0.01 strain, thin: each output; dots: the output before "
                     "the first bond break", fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def report_lines(run: FailureRun, phi: float, c_s: float, strength_source: str) -> list[str]:
    """The failure run as Markdown: what happened, and the formula beside it."""
    s = run.summary(phi, c_s)
    pk, fb, pr = run.peak, s["first_break"], s["predicted"]
    lines = [f"# Compression to failure: {run.folder.name}", "",
             f"Bag B = {run.scene.B:g} m, H = {run.scene.H:g} m (B/H = {run.scene.B / run.scene.H:.2f}), "
             f"{run.scene.n_bonds} bonds, seed {run.scene.seed}; fabric strength T_f = {run.settings['T_f']:g} N/m "
             f"(sigma_c = {run.settings['sigma_c']:.4g} Pa), pb_kn = {run.geometry.pb_kn:.3g} N/m^3"
             + ("" if run.geometry.pb_kn_source == "the run record" else f" ({run.geometry.pb_kn_source})")
             + f"; strain rate "
             f"{run.settings['erate']:g} /s; sigma_3 = {run.settings['sigma3']:g} Pa.", ""]
    if not run.torn:
        lines += ["**The bag did not tear** (the run stopped at strain "
                  f"{run.strain[-1]:.3f}): the peak below is a lower bound of its strength.", ""]
    lines += [f"* peak plate stress **{pk.sigma / 1e3:.2f} kPa** at vertical strain {pk.strain:.3f} (running mean "
              f"over a strain window of {run.window:g}; largest single output {pk.sigma_raw / 1e3:.2f} kPa); bag "
              f"tension there: mean {pk.T_mean:.0f} N/m, largest {pk.T_max:.0f} N/m "
              f"({pk.T_max / run.settings['T_f']:.2f} T_f)"]
    if fb is not None:
        lines += [f"* first break: bond {fb['id']} (atoms {fb['id1']}-{fb['id2']}) at step {fb['step']}, at "
                  f"({fb['x']:.4f}, {fb['y']:.4f}) m, bond strain {fb['strain']:.3f}, "
                  f"{'tension' if fb['limit'] >= 1 else 'shear'}; bag strain {fb['bag_strain']:.3f}, plate stress "
                  f"{fb['sigma'] / 1e3:.2f} kPa",
                  f"* at the end: {s['broken_end[-]']} bond(s) broken, {s['outside_end[-]']} soil disk(s) outside the "
                  f"bag (spilled), strain {run.strain[-1]:.3f}; the events are in leaks.txt (kind 3: breaks)"]
    lines += ["", f"Strength formula, sigma_1f = Kp sigma_3 + 2 (c_s + c_T) sqrt(Kp), phi_s = "
              f"{math.degrees(phi):.2f} deg, c_s = {c_s:.0f} Pa ({strength_source}):", "",
              "| prediction | c_T [kPa] | sigma_1f [kPa] | DEM peak / predicted |", "|---|---|---|---|"]
    for key, what in (("eq16", "(a) Eq. 16 at the DEM strain at the peak"),
                      ("eq7", "(b) Eq. 7 with the DEM mean tension at the peak"),
                      ("limit", "(c) limit formula, T = T_f")):
        lines.append(f"| {what} | {pr['c_T_' + key] / 1e3:.2f} | {pr[key] / 1e3:.2f} | {pk.sigma / pr[key]:.3f} |")
    lines += ["", "(B and H of (b) and (c): the bag's measured width and height of the particle centres at the peak, "
              f"{pr['B_peak']:.4f} and {pr['H_peak']:.4f} m; (a): the paper's constant-area shape at that strain.) "
              "One run is one draw: judge the formula over several samples (`python3 -m soilbag failure`)."]
    return lines


def post_failure(folder: Path, strength=None) -> dict[str, Path]:
    """`python3 -m soilbag post` of a failure run: report.md, failure_summary.json, figures."""
    import json
    from ..model.calibration import load_strength
    run = FailureRun.load(folder)
    st = strength or load_strength()
    c_s = st.c          # the fitted value as it is, as the cyclic report uses it
    source = (f"the biaxial calibration {st.source.name}, phi_s +- {st.phi_se_deg:.2f} deg, c_s +- {st.c_se:.0f} Pa "
              "(zero within its error)")
    out = Path(folder)
    paths = {"report": out / "report.md", "summary": out / "failure_summary.json"}
    paths["report"].write_text("\n".join(report_lines(run, st.phi, c_s, source)) + "\n")
    paths["summary"].write_text(json.dumps(run.summary(st.phi, c_s), indent=1, default=float) + "\n")
    paths["stress_strain"] = stress_strain_figure([(out.name, run)], out / "failure_stress_strain.png")
    torn = torn_bag_figure(run, out / "failure_torn_bag.png")
    if torn is not None:
        paths["torn_bag"] = torn
    return paths

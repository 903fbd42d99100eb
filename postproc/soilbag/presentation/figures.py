"""Figures like the paper's (Figs. 5-9, 12) from cyclic runs; each function
writes one PNG and returns its path.  Titles come from the data (the snapshot's
plate stress, the run's folder and bag), axes carry units; forces are per metre
of thickness (N/m)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

from ..analysis import cyclic as an  # noqa: E402

SNAP_STATES = {1: "loading", 2: "peak", 3: "unloading"}
CYCLE_COLOURS = ["#999999", "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b"]


def run_name(run: an.Run) -> str:
    """The run as a figure names it: its folder and its bag."""
    g = run.geometry
    stack = f"{g.nbags} bags " if g.nbags > 1 else ""
    return f"{run.folder.name}: {stack}B = {g.B:g} m, H = {g.H:g} m, peak {run.peak_target / g.B / 1e3:.3g} kPa"


def _save(fig, path: Path) -> Path:
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def _bag_outline(ax, atoms, chains=None, colour="#3060c0"):
    """The closed polygon of each bag's particle centres (atoms sorted by ID;
    `chains`: the scene's ID ranges, one bag when not given)."""
    ids = atoms["id"].astype(int)
    for a, b in chains or [(int(ids[atoms["type"] == 1].min()), int(ids[atoms["type"] == 1].max()))]:
        m = (ids >= a) & (ids <= b)
        x, y = atoms["x"][m], atoms["y"][m]
        ax.plot(np.r_[x, x[:1]], np.r_[y, y[:1]], "-", color=colour, lw=0.8)


def force_chains(run: an.Run, out: Path) -> Path:
    """Fig. 5: contact forces as lines between centres (width and colour by force),
    the bag's bonds coloured by tension, at the three snapshots of cycle 1."""
    ks = [k for k in (1, 2, 3) if k in run.snapshots]
    fig, axes = plt.subplots(len(ks), 1, figsize=(11, 1.2 + 1.9 * len(ks)), constrained_layout=True,
                             squeeze=False, sharex=True, sharey=True)
    fmax = 0.0
    data = {}
    for k in ks:
        c, a, b = run.snapshot(k)
        fm = np.hypot(c["c_cpl[7]"], c["c_cpl[8]"])
        fmax = max(fmax, np.percentile(fm, 99.5))
        data[k] = (c, a, b, fm)
    tmax = max(data[k][2]["f_bag[10]"].max() for k in ks)
    for ax, k in zip(axes[:, 0], ks):
        c, a, b, fm = data[k]
        seg = np.stack([np.column_stack([c["c_cpl[1]"], c["c_cpl[2]"]]),
                        np.column_stack([c["c_cpl[4]"], c["c_cpl[5]"]])], axis=1)
        order = np.argsort(fm)
        lc = LineCollection(seg[order], linewidths=0.3 + 3.0 * np.minimum(fm[order] / fmax, 1.0),
                            cmap="YlOrBr", norm=plt.Normalize(0, fmax))
        lc.set_array(fm[order])
        ax.add_collection(lc)
        # bag bonds as segments between consecutive bag particles, coloured by tension
        bag = a["type"] == 1
        ids = a["id"][bag].astype(int)
        pos = {i: (x, y) for i, x, y in zip(ids, a["x"][bag], a["y"][bag])}
        bseg = np.array([[pos[int(i1)], pos[int(i2)]] for i1, i2 in zip(b["f_bag[3]"], b["f_bag[4]"])])
        blc = LineCollection(bseg, linewidths=2.5, cmap="Blues", norm=plt.Normalize(0, tmax))
        blc.set_array(b["f_bag[10]"])
        ax.add_collection(blc)
        ax.set_aspect("equal")
        ax.autoscale()
        snap = run.snapshots[k]
        ax.set_title(f"({'abc'[k - 1]}) cycle 1, {SNAP_STATES[k]}: plate stress {snap['sigma'] / 1e3:.1f} kPa, "
                     f"strain {snap['strain']:.3f}", fontsize=9)
        ax.set_ylabel("y [m]")
    axes[-1, 0].set_xlabel("x [m]")
    fig.suptitle(run_name(run), fontsize=10)
    fig.colorbar(lc, ax=axes[:, 0], label="contact force [N/m]", shrink=0.8, pad=0.01)
    fig.colorbar(blc, ax=axes[:, 0], label="bag tension [N/m]", shrink=0.8, pad=0.01)
    return _save(fig, out)


def displacement_vectors(run: an.Run, out: Path) -> Path:
    """Fig. 6: displacement of the soil disks since the start of loading."""
    ks = [k for k in (1, 2, 3) if k in run.snapshots and 0 in run.snapshots]
    fig, axes = plt.subplots(len(ks), 1, figsize=(11, 1.2 + 1.9 * len(ks)), constrained_layout=True,
                             squeeze=False, sharex=True, sharey=True)
    for ax, k in zip(axes[:, 0], ks):
        x, y, dx, dy = an.displacements(run, k)
        mag = np.hypot(dx, dy)
        q = ax.quiver(x, y, dx, dy, mag, cmap="viridis", angles="xy", scale_units="xy",
                      scale=max(mag.max(), 1e-12) / 0.02, width=0.002)
        _, a, _ = run.snapshot(k)
        _bag_outline(ax, a, run.scene.chains if run.scene else None)
        ax.set_aspect("equal")
        ax.autoscale()
        snap = run.snapshots[k]
        ax.set_title(f"({'abc'[k - 1]}) cycle 1, {SNAP_STATES[k]} at {snap['sigma'] / 1e3:.1f} kPa: max displacement "
                     f"{1e3 * mag.max():.1f} mm (arrows scaled to 20 mm for the largest)", fontsize=9)
        ax.set_ylabel("y [m]")
        fig.colorbar(q, ax=ax, label="displacement [m]", pad=0.01)
    axes[-1, 0].set_xlabel("x [m]")
    fig.suptitle(run_name(run), fontsize=10)
    return _save(fig, out)


def tension_strain(run: an.Run, out: Path) -> Path:
    """Fig. 7: mean bag tension against vertical strain, DEM and Eq. 14-15."""
    pred = an.tension_prediction(run)
    m = run.cycle >= 0
    fig, ax = plt.subplots(figsize=(6.5, 4.5), constrained_layout=True)
    ax.plot(run.strain[m], run.tension[m], color="k", lw=1.2, label="DEM (mean bond tension)")
    order = np.argsort(run.strain)
    ax.plot(run.strain[order], pred["constant_area"][order], "--", color="#d62728",
            label="Eq. 14-15 (constant area)")
    load1 = run.loading(1)
    ax.plot(run.strain[load1], pred["measured_area"][load1], ":", color="#1f77b4", lw=2,
            label="Eq. 10-11, 15 with the measured area (1st loading)")
    ax.set_xlabel("vertical strain of the bag [-]")
    ax.set_ylabel("bag tension T [N/m]")
    ax.set_title(run_name(run), fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(fig, out)


def soil_stresses(run: an.Run, out: Path) -> Path:
    """Fig. 8: sigma_yy and sigma_xx of the wrapped soil, measured (domains) and
    calculated (Eq. 4), over the test."""
    sxx_c, syy_c = an.eq4_stress(run)
    t = run["t[s]"] - run["t[s]"][0]
    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True, constrained_layout=True)
    for a, comp, calc, lab in ((ax[0], "syy", syy_c, r"$\sigma_{yy}$"), (ax[1], "sxx", sxx_c, r"$\sigma_{xx}$")):
        for d, col, name in (("L", "#aec7e8", "left domain"), ("M", "#1f77b4", "middle domain"),
                             ("R", "#9edae5", "right domain")):
            a.plot(t, run[f"{comp}_{d}[Pa]"] / 1e3, color=col, lw=0.8, label=f"measured, {name}")
        a.plot(t, np.mean([run[f"{comp}_{d}[Pa]"] for d in "LMR"], axis=0) / 1e3, color="k", lw=1.2,
               label="measured, mean of the domains")
        a.plot(t, calc / 1e3, "--", color="#d62728", lw=1.2, label="calculated, Eq. 4")
        a.set_ylabel(f"{lab} [kPa]")
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=7, ncol=2)
    ax[0].set_title(run_name(run), fontsize=9)
    ax[1].set_xlabel("time since the start of the test [s]")
    return _save(fig, out)


def hysteresis(runs: list[tuple[str, an.Run]], out: Path) -> Path:
    """Figs. 9 and 12: plate stress against vertical strain, one colour per cycle;
    one panel per run (smooth plates, plate friction), titled by the caller's
    label and the run."""
    fig, axes = plt.subplots(1, len(runs), figsize=(6 * len(runs), 4.5), constrained_layout=True, squeeze=False,
                             sharey=True)
    for ax, (title, run) in zip(axes[0], runs):
        for c in sorted(set(run.cycle)):
            m = run.cycle == c
            # join each cycle to the previous one's last point
            idx = np.nonzero(m)[0]
            if idx[0] > 0:
                idx = np.r_[idx[0] - 1, idx]
            ax.plot(run.strain[idx], run.stress[idx] / 1e3, color=CYCLE_COLOURS[min(c, len(CYCLE_COLOURS) - 1)],
                    label="preload" if c == 0 else f"cycle {c}")
        ax.set_xlabel("vertical strain of the bag [-]")
        ax.set_title(f"{title}\n{run_name(run)}", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0][0].set_ylabel("vertical stress on the plate [kPa]")
    return _save(fig, out)


def area_strain(run: an.Run, out: Path) -> Path:
    """The constant-area assumption (Eq. 12) checked: enclosed area and perimeter
    change against strain."""
    from ..model import formulas as f
    g = run.geometry
    s0 = g.area0
    fig, ax = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    fig.suptitle(run_name(run), fontsize=10)
    ax[0].plot(run.strain, run.area_per_bag / s0 - 1, "k", lw=1)
    ax[0].axhline(0, color="#d62728", ls="--", label="Eq. 12: S1 = S0")
    ax[0].set_xlabel("vertical strain [-]")
    ax[0].set_ylabel("(S - S0) / S0 [-]")
    ax[0].legend(fontsize=8)
    ax[0].grid(alpha=0.3)
    order = np.argsort(run.strain)
    ax[1].plot(run.strain, run["dL[m]"] / g.nbags, "k", lw=1, label="DEM: L - L0 of the bonds (per bag)")
    ax[1].plot(run.strain[order], f.elongation(run.strain[order], g.r0, g.l0), "--", color="#d62728",
               label="Eq. 14")
    ax[1].set_xlabel("vertical strain [-]")
    ax[1].set_ylabel("bag elongation dL [m]")
    ax[1].legend(fontsize=8)
    ax[1].grid(alpha=0.3)
    return _save(fig, out)

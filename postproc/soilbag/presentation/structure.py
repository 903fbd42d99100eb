"""Post-processing of a structure run (decks/soilbag_structure: structure.txt, bags.txt),
``python3 -m soilbag post FOLDER``: report.md, structure_summary.json and three figures:

* ``structure.png``: the structure at the end, each bag's soil in the colour of that bag's
  mean tension (one colour scale for all), the bags' outlines, the floor and the footing or
  the lateral plate: a person sees which bags carry the load;
* ``bags.png``: every bag's mean tension and its strain (L - L0)/L0 over time;
* ``load_settlement.png`` (a loaded run): the load plate's force against its travel.

The geometry comes from the run's scene (the record's scenedir; a folder without one is an
error).  Per bag it also gives what decides whether a bag can be trusted (soil outside every
bag, bonds beyond the leak limit, the force ratio at the end of the settling) and the soil's
porosity and fabric anisotropy at the end against the prepared source it was copied from
(the assembly's claim that a placed bag is a prepared bag, in numbers)."""
from __future__ import annotations

import json
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

from ..analysis.cyclic import run_record  # noqa: E402
from ..analysis.prep import fabric_tensor  # noqa: E402
from ..io.readers import ReaderError, read_dump, read_table  # noqa: E402
from ..io.scene import Scene, SceneError, load as load_scene  # noqa: E402

DECK = "soilbag_structure"


def record(folder: Path) -> dict | None:
    return run_record(folder, DECK)


def run_variables(folder: Path, rec: dict | None) -> dict:
    """The deck variables of a run: its run record's, else the few the deck writes to
    deck_vars.txt (a run without a record: the bare driver, a batch job), else none."""
    if rec and rec.get("variables"):
        return rec["variables"]
    note = folder / "deck_vars.txt"
    if not note.exists():
        return {}
    words = note.read_text().split()
    return dict(zip(words[0::2], words[1::2]))


def scene_used(folder: Path) -> tuple[Path, Path | None] | None:
    """The deck's scene_used.txt: (the run's scene folder, the folder of the run that settled
    the structure or None), else None when the folder has no such note."""
    used = folder / "scene_used.txt"
    if not used.exists():
        return None
    lines = [line.strip() for line in used.read_text().splitlines() if line.strip()]
    plain = [line for line in lines if not line.startswith("settled ")]
    if len(plain) != 2:
        raise SceneError(f"{used}: expected two lines (the run's working directory, its scenedir), got "
                         f"{len(plain)}")
    cwd, given = plain
    settled = [Path(line.split(None, 1)[1]) for line in lines if line.startswith("settled ")]
    return (Path(given) if Path(given).is_absolute() else Path(cwd) / given), (settled[0] if settled else None)


def scene_of(folder: Path, rec: dict | None) -> Scene:
    """The run's scene: its record's scenedir, else the scenedir the deck wrote to
    scene_used.txt (a run without a record: the bare driver, a batch job), else the
    folder's own scene.json."""
    if rec and "scenedir" in rec.get("variables", {}):
        d = Path(rec["variables"]["scenedir"])
        if not d.is_absolute():
            d = Path(rec.get("cwd", folder)) / d
        return load_scene(d)
    used = scene_used(folder)
    if used is not None:
        d = used[0]
        if not (d / "scene.json").exists():
            raise SceneError(f"{folder / 'scene_used.txt'}: the run's scene {d} has no scene.json (moved since the "
                             "run?); give the folder's scene back, or copy its scene.json, scene.in and data files "
                             "there")
        return load_scene(d)
    return load_scene(folder)


def polygon_area(x, y) -> float:
    return 0.5 * abs(float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)))


def soil_state(xy: np.ndarray, r: np.ndarray, ring: np.ndarray, r_bag: float, contacts=None) -> tuple[float, float]:
    """Porosity of a bag's soil in its inner area (the polygon of the bag particle centres
    less the band of half a bag particle: A - L r + pi r^2, Steiner) and the fabric anisotropy
    (F_xx - F_yy)/mean of the soil contacts whose midpoints lie in the polygon."""
    x, y = ring[:, 0], ring[:, 1]
    L = float(np.sum(np.hypot(np.diff(np.r_[x, x[:1]]), np.diff(np.r_[y, y[:1]]))))
    inner = polygon_area(x, y) - L * r_bag + np.pi * r_bag ** 2
    porosity = 1 - float(np.sum(np.pi * r ** 2)) / inner
    aniso = float("nan")
    if contacts is not None:
        from matplotlib.path import Path as Polygon
        x1, y1, x2, y2 = contacts
        mid = np.column_stack([0.5 * (x1 + x2), 0.5 * (y1 + y2)])
        inside = Polygon(ring).contains_points(mid)
        if inside.sum() >= 10:
            F = fabric_tensor(x1[inside], y1[inside], x2[inside], y2[inside])
            aniso = float((F[0, 0] - F[1, 1]) / (0.5 * (F[0, 0] + F[1, 1])))
    return porosity, aniso


def source_state(folder: Path, r_bag: float) -> tuple[float, float]:
    """The same measures of a prepared source (its prep_atoms.dump and prep_contacts.dump)."""
    s = load_scene(folder)
    atoms = read_dump(folder / "prep_atoms.dump")[-1]
    order = np.argsort(atoms["id"])
    a, b = s.chains[0]
    ids = atoms["id"][order]
    ring_m = (ids >= a) & (ids <= b)
    ring = np.column_stack([atoms["x"][order][ring_m], atoms["y"][order][ring_m]])
    soil = atoms["type"][order] == 2
    c = read_dump(folder / "prep_contacts.dump")[-1]
    return soil_state(np.column_stack([atoms["x"][order][soil], atoms["y"][order][soil]]),
                      atoms["radius"][order][soil], ring, r_bag,
                      tuple(c[f"c_pgl[{k}]"] for k in (1, 2, 4, 5)))


def settled_by(folder: Path, rec: dict | None) -> Path | None:
    """The folder of the earlier run whose settled state this run loaded (the deck's
    `settled`), else None."""
    used = scene_used(folder)
    if used is not None and used[1] is not None:
        return used[1]
    v = (rec or {}).get("variables", {}).get("settled", "none")
    if v != "none":
        p = Path(v)
        return (p if p.is_absolute() else Path(rec.get("cwd", folder)) / p).parent
    return None


def analyse(folder: Path) -> dict:
    folder = Path(folder)
    rec = record(folder)
    scene = scene_of(folder, rec)
    if not scene.layout:
        raise SceneError(f"{folder}: the run's scene is not an assembly (python3 -m soilbag assemble)")
    variables = run_variables(folder, rec)
    d = read_table(folder / "structure.txt", one_row_per_step=True)
    bags = read_table(folder / "bags.txt")
    settle = d["phase[-]"] == 1
    load = d["phase[-]"] == 2
    # a run that loaded a structure settled by an earlier run: the settling is that run's
    source = settled_by(folder, rec)
    ds, rec_s = d, rec
    if source is not None and not settle.any():
        if not (source / "structure.txt").exists():
            raise ReaderError(f"{folder}: it loaded the structure settled in {source}, which has no structure.txt "
                              "(moved since?)")
        ds, rec_s = read_table(source / "structure.txt", one_row_per_step=True), record(source)
        settle = ds["phase[-]"] == 1
    if not settle.any():
        raise ReaderError(f"{folder / 'structure.txt'}: no settling rows (phase 1)")
    k_end = np.nonzero(settle)[0][-1]
    settle_vars = run_variables(source, rec_s) if source is not None and ds is not d else variables
    out = {"folder": str(folder), "scene": str(scene.source), "nbags": scene.nbags, "atoms": scene.atoms,
           "layout": {k: scene.layout[k] for k in ("courses", "per_course", "bond", "batter[deg]", "gap[m]")},
           "load": variables.get("load", "?"), "gravity[m/s^2]": float(variables.get("gravity", "nan")),
           "settling": {"steps[-]": int(ds["step[-]"][k_end]), "t[s]": float(ds["t[s]"][k_end]),
                        "force_ratio[-]": float(ds["force_ratio[-]"][k_end]),
                        "tol[-]": float(settle_vars.get("tol", "nan")),
                        "F_floor[N/m]": float(ds["F_floor[N/m]"][k_end]), "W[N/m]": float(ds["W[N/m]"][k_end]),
                        "T_mean[N/m]": float(ds["T_mean[N/m]"][k_end]),
                        "by": str(source) if source is not None else None},
           "outside_max[-]": int(d["outside[-]"].max()), "stretched_max[-]": int(d["stretched[-]"].max()),
           "strain_max[-]": float(d["strain_max[-]"].max())}
    s = out["settling"]
    s["settled"] = bool(s["force_ratio[-]"] < s["tol[-]"])
    s["floor_over_weight[-]"] = s["F_floor[N/m]"] / s["W[N/m]"] if s["W[N/m]"] > 0 else float("nan")
    if load.any():
        F, sl = d["F_load[N/m]"][load], d["s_load[m]"][load]
        k = int(np.argmax(F))
        touch = np.nonzero(F > 0)[0]
        out["loading"] = {"F_max[N/m]": float(F[k]), "s_at_F_max[m]": float(sl[k]), "s_end[m]": float(sl[-1]),
                          "s_contact[m]": float(sl[touch[0]]) if len(touch) else float("nan"),
                          "p_end[m]": float(d["p_load[m]"][load][-1]),
                          "F_end[N/m]": float(F[-1]), "target_max[N/m]": float(d["target[N/m]"][load].max()),
                          "finished": bool(d["lphase[-]"][load][-1] >= 0)}
    # per bag: first and last rows of bags.txt, soil state at the end against the source
    steps = bags["step[-]"]
    first, last = steps == steps.min(), steps == steps.max()
    per = []
    atoms = read_dump(folder / "final_atoms.dump")[-1] if (folder / "final_atoms.dump").exists() else None
    contacts = None
    if (folder / "final_contacts.dump").exists():
        c = read_dump(folder / "final_contacts.dump")[-1]
        contacts = tuple(c[f"c_pgl[{k}]"] for k in (1, 2, 4, 5))
    sources = {}
    r_bag = 0.5 * scene.d_bag
    for rec_b in scene.layout["bags"]:
        b = rec_b["bag"]
        row = {"bag": b, "course": rec_b["course"], "symmetry": rec_b["symmetry"],
               "source_seed": rec_b["source_seed"]}
        for key in ("T_mean[N/m]", "T_max[N/m]", "strain[-]", "area[m^2]", "xc[m]", "yc[m]"):
            row[key + "_end"] = float(bags[key][last & (bags["chain[-]"] == b)][0])
            row[key + "_start"] = float(bags[key][first & (bags["chain[-]"] == b)][0])
        if atoms is not None:
            ids = atoms["id"].astype(int)
            order = np.argsort(ids)
            ids, xs, ys, rs = ids[order], atoms["x"][order], atoms["y"][order], atoms["radius"][order]
            a0, a1 = rec_b["chain"]
            s0, s1 = rec_b["soil_ids"]
            ring = np.column_stack([xs[(ids >= a0) & (ids <= a1)], ys[(ids >= a0) & (ids <= a1)]])
            soil = (ids >= s0) & (ids <= s1)
            row["porosity_end[-]"], row["anisotropy_end[-]"] = soil_state(
                np.column_stack([xs[soil], ys[soil]]), rs[soil], ring, r_bag, contacts)
            src = Path(rec_b["source"])
            if src not in sources:
                try:
                    sources[src] = source_state(src, r_bag)
                except (OSError, SceneError, ReaderError):
                    sources[src] = (float("nan"), float("nan"))
            row["porosity_source[-]"], row["anisotropy_source[-]"] = sources[src]
        per.append(row)
    out["bags"] = per
    out["record"] = {k: (rec or {}).get(k) for k in ("command", "np", "engine", "wall_s", "started")}
    return out


def figure_structure(folder: Path, res: dict, scene: Scene, out: Path) -> Path | None:
    if not (folder / "final_atoms.dump").exists():
        return None
    atoms = read_dump(folder / "final_atoms.dump")[-1]
    ids = atoms["id"].astype(int)
    tension = {r["bag"]: r["T_mean[N/m]_end"] for r in res["bags"]}
    tmax = max(tension.values()) or 1.0
    cmap = plt.get_cmap("viridis")
    xmin, xmax = atoms["x"].min(), atoms["x"].max()
    ymax = atoms["y"].max()
    fig, ax = plt.subplots(figsize=(min(16, 2 + 12 * (xmax - xmin) / max(ymax, 1e-9) / 3), 5), constrained_layout=True)
    for rec_b in scene.layout["bags"]:
        s0, s1 = rec_b["soil_ids"]
        m = (ids >= s0) & (ids <= s1)
        colour = cmap(tension[rec_b["bag"]] / tmax)
        ax.add_collection(PatchCollection([Circle((x, y), r) for x, y, r in
                                           zip(atoms["x"][m], atoms["y"][m], atoms["radius"][m])],
                                          facecolor=colour, edgecolor="none"))
        a0, a1 = rec_b["chain"]
        m = (ids >= a0) & (ids <= a1)
        o = np.argsort(ids[m])
        x, y = atoms["x"][m][o], atoms["y"][m][o]
        ax.plot(np.r_[x, x[:1]], np.r_[y, y[:1]], "-", color="k", lw=0.6)
        ax.text(rec_b["xc[m]"], rec_b["yc[m]"], str(rec_b["bag"]), ha="center", va="center", fontsize=7, color="w")
    ax.axhline(0, color="#555555", lw=2)
    var = run_variables(folder, record(folder))
    if res.get("load") == "footing" and "loading" in res and "footing_x" in var:
        # (no run record: the footing's place is not known, so it is not drawn)
        xf, bf = float(var["footing_x"]), float(var["footing_b"])
        yb = res["loading"]["p_end[m]"]              # its base at the end (structure.txt)
        ax.add_patch(plt.Rectangle((xf - 0.5 * bf, yb), bf, 0.25 * scene.H, color="#aa5500", alpha=0.8))
    if res.get("load") == "lateral" and "loading" in res:
        # the lateral plate at the end (structure.txt's p_load), over the structure's height
        xp = res["loading"]["p_end[m]"]
        ax.add_patch(plt.Rectangle((xp, 0.0), 0.25 * scene.H, ymax, color="#aa5500", alpha=0.8))
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0, tmax))
    fig.colorbar(sm, ax=ax, label="mean bag tension T [N/m]", shrink=0.8)
    ax.set_aspect("equal")
    ax.autoscale()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{folder.name}: {scene.nbags} bags at the end of the run, soil coloured by its bag's tension")
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return out


def figure_bags(folder: Path, res: dict, out: Path) -> Path:
    bags = read_table(folder / "bags.txt")
    d = read_table(folder / "structure.txt", one_row_per_step=True)
    dt = (d["t[s]"][-1] / d["step[-]"][-1]) if d["step[-]"][-1] > 0 else 0.0
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True, constrained_layout=True)
    for b in np.unique(bags["chain[-]"]).astype(int):
        m = bags["chain[-]"] == b
        t = bags["step[-]"][m] * dt
        a1.plot(t, bags["T_mean[N/m]"][m], lw=0.8, label=f"bag {b}")
        a2.plot(t, bags["strain[-]"][m], lw=0.8)
    load = d["phase[-]"] == 2
    for ax in (a1, a2):
        if load.any():
            ax.axvline(d["t[s]"][load][0], color="#999999", ls="--", lw=0.8)
    a1.set_ylabel("mean tension T [N/m]")
    a2.set_ylabel("bag strain (L - L0)/L0 [-]")
    a2.set_xlabel("t [s] (dashed: loading starts)")
    if len(np.unique(bags["chain[-]"])) <= 12:
        a1.legend(fontsize=7, ncol=4)
    a1.set_title(f"{folder.name}: every bag over time")
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return out


def travel_word(load: str) -> str:
    """What the load plate's travel is: a footing settles, a lateral plate pushes."""
    return "displacement" if load == "lateral" else "settlement"


def figure_load(folder: Path, out: Path, load_kind: str = "footing") -> Path | None:
    d = read_table(folder / "structure.txt", one_row_per_step=True)
    load = d["phase[-]"] == 2
    if not load.any():
        return None
    F, s = d["F_load[N/m]"][load], d["s_load[m]"][load]
    touch = np.nonzero(F > 0)[0]
    s0 = s[touch[0]] if len(touch) else 0.0
    fig, ax = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
    ax.plot(1e3 * (s - s0), 1e-3 * F, "-", lw=1)
    word = travel_word(load_kind)
    ax.set_xlabel(f"{word} from the first contact [mm]"
                  + (" (the plate's travel into the wall)" if load_kind == "lateral" else ""))
    ax.set_ylabel("load plate force F [kN/m]")
    ax.set_title(f"{folder.name}: load against {word}")
    ax.grid(alpha=0.3)
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return out


def _f(x, fmt=".3g"):
    return "n/a" if x is None or (isinstance(x, float) and not np.isfinite(x)) else format(x, fmt)


def post_structure(folder: Path) -> dict[str, Path]:
    folder = Path(folder)
    res = analyse(folder)
    scene = scene_of(folder, record(folder))
    figs = {"structure": figure_structure(folder, res, scene, folder / "structure.png"),
            "bags": figure_bags(folder, res, folder / "bags.png"),
            "load_settlement": figure_load(folder, folder / "load_settlement.png", res["load"])}
    figs = {k: v for k, v in figs.items() if v}
    s = res["settling"]
    trust = []
    if res["outside_max[-]"] > 0:
        trust.append(f"**{res['outside_max[-]']} soil disk(s) left every bag** (leaks.txt): the bags' areas and "
                     "tensions are not those of closed bags")
    if res["stretched_max[-]"] > 0:
        trust.append(f"**{res['stretched_max[-]']} bond(s) beyond the leak limit** (largest bond strain "
                     f"{res['strain_max[-]']:.3f})")
    if np.isnan(s["tol[-]"]):
        trust.append(f"**the settling's tol is not known** (its run has no run record): it ended at the force "
                     f"ratio {s['force_ratio[-]']:.2e}, floor force / weight {s['floor_over_weight[-]']:.4f}")
    elif not s["settled"]:
        trust.append(f"**the settling did not reach the force ratio tol = {s['tol[-]']:g}** (it ended at "
                     f"{s['force_ratio[-]']:.2e}, floor force / weight {s['floor_over_weight[-]']:.4f}): the "
                     "start of the loading is not at rest")
    L = res["layout"]
    lines = [f"# Structure `{folder.name}`", "",
             f"{scene.describe()}; {scene.atoms} atoms. Layout: {L['courses']} course(s) of {L['per_course']}, "
             f"{L['bond']} bond, batter {L['batter[deg]']:g} deg, gap {L['gap[m]']:g} m. Gravity "
             f"{res['gravity[m/s^2]']:g} m/s^2, load `{res['load']}`.", ""]
    rec = res["record"]
    if rec.get("command"):
        lines += [f"Run `{rec['command']}` ({rec.get('started')}, {rec.get('np')} rank(s), engine "
                  f"{rec.get('engine')}, {_f(rec.get('wall_s'), '.0f')} s). Post-processed by "
                  f"`python3 -m soilbag post {folder}` on {time.strftime('%Y-%m-%d %H:%M')}.", ""]
    lines += ["## Can the numbers be trusted?", ""]
    lines += ([f"* {t}" for t in trust] if trust else ["* No soil left its bag, no bond passed the leak limit, and "
                                                       "the settling reached its force ratio."]) + [""]
    lines += ["## Settling under gravity", ""]
    if s.get("by"):
        lines += [f"Settled by an earlier run, in `{s['by']}` (this run loaded its structure.restart: deck "
                  "variable `settled`); the figures below are that run's.", ""]
    lines += ["| quantity | value |", "|---|---|",
              f"| steps, simulated time | {s['steps[-]']}, {s['t[s]']:.3g} s |",
              f"| force ratio at the end (tol) | {s['force_ratio[-]']:.2e} ({s['tol[-]']:g}) |",
              f"| floor force / weight | {s['F_floor[N/m]']:.1f} / {s['W[N/m]']:.1f} N/m = "
              f"{s['floor_over_weight[-]']:.4f} |",
              f"| mean bag tension | {s['T_mean[N/m]']:.1f} N/m |", ""]
    if "loading" in res:
        ld = res["loading"]
        lines += ["## Loading", "",
                  f"Largest load plate force {ld['F_max[N/m]'] / 1e3:.3g} kN/m (program peak "
                  f"{ld['target_max[N/m]'] / 1e3:.3g} kN/m) at a {travel_word(res['load'])} of "
                  f"{1e3 * (ld['s_at_F_max[m]'] - ld['s_contact[m]']):.2f} mm from the first contact (the plate "
                  f"travelled {1e3 * ld['s_contact[m]']:.2f} mm before it); {travel_word(res['load'])} at the end "
                  f"{1e3 * (ld['s_end[m]'] - ld['s_contact[m]']):.2f} mm (load_settlement.png).", ""]
    lines += ["## Every bag", "",
              "Tension and strain at the first output and at the end (bags.txt); the soil's porosity in the bag's "
              "inner area and the fabric anisotropy (F_xx - F_yy)/mean of its contacts at the end, beside those of "
              "the prepared source the bag is a copy of (the symmetries of the placement leave both unchanged, so "
              "a difference is what the structure did to the bag).", "",
              "| bag | course | copy of (seed, symmetry) | T start [N/m] | T end [N/m] | T max end [N/m] | "
              "strain end [-] | porosity source / end | anisotropy source / end |",
              "|---|---|---|---|---|---|---|---|---|"]
    for r in res["bags"]:
        lines.append(f"| {r['bag']} | {r['course']} | {r['source_seed']}, {r['symmetry']} | "
                     f"{r['T_mean[N/m]_start']:.1f} | {r['T_mean[N/m]_end']:.1f} | {r['T_max[N/m]_end']:.1f} | "
                     f"{r['strain[-]_end']:+.4f} | {_f(r.get('porosity_source[-]'), '.4f')} / "
                     f"{_f(r.get('porosity_end[-]'), '.4f')} | {_f(r.get('anisotropy_source[-]'), '+.3f')} / "
                     f"{_f(r.get('anisotropy_end[-]'), '+.3f')} |")
    lines += [""] + [f"![{k}]({v.name})" for k, v in figs.items()] + [""]
    report = folder / "report.md"
    report.write_text("\n".join(lines))
    summ = folder / "structure_summary.json"
    summ.write_text(json.dumps(res, indent=1, default=float) + "\n")
    return {"report": report, "summary": summ, **figs}

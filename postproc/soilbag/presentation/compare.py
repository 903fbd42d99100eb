"""``python3 -m soilbag compare FOLDER... [--label NAME ...] [--out DIR]``: cyclic
runs side by side.

Each FOLDER is a cyclic-test folder (cyclic.txt) or a main-job folder (main.json:
each of its cases becomes a run, labelled FOLDER/case).  Written to DIR (default
./compare): compare.md (what differs between the runs' scene descriptions and
deck variables; the per-cycle metrics of every run with their differences from
the first run, beside the round-off scatter of twin runs from the accuracy
study; the tension at the peaks against Eq. 15; the leak checks), the figures
compare_loops.png (overlaid stress-strain loops), compare_tension.png (T against
strain), compare_eq15.png (DEM tension at the peaks against Eq. 15's prediction
for each run's bag) and compare.json (the same tables, keys as summary.json).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..analysis import cyclic as an  # noqa: E402
from ..analysis.summary import run_summary, scene_summary, to_json  # noqa: E402
from ..io.readers import ReaderError  # noqa: E402
from ..io.scene import SceneError  # noqa: E402
from ..model.calibration import ACCURACY_FILE  # noqa: E402
from .post import MAIN_FILE  # noqa: E402

# variables that name files and folders: they differ between any two runs, so they are listed apart
PLACES = ("out", "libdir", "scenedir", "restart")
COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#17becf", "#7f7f7f"]
# per-cycle metrics compared: (label, summary key, relative difference?, accuracy-study noise key)
METRICS = [("strain at the peak [-]", "strain_peak[-]", True, "eps_peak"),
           ("residual strain [-]", "strain_residual[-]", True, "eps_res"),
           ("plastic strain [-]", "plastic_strain[-]", False, None),
           ("peak stress [kPa]", "stress_peak[Pa]", True, None),
           ("secant modulus [MPa]", "secant_modulus[Pa]", True, None),
           ("unloading modulus [MPa]", "unloading_modulus[Pa]", True, None),
           ("loop work [kJ/m^3]", "loop_work[J/m^3]", True, "W")]
SCALE = {"stress_peak[Pa]": 1e-3, "secant_modulus[Pa]": 1e-6, "unloading_modulus[Pa]": 1e-6,
         "loop_work[J/m^3]": 1e-3}


def collect(folders: list[str], labels: list[str] | None) -> dict[str, an.Run]:
    """label -> run for the folders given (a main-job folder gives its cases)."""
    if labels and len(labels) != len(folders):
        raise SystemExit(f"--label given {len(labels)} time(s) for {len(folders)} folder(s): one label per folder")
    runs: dict[str, an.Run] = {}
    for k, f in enumerate(folders):
        folder = Path(f)
        name = labels[k] if labels else folder.name
        if (folder / MAIN_FILE).exists():
            main = json.loads((folder / MAIN_FILE).read_text())
            for case, sub in main["cases"].items():
                runs[f"{name}/{case}"] = an.Run.load(folder / sub)
        elif (folder / "cyclic.txt").exists():
            runs[name] = an.Run.load(folder)
        else:
            raise SceneError(f"{folder}: neither a cyclic-test folder (cyclic.txt) nor a main-job folder ({MAIN_FILE})")
    if len(runs) < 2:
        raise SystemExit("compare needs at least two runs")
    if len(set(runs)) != len(runs):
        raise SystemExit("two runs have the same label: give --label")
    return runs


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def differences(runs: dict[str, an.Run]) -> tuple[list[tuple[str, list]], list[tuple[str, list]]]:
    """(scene keys, deck variables) whose values differ between the runs: (name, value per run)."""
    scenes = [_flat(scene_summary(r.scene)) if r.scene else {} for r in runs.values()]
    for s in scenes:
        s.pop("source", None)
    variables = [r.variables if r.record else {"(not recorded)": "-"} for r in runs.values()]

    def differing(dicts):
        keys = sorted(set().union(*dicts))
        return [(k, [d.get(k, "-") for d in dicts]) for k in keys if len({str(d.get(k, "-")) for d in dicts}) > 1]
    return differing(scenes), [(k, v) for k, v in differing(variables) if k not in PLACES]


def noise_floor() -> dict:
    if ACCURACY_FILE.exists():
        return json.loads(ACCURACY_FILE.read_text()).get("noise_floor", {})
    return {}


def _fmt(x, scale: float = 1.0) -> str:
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "-"
    return f"{x * scale:.4g}"


def _cell(v) -> str:
    """A table cell: numbers to 10 significant digits (0.30000000000000004 -> 0.3), text as it is."""
    return f"{v:.10g}" if isinstance(v, float) else str(v)


def metrics_table(summaries: dict[str, dict], noise: dict) -> list[str]:
    labels = list(summaries)
    ref = labels[0]
    ncyc = max(len(s["cycles"]) for s in summaries.values())
    head = ("| cycle | metric | " + " | ".join(f"`{l}`" for l in labels) + " | " +
            " | ".join(f"`{l}` - `{ref}`" for l in labels[1:]) + " | twin-run scatter |")
    lines = [head, "|" + "---|" * (3 + 2 * len(labels) - 1)]
    for c in range(ncyc):
        for label, key, relative, nkey in METRICS:
            vals = [s["cycles"][c][key] if c < len(s["cycles"]) else None for s in summaries.values()]
            sc = SCALE.get(key, 1.0)
            diffs = []
            for v in vals[1:]:
                if v is None or vals[0] is None:
                    diffs.append("-")
                elif relative and vals[0] != 0:
                    diffs.append(f"{_fmt(v - vals[0], sc)} ({100 * (v / vals[0] - 1):+.1f} %)")
                else:
                    diffs.append(_fmt(v - vals[0], sc))
            scatter = f"{100 * noise[nkey]:.1f} %" if nkey and nkey in noise else "-"
            lines.append(f"| {c + 1} | {label} | " + " | ".join(_fmt(v, sc) for v in vals) + " | " +
                         " | ".join(diffs) + f" | {scatter} |")
    return lines


def figures(runs: dict[str, an.Run], out: Path) -> dict[str, Path]:
    paths = {}
    fig, ax = plt.subplots(figsize=(7.5, 5), constrained_layout=True)
    for (label, r), col in zip(runs.items(), COLOURS * 4):
        ax.plot(r.strain, r.stress / 1e3, color=col, lw=1, label=f"{label} (B = {r.geometry.B:g} m, H = {r.geometry.H:g} m)")
    ax.set_xlabel("vertical strain of the bag [-]")
    ax.set_ylabel("vertical stress on the plate [kPa]")
    ax.set_title("stress-strain loops", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    paths["compare_loops"] = _save(fig, out / "compare_loops.png")

    fig, ax = plt.subplots(figsize=(7.5, 5), constrained_layout=True)
    for (label, r), col in zip(runs.items(), COLOURS * 4):
        ax.plot(r.strain, r.tension, color=col, lw=1, label=f"{label}: DEM")
        order = np.argsort(r.strain)
        ax.plot(r.strain[order], an.tension_prediction(r)["constant_area"][order], "--", color=col, lw=0.8,
                label=f"{label}: Eq. 14-15 for its bag")
    ax.set_xlabel("vertical strain of the bag [-]")
    ax.set_ylabel("bag tension T [N/m]")
    ax.set_title("mean bag tension against strain", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    paths["compare_tension"] = _save(fig, out / "compare_tension.png")

    fig, ax = plt.subplots(figsize=(6, 5.5), constrained_layout=True)
    top = 0.0
    for (label, r), col in zip(runs.items(), COLOURS * 4):
        tc = an.tension_at_peaks(r)
        x, y = [t.T_eq15 for t in tc], [t.T_dem for t in tc]
        ax.plot(x, y, "o", color=col, label=f"{label} (cycles 1-{len(tc)})")
        top = max([top, *x, *y])
    ax.plot([0, 1.05 * top], [0, 1.05 * top], "k:", lw=1, label="DEM = Eq. 15")
    ax.set_xlabel("Eq. 15 (constant area) at the peak strain [N/m]")
    ax.set_ylabel("DEM mean bag tension at the peak [N/m]")
    ax.set_title("tension at the load peaks against Eq. 15", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    paths["compare_eq15"] = _save(fig, out / "compare_eq15.png")
    return paths


def _save(fig, path: Path) -> Path:
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def compare(runs: dict[str, an.Run], out: Path, with_figures: bool = True) -> dict[str, Path]:
    out.mkdir(parents=True, exist_ok=True)
    summaries = {label: run_summary(r) for label, r in runs.items()}
    scene_diff, var_diff = differences(runs)
    noise = noise_floor()
    labels = list(runs)
    lines = [f"# Comparison of {len(runs)} cyclic runs", "",
             f"Made by `python3 -m soilbag compare` on {time.strftime('%Y-%m-%d %H:%M')}. Runs: " +
             "; ".join(f"`{l}` = {r.folder}" for l, r in runs.items()) + ".", ""]
    lines += ["## What differs", "", "Scene descriptions (the generated samples):", ""]
    if scene_diff:
        lines += ["| quantity | " + " | ".join(f"`{l}`" for l in labels) + " |", "|" + "---|" * (1 + len(labels))]
        lines += [f"| {k} | " + " | ".join(_cell(v) for v in vals) + " |" for k, vals in scene_diff]
    else:
        lines.append("The same scene (every geometric quantity, the soil, the seed and the materials include).")
    lines += ["", "Deck variables (as the runs used them; file and folder names left out):", ""]
    if var_diff:
        lines += ["| variable | " + " | ".join(f"`{l}`" for l in labels) + " |", "|" + "---|" * (1 + len(labels))]
        lines += [f"| {k} | " + " | ".join(_cell(v) for v in vals) + " |" for k, vals in var_diff]
    else:
        lines.append("The same deck variables.")
    lines += ["", "## Per-cycle metrics", "",
              f"Differences from `{labels[0]}`. One DEM run is one draw of a chaotic system: the last column is the "
              "rms difference between twin runs that differ by round-off only (the accuracy study's noise floor, "
              "docs/accuracy.md, measured on the paper's bag); a difference within it is not a finding.", ""]
    lines += metrics_table(summaries, noise)
    lines += ["", "## Tension at the load peaks against Eq. 15 (each run's own bag)", "",
              "| run | cycle | strain | T DEM [N/m] | Eq. 15 [N/m] | Eq. 15 / DEM | Eq. 15 / (DEM - T start) |",
              "|---|---|---|---|---|---|---|"]
    for label, s in summaries.items():
        for t in s["tension_at_peaks"]:
            lines.append(f"| `{label}` | {t['cycle[-]']} | {_fmt(t['strain[-]'])} | {_fmt(t['T_dem[N/m]'])} | "
                         f"{_fmt(t['T_eq15_constant_area[N/m]'])} | {_fmt(t['ratio_eq15_to_dem[-]'])} | "
                         f"{_fmt(t['ratio_eq15_to_gained[-]'])} |")
    lines += ["", "## Leak checks", "", "| run | soil outside (max) | bonds beyond the limit (max) | largest bond "
              "strain | leak events |", "|---|---|---|---|---|"]
    for label, s in summaries.items():
        lk = s["leaks"]
        if not lk.get("recorded"):
            lines.append(f"| `{label}` | not in the outputs | - | - | {len(lk.get('events', []))} |")
        else:
            lines.append(f"| `{label}` | {lk['outside_max[-]']} | {lk['stretched_max[-]']} | "
                         f"{_fmt(lk['strain_max[-]'])} | {len(lk['events'])} |")
    paths = figures(runs, out) if with_figures else {}
    if paths:
        lines += ["", "## Figures", ""] + [f"![{k}]({p.name})" for k, p in paths.items()]
    md = out / "compare.md"
    md.write_text("\n".join(lines) + "\n")
    js = out / "compare.json"
    js.write_text(to_json({"format": "soilbag comparison 1", "runs": summaries,
                           "scenes": {l: scene_summary(r.scene) for l, r in runs.items()},
                           "scene_differences": {k: v for k, v in scene_diff},
                           "variable_differences": {k: v for k, v in var_diff}, "noise_floor": noise}))
    return {"report": md, "summary": js, **paths}


def main(argv: list[str] | None = None) -> int:
    from ..io.options import Parser, existing_folder, folder_to_write
    p = Parser(prog="python3 -m soilbag compare", description=__doc__,
               formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("folders", nargs="+", type=existing_folder, help="cyclic-test or main-job folders")
    p.add_argument("--label", action="append", default=None, help="a label per folder, in order (default: its name)")
    p.add_argument("--out", type=folder_to_write, default="compare", help="folder for compare.md, compare.json and the figures (./compare)")
    p.add_argument("--no-figures", action="store_true")
    a = p.parse_args(argv)
    if len(a.folders) < 2:
        p.error(f"compare needs at least two run folders, got {len(a.folders)}")
    if a.label is not None and len(a.label) != len(a.folders):
        p.error(f"--label given {len(a.label)} time(s) for {len(a.folders)} folder(s): one label per folder")
    start = time.monotonic()
    try:
        runs = collect(a.folders, a.label)
        paths = compare(runs, Path(a.out), not a.no_figures)
    except (SceneError, FileNotFoundError, ReaderError) as e:
        print(f"python3 -m soilbag compare: error: {e}", file=sys.stderr)
        return 2
    for name, path in paths.items():
        print(f"{name + ':':<17} {path}")
    print(f"compared {len(runs)} runs in {time.monotonic() - start:.1f} s")
    return 0


if __name__ == "__main__":
    from ..io.options import guarded
    sys.exit(guarded(main, prog="python3 -m soilbag compare"))

"""``python3 -m soilbag post FOLDER``: tables, figures, the report and the
machine-readable summary of one run folder.

FOLDER is one of
* a main-job folder (``python3 -m soilbag run``: main.json, a prepared sample and
  its cyclic cases): the job's report.md, figures and summary.json, as the main
  job writes them;
* a cyclic-test folder (decks/soilbag_cyclic: cyclic.txt): report.md, figures and
  summary.json of that run, with its prepared sample when the run record names it;
* a failure-test folder (decks/soilbag_failure: failure.txt): report.md (the peak,
  the tear, the strength formula beside it), failure_summary.json and figures;
* a structure folder (decks/soilbag_structure: structure.txt): report.md, the
  picture of the structure coloured by bag tension, every bag over time, the
  load-settlement curve and structure_summary.json (soilbag.presentation.structure);
* a preparation folder (decks/sample_prep: prep_state.txt): report.md and
  summary.json of the sample.

The geometry comes only from the folder's scene description (scene.json): a
folder without one is refused with a message that says how to make it.  The
summary's keys are documented in docs/your_own_bag.md.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from ..analysis import cyclic as an
from ..analysis import findings as fd
from ..analysis.prep import PrepSummary, summarize
from ..analysis.summary import summary, to_json
from ..io.readers import ReaderError
from ..io.scene import SceneError
from ..io.scene import load as load_scene
from ..model.calibration import soil_strength
from . import figures
from .report import prep_report, write_report

MAIN_FILE = "main.json"


def kind(folder: Path) -> str:
    folder = Path(folder)
    if not folder.is_dir():
        raise SceneError(f"{folder}: no such folder")
    if (folder / MAIN_FILE).exists():
        return "main"
    if (folder / "cyclic.txt").exists():
        return "cyclic"
    if (folder / "failure.txt").exists():
        return "failure"
    if (folder / "structure.txt").exists():
        return "structure"
    if (folder / "prep_state.txt").exists():
        return "prep"
    raise SceneError(f"{folder}: no outputs to post-process (main.json of `python3 -m soilbag run`, cyclic.txt of "
                     "decks/soilbag_cyclic, failure.txt of decks/soilbag_failure, structure.txt of "
                     "decks/soilbag_structure or prep_state.txt of decks/sample_prep)")


def make_figures(runs: dict[str, an.Run], out: Path) -> dict[str, Path]:
    """The paper's figures of the first run (snapshots when it took them), the
    loops of every run."""
    run = next(iter(runs.values()))
    figs = {}
    if all(k in run.snapshots for k in (1, 2, 3)):
        figs["fig5_force_chains"] = figures.force_chains(run, out / "fig5_force_chains.png")
        if 0 in run.snapshots:
            figs["fig6_displacements"] = figures.displacement_vectors(run, out / "fig6_displacements.png")
    figs["fig7_tension_strain"] = figures.tension_strain(run, out / "fig7_tension_strain.png")
    figs["fig8_soil_stress"] = figures.soil_stresses(run, out / "fig8_soil_stress.png")
    figs["fig9_12_hysteresis"] = figures.hysteresis(
        [(f"{label}: plate-bag friction {r.variables.get('mu_bw', '?')}", r) for label, r in runs.items()],
        out / "fig9_12_hysteresis.png")
    figs["area_strain"] = figures.area_strain(run, out / "area_strain.png")
    return figs


def _prep_of(run: an.Run) -> PrepSummary | None:
    """The prepared sample a cyclic run started from: the scene folder of its record."""
    if "scenedir" not in run.variables:
        return None
    folder = Path(run.variables["scenedir"])
    if not folder.is_absolute():
        folder = Path(run.record.get("cwd", ".")) / folder
    return summarize(folder) if (folder / "prep_state.txt").exists() else None


# the engine that ran the decks (soilbag.io.runner.ENGINES), as the reports name it
ENGINE_NAMES = {"liggghts": "LIGGGHTS 3.8 (build/liggghts-soilbag)",
                "lammps": "LAMMPS 29 Sep 2021 (build/lmp-soilbag)"}


def engine_name(engine: str | None) -> str:
    """The report's name of an engine; a record without one ran in LIGGGHTS (the
    only engine before the LAMMPS driver)."""
    return ENGINE_NAMES.get(engine or "liggghts", str(engine))


def post_main(folder: Path, strength: dict | None = None, with_figures: bool = True,
              made_by: str | None = None) -> dict[str, Path]:
    """The main job's report, figures and summary from its folder (main.json)."""
    main = json.loads((folder / MAIN_FILE).read_text())
    runs = {label: an.Run.load(folder / sub) for label, sub in main["cases"].items()}
    prep = summarize(folder / main["prep"]["folder"])
    scene = next(iter(runs.values())).scene
    figs = make_figures(runs, folder) if with_figures else {}
    walls = main.get("walls", {})
    if made_by is None:
        made_by = (f"Made by `{main.get('command', 'python3 -m soilbag run')}` on {main.get('date', '?')}, "
                   f"{main.get('machine', '?')}, {main.get('np', '?')} MPI rank(s)" +
                   (f" (the cyclic cases side by side, {main.get('case_np')} rank(s) each)"
                    if main.get("side_by_side") else "") + ", engine "
                   f"{engine_name(main.get('engine'))}. Total wall time "
                   f"{main.get('wall_total_s', 0) / 60:.1f} min (" +
                   ", ".join(f"{k} {v:.0f} s" for k, v in walls.items()) + "). Post-processed by "
                   f"`python3 -m soilbag post {folder}` on {time.strftime('%Y-%m-%d %H:%M')}.")
    report = write_report(folder / "report.md", runs, figs, strength, prep=prep,
                          prep_info={"seed": main["prep"]["seed"], "rejected": main["prep"].get("rejected", [])},
                          title="Soilbag under cyclic compression: DEM against the paper's formulas", made_by=made_by)
    summ = folder / "summary.json"
    summ.write_text(to_json(summary(scene, runs, prep, {"main": main, "findings": fd.criteria(runs, strength)})))
    return {"report": report, "summary": summ, **figs}


def post_cyclic(folder: Path, strength: dict | None = None, with_figures: bool = True) -> dict[str, Path]:
    run = an.Run.load(folder)
    runs = {folder.name: run}
    prep = _prep_of(run)
    figs = make_figures(runs, folder) if with_figures else {}
    rec = run.record
    made_by = (f"Run `{rec['command']}` ({rec['started']}, {rec['np']} rank(s), engine "
               f"{engine_name(rec.get('engine'))}, {rec['wall_s']:.0f} s, exit {rec['returncode']}). " if rec else
               "No run record (run_soilbag_cyclic.json): the deck ran without `python3 -m soilbag deck`, so the "
               "variables it used are not known beyond its outputs. ")
    made_by += f"Post-processed by `python3 -m soilbag post {folder}` on {time.strftime('%Y-%m-%d %H:%M')}."
    report = write_report(folder / "report.md", runs, figs, strength, prep=prep,
                          title=f"Cyclic test `{folder.name}`: DEM against the paper's formulas", made_by=made_by)
    summ = folder / "summary.json"
    summ.write_text(to_json(summary(run.scene, runs, prep, {"findings": fd.criteria(runs, strength)})))
    return {"report": report, "summary": summ, **figs}


def post_prep(folder: Path) -> dict[str, Path]:
    scene = load_scene(folder)
    prep = summarize(folder, scene)
    report = prep_report(folder / "report.md", prep, scene,
                         f"Post-processed by `python3 -m soilbag post {folder}` on {time.strftime('%Y-%m-%d %H:%M')}.")
    summ = folder / "summary.json"
    summ.write_text(to_json(summary(scene, {}, prep)))
    return {"report": report, "summary": summ}


def post(folder: str | Path, with_figures: bool = True) -> dict[str, Path]:
    """Post-processes a run folder (main job, cyclic test or preparation); the
    paths written.  SceneError for a folder without a scene description."""
    folder = Path(folder).resolve()
    k = kind(folder)
    if k == "structure":
        from .structure import post_structure
        return post_structure(folder)
    if k == "main":
        return post_main(folder, soil_strength(), with_figures)
    if k == "cyclic":
        return post_cyclic(folder, soil_strength(), with_figures)
    if k == "failure":
        from ..analysis.failure import post_failure
        return post_failure(folder)
    return post_prep(folder)


def main(argv: list[str] | None = None) -> int:
    from ..io.options import Parser, existing_folder
    p = Parser(prog="python3 -m soilbag post", description=__doc__,
               formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("folder", type=existing_folder,
                   help="a run folder: the main job's, a cyclic test's, a failure test's or a preparation's")
    p.add_argument("--no-figures", action="store_true", help="tables, report and summary only")
    a = p.parse_args(argv)
    start = time.monotonic()
    try:
        paths = post(a.folder, not a.no_figures)
    except (SceneError, FileNotFoundError, ReaderError) as e:
        print(f"python3 -m soilbag post: error: {e}", file=sys.stderr)
        return 2
    for name, path in paths.items():
        print(f"{name + ':':<22} {path}")
    print(f"post-processed in {time.monotonic() - start:.1f} s")
    return 0


if __name__ == "__main__":
    from ..io.options import guarded
    sys.exit(guarded(main, prog="python3 -m soilbag post"))

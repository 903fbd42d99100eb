"""The paper's cyclic test over an ensemble of independently generated and
prepared samples (issue 13, item 3)::

    python3 -m soilbag ensemble --out runs/ensemble --seeds 1 2 3 4 5 6 7 8   (make ensemble)

Each seed is one main job (``python3 -m soilbag run --seed S --tries 1``, in
<out>/seed_<S>: its own generated sample, preparation and cyclic cases, itself
resumable); the ensemble keeps a restart point per finished seed
(<out>/run_state.json), so a stopped ensemble run again with the same options
redoes nothing that finished.  Every per-cycle output of the main job's summary
(peak and residual strain, peak stress, loop work, tension at the peak, Eq. 4
differences, soil outside the bag) gets its mean, standard deviation and 95 %
interval of the mean over the seeds (soilbag.analysis.statistics) in
results.json and results.md.  This is the sample-to-sample scatter; the
round-off scatter of one sample (twin runs) is docs/accuracy.md's.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

from ..analysis import findings as fd
from ..analysis.summary import ENSEMBLE_OUTPUTS as OUTPUTS
from ..analysis.summary import comparable_settings
from ..analysis.statistics import Interval, combined_verdict, interval, verdict
from ..presentation.report import findings_table

def seed_values(summary: dict) -> dict:
    """{(case, cycle, key): value} of one seed's summary.json, and the leaks."""
    out = {}
    for case, run in summary["runs"].items():
        for block, key, *_ in OUTPUTS:
            for row in run.get(block, []):
                out[(case, int(row["cycle[-]"]), key)] = row.get(key)
        out[(case, 0, "outside_end[-]")] = run.get("leaks", {}).get("outside_end[-]")
    for key, value in (summary.get("findings") or {}).items():
        out[(FINDINGS_CASE, 0, key)] = value
    return out


FINDINGS_CASE = "findings"     # the rows of the findings' criteria (soilbag.analysis.findings)


def judge(rows: list[dict]) -> list[dict]:
    """The paper's findings over the ensemble: each criterion's verdict from the 95 %
    interval of its mean, each finding's from its criteria (all must hold)."""
    by_key = {r["output"]: r for r in rows if r["case"] == FINDINGS_CASE}
    out = []
    for number, text in fd.FINDINGS.items():
        crits = []
        for c in (c for c in fd.CRITERIA if c.finding == number):
            r = by_key.get(c.key)
            iv = Interval(r["n"], r["mean"], r["sd"], r["ci95"]) if r else Interval(0, *(3 * [float("nan")]))
            crits.append({"key": c.key, "meaning": c.meaning, "claim": c.claim, "threshold": c.threshold,
                          **iv.as_dict(), "verdict": verdict(iv, c.threshold, c.claim)})
        out.append({"finding": number, "text": text, "criteria": crits,
                    "verdict": combined_verdict(x["verdict"] for x in crits)})
    return out


def aggregate(per_seed: dict[int, dict]) -> list[dict]:
    """One row per (case, cycle, output): the values of every seed and their interval."""
    keys = sorted({k for v in per_seed.values() for k in v}, key=lambda k: (k[0], k[1], k[2]))
    rows = []
    for case, cycle, key in keys:
        values = {s: v.get((case, cycle, key)) for s, v in per_seed.items()}
        iv = interval([x for x in values.values() if x is not None])
        rows.append({"case": case, "cycle": cycle, "output": key, "values": values, **iv.as_dict()})
    return rows


# the accuracy study's round-off twins (postproc/soilbag/data/accuracy.json, noise_floor: the largest
# relative difference of two runs of one sample that differ by round-off; absolute for the Eq. 4 differences)
TWIN_KEYS = {"strain_peak[-]": "eps_peak", "strain_residual[-]": "eps_res", "loop_work[J/m^3]": "W",
             "T_dem[N/m]": "T_peak", "dyy[-]": "dyy", "dxx[-]": "dxx"}


def twin_noise(equilibrium_control: bool = False) -> dict:
    """The round-off twins' differences of the settings the ensemble ran: the
    quasi-static study's (postproc/soilbag/data/quasistatic.json) under equilibrium
    control, the accuracy study's (accuracy.json) for continuous loading."""
    from ..model.calibration import ACCURACY_FILE, QUASISTATIC_FILE
    try:
        return json.loads((QUASISTATIC_FILE if equilibrium_control else ACCURACY_FILE).read_text()).get("noise_floor", {})
    except (OSError, ValueError):
        return {}


def under_equilibrium_control(summary: dict) -> bool:
    """Whether a seed's cases loaded under equilibrium control (eq_ratio or eq_rate > 0)."""
    def on(v):
        return float(v.get("eq_ratio", 0) or 0) > 0 or float(v.get("eq_rate", 0) or 0) > 0
    return any(on(r.get("variables", {})) for r in summary["runs"].values())


def markdown(rows: list[dict], provenance: dict, noise: dict | None = None) -> list[str]:
    labels = {key: (label, unit, scale) for _, key, label, unit, scale in OUTPUTS}
    labels["outside_end[-]"] = ("soil disks outside the bag at the end", "-", 1.0)
    noise = twin_noise() if noise is None else noise
    lines = [f"# The paper's cyclic test over {provenance['seeds']} samples", "",
             f"`{provenance['command']}`, {provenance['date']}, {provenance['machine']}. Means over the samples "
             "± the 95 % interval of the mean (Student's t), the standard deviation (sd) and the coefficient of "
             "variation (cv = sd / |mean|): the sample-to-sample scatter; beside it the round-off scatter of one "
             "sample, the rms difference of the study's round-off twins at these settings (docs/quasistatic.md under "
             "equilibrium control, docs/accuracy.md for continuous loading; relative, for the Eq. 4 differences "
             "absolute, in their own unit).", ""]
    if provenance.get("partial"):
        lines += [f"**Partial**: the seeds finished so far ({', '.join(map(str, provenance['seed_list']))}) of the "
                  f"{len(provenance['planned_seeds'])} planned; the ensemble goes on when its command is run again.",
                  ""]
    lines += [
             "| case | cycle | output | n | mean | ± 95 % | sd | cv | round-off twins |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["case"] == FINDINGS_CASE:
            continue
        label, unit, scale = labels.get(r["output"], (r["output"], "", 1.0))
        cv = abs(r["sd"] / r["mean"]) if r["n"] > 1 and r["mean"] else float("nan")
        twin = noise.get(TWIN_KEYS.get(r["output"], ""))
        twin_text = "-" if twin is None else (f"{twin:.3f}" if r["output"] in ("dyy[-]", "dxx[-]") else f"{twin:.1%}")
        lines.append(f"| {r['case']} | {r['cycle'] or 'end'} | {label} [{unit}] | {r['n']} | {r['mean'] / scale:.4g} | "
                     f"{r['ci95'] / scale:.3g} | {r['sd'] / scale:.3g} | {cv:.1%} | {twin_text} |")
    judged = judge(rows)
    if any(c["n"] for f in judged for c in f["criteria"]):
        lines += ["", "## The paper's findings over the samples", "",
                  "Each finding is decided by one or more criteria (soilbag.analysis.findings): a quantity of each "
                  "sample's run and a claim about it. A criterion is *reproduced* when the whole 95 % interval of its "
                  "mean lies on the claimed side of its threshold, *not reproduced* when it lies wholly on the other "
                  "side, *not decided* when it contains the threshold (this many samples cannot tell); a finding is "
                  "reproduced when all its criteria are, not reproduced when one is not.", ""]
        lines += findings_table(judged)
    return lines


def run_ensemble(out: Path, a, argv: list[str]) -> int:
    from ..io.runner import ROOT
    from .paper import RunState

    out.mkdir(parents=True, exist_ok=True)
    options = {"seeds": a.seeds, "np": a.np, "run_args": a.run_args}
    state = RunState.open(out, options, a.fresh, kind="ensemble", reuse_finished=True)
    start = time.monotonic()
    env = {**os.environ, "PYTHONPATH": str(ROOT / "postproc")}
    for k, seed in enumerate(a.seeds):
        folder = out / f"seed_{seed}"
        if str(seed) in state.data.get("seeds", {}) and (folder / "summary.json").exists():
            print(f"[{k + 1}/{len(a.seeds)}] seed {seed}: finished before (restart point), kept")
            continue
        print(f"[{k + 1}/{len(a.seeds)}] seed {seed}: the main job in {folder}", flush=True)
        t0 = time.monotonic()
        cmd = [sys.executable, "-m", "soilbag", "run", "--out", str(folder), "--seed", str(seed), "--tries", "1",
               "--np", str(a.np), *([] if a.build is None else ["--build", a.build]), *a.run_args]
        res = subprocess.run(cmd, env=env)
        if res.returncode != 0:
            print(f"python3 -m soilbag ensemble: seed {seed}: the main job failed (exit {res.returncode}); the "
                  "finished seeds are restart points: fix the cause and run the same command again", file=sys.stderr)
            return res.returncode
        state.save(seeds={**state.data.get("seeds", {}), str(seed): time.monotonic() - t0})
    write_results(out, a, argv, {s: out / f"seed_{s}" for s in a.seeds}, list(a.seeds), state.data.get("seeds", {}),
                  time.monotonic() - start)
    state.save(finished=True)
    return 0


def write_results(out: Path, a, argv: list[str], folders: dict[int, Path], planned: list[int], wall: dict,
                  run_time: float) -> None:
    """results.json and results.md in `out` over the seeds of `folders` (seed -> its
    main job's folder: all the planned seeds, or with --results-so-far the ones
    finished so far, then marked partial), and with --publish the package's copies."""
    from ..io.runner import ROOT
    seeds = sorted(folders)
    per_seed = {s: seed_values(json.loads((folders[s] / "summary.json").read_text())) for s in seeds}
    rows = aggregate(per_seed)
    provenance = {"command": "python3 -m soilbag ensemble " + " ".join(argv),
                  "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
                  "machine": f"{platform.node()} ({platform.machine()}, {os.cpu_count()} cores)",
                  "seeds": len(seeds), "seed_list": seeds, "planned_seeds": sorted(planned),
                  "partial": seeds != sorted(planned), "wall_s": wall, "run_time_s": round(run_time, 1),
                  "folders": {str(k): str(v) for k, v in folders.items()}}
    first = json.loads((folders[seeds[0]] / "summary.json").read_text())
    options = {"seeds": a.seeds, "np": a.np, "run_args": a.run_args}
    text = json.dumps({"provenance": provenance, "options": options,
                       "settings": comparable_settings(first.get("scene"), {c: r.get("variables", {})
                                                                            for c, r in first["runs"].items()}),
                       "rows": [{**r, "values": {str(k): v for k, v in r["values"].items()}} for r in rows],
                       "findings": judge(rows)}, indent=1) + "\n"
    (out / "results.json").write_text(text)
    (out / "results.md").write_text("\n".join(markdown(rows, provenance, twin_noise(under_equilibrium_control(first))))
                                    + "\n")
    if a.publish:
        from ..model.calibration import ENSEMBLE_FILE
        for path in (ENSEMBLE_FILE, ROOT / "docs" / "ensemble_results.json"):
            path.write_text(text)
            print(f"published: {path}")
    print(f"results: {out / 'results.json'}, {out / 'results.md'}"
          + (f" (partial: {len(seeds)} of the {len(planned)} seeds)" if provenance["partial"] else ""))


def finished_seeds(out: Path, np_: int, run_args: list[str], seeds: list[int] | None = None) -> tuple[dict, list, dict]:
    """(seed -> folder, planned seeds, wall times) of the seeds an ensemble folder has
    finished, from its restart points, read only (the ensemble may be running and
    saving them meanwhile).  Its ranks and main-job options must be `np_`, `run_args`
    (and its seeds `seeds` when given)."""
    from .paper import STATE_FILE
    path = out / STATE_FILE
    if not path.exists():
        raise SystemExit(f"python3 -m soilbag ensemble: {out} holds no ensemble (no {STATE_FILE})")
    try:
        data = json.loads(path.read_text())
    except ValueError as e:
        raise SystemExit(f"python3 -m soilbag ensemble: {path}: not readable as JSON ({e})")
    opt = data.get("options", {})
    if opt.get("np") != np_ or opt.get("run_args") != run_args or (seeds is not None and opt.get("seeds") != seeds):
        want = {"np": np_, "run_args": run_args, **({"seeds": seeds} if seeds is not None else {})}
        raise SystemExit(f"python3 -m soilbag ensemble: {out} holds an ensemble started with other options "
                         f"({opt}; these: {want}): give the same options")
    wall = data.get("seeds", {})
    done = {int(k): out / f"seed_{k}" for k in wall if (out / f"seed_{k}" / "summary.json").exists()}
    return done, list(opt.get("seeds", [])), wall


def results_so_far(out: Path, a, argv: list[str]) -> int:
    """--results-so-far: the results over the seeds an ensemble with these options has
    finished (its restart points), and with --merge those of other ensemble folders of
    the same ranks and main-job options (one ensemble run in parallel pieces), without
    running anything."""
    folders, planned, wall = finished_seeds(out, a.np, a.run_args, a.seeds)
    for other in a.merge:
        more, more_planned, more_wall = finished_seeds(other.resolve(), a.np, a.run_args)
        both = sorted(set(more) & set(folders))
        if both:
            raise SystemExit(f"python3 -m soilbag ensemble: --merge {other}: seed(s) {', '.join(map(str, both))} "
                             f"are also finished in {out}: each seed once")
        folders.update(more)
        planned = sorted(set(planned) | set(more_planned))
        wall = {**wall, **more_wall}
    if len(folders) < 2:
        raise SystemExit(f"python3 -m soilbag ensemble: {out}: {len(folders)} seed(s) finished so far; an interval "
                         "needs 2")
    write_results(out, a, argv, folders, planned, wall, 0.0)
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    from ..io.options import Parser, check_build, folder_to_write, nonnegative_int, positive_int
    p = Parser(prog="python3 -m soilbag ensemble", description=__doc__,
               formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=folder_to_write, default=Path("runs/ensemble"), help="ensemble folder")
    p.add_argument("--seeds", type=nonnegative_int, nargs="+", default=list(range(1, 9)),
                   help="generator seeds, one sample each (default 1 to 8)")
    p.add_argument("--np", type=positive_int, default=2, help="MPI ranks of each main job (default 2)")
    p.add_argument("--build", default=None, help="build folder holding liggghts-soilbag")
    p.add_argument("--fresh", action="store_true", help="start again: ignore the restart points in --out")
    p.add_argument("--results-so-far", action="store_true",
                   help="run nothing: write the results over the seeds finished so far (marked partial)")
    p.add_argument("--merge", type=Path, nargs="+", default=[], metavar="FOLDER",
                   help="with --results-so-far: also the finished seeds of these ensemble folders (the same --np and "
                        "main-job options, other seeds: one ensemble run in parallel pieces)")
    p.add_argument("--publish", action="store_true",
                   help="also write the results to postproc/soilbag/data/ensemble.json (which the main job's report "
                        "sets every run beside) and docs/ensemble_results.json (make ensemble does)")
    p.add_argument("run_args", nargs=argparse.REMAINDER,
                   help="after --: options of every main job (python3 -m soilbag run --help), e.g. -- --cycles 1 "
                        "--B 0.2 --H 0.06 --count 100")
    a = p.parse_args(argv)
    if a.run_args and a.run_args[0] == "--":
        a.run_args = a.run_args[1:]
    if len(set(a.seeds)) != len(a.seeds):
        p.error(f"--seeds: each seed once, got {' '.join(map(str, a.seeds))}")
    bad = [x for x in a.run_args if x in ("--seed", "--tries", "--out", "--np")]
    if bad:
        p.error(f"{bad[0]} is the ensemble's own (give --seeds / --out / --np to the ensemble)")
    if a.merge and not a.results_so_far:
        p.error("--merge needs --results-so-far (it combines finished seeds; it runs nothing)")
    if a.results_so_far:
        return results_so_far(a.out.resolve(), a, argv)
    check_build(p, a.build)
    return run_ensemble(a.out.resolve(), a, argv)


if __name__ == "__main__":
    from ..io.options import guarded
    sys.exit(guarded(main, prog="python3 -m soilbag ensemble"))

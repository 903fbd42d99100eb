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

from ..analysis.statistics import interval

# per-cycle outputs of the main job's summary.json: (block, key, label, unit, scale)
OUTPUTS = [("cycles", "strain_peak[-]", "peak strain", "-", 1.0),
           ("cycles", "strain_residual[-]", "residual strain", "-", 1.0),
           ("cycles", "stress_peak[Pa]", "peak plate stress", "kPa", 1e3),
           ("cycles", "loop_work[J/m^3]", "work per cycle (loop area)", "kJ/m^3", 1e3),
           ("tension_at_peaks", "T_dem[N/m]", "bag tension at the peak", "N/m", 1.0),
           ("eq4_at_peaks", "dyy[-]", "Eq. 4 difference, yy", "-", 1.0),
           ("eq4_at_peaks", "dxx[-]", "Eq. 4 difference, xx", "-", 1.0)]


def seed_values(summary: dict) -> dict:
    """{(case, cycle, key): value} of one seed's summary.json, and the leaks."""
    out = {}
    for case, run in summary["runs"].items():
        for block, key, *_ in OUTPUTS:
            for row in run.get(block, []):
                out[(case, int(row["cycle[-]"]), key)] = row.get(key)
        out[(case, 0, "outside_end[-]")] = run.get("leaks", {}).get("outside_end[-]")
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


def twin_noise() -> dict:
    from ..model.calibration import ACCURACY_FILE
    try:
        return json.loads(ACCURACY_FILE.read_text()).get("noise_floor", {})
    except (OSError, ValueError):
        return {}


def markdown(rows: list[dict], provenance: dict) -> list[str]:
    labels = {key: (label, unit, scale) for _, key, label, unit, scale in OUTPUTS}
    labels["outside_end[-]"] = ("soil disks outside the bag at the end", "-", 1.0)
    noise = twin_noise()
    lines = [f"# The paper's cyclic test over {provenance['seeds']} samples", "",
             f"`{provenance['command']}`, {provenance['date']}, {provenance['machine']}. Means over the samples "
             "± the 95 % interval of the mean (Student's t), the standard deviation (sd) and the coefficient of "
             "variation (cv = sd / |mean|): the sample-to-sample scatter; beside it the round-off scatter of one "
             "sample, the largest difference of the accuracy study's twin runs (relative; for the Eq. 4 differences, "
             "absolute, in their own unit).", "",
             "| case | cycle | output | n | mean | ± 95 % | sd | cv | round-off twins |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        label, unit, scale = labels.get(r["output"], (r["output"], "", 1.0))
        cv = abs(r["sd"] / r["mean"]) if r["n"] > 1 and r["mean"] else float("nan")
        twin = noise.get(TWIN_KEYS.get(r["output"], ""))
        twin_text = "-" if twin is None else (f"{twin:.3f}" if r["output"] in ("dyy[-]", "dxx[-]") else f"{twin:.1%}")
        lines.append(f"| {r['case']} | {r['cycle'] or 'end'} | {label} [{unit}] | {r['n']} | {r['mean'] / scale:.4g} | "
                     f"{r['ci95'] / scale:.3g} | {r['sd'] / scale:.3g} | {cv:.1%} | {twin_text} |")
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
    per_seed = {s: seed_values(json.loads((out / f"seed_{s}" / "summary.json").read_text())) for s in a.seeds}
    rows = aggregate(per_seed)
    provenance = {"command": "python3 -m soilbag ensemble " + " ".join(argv),
                  "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
                  "machine": f"{platform.node()} ({platform.machine()}, {os.cpu_count()} cores)",
                  "seeds": len(a.seeds), "wall_s": state.data.get("seeds", {}),
                  "run_time_s": round(time.monotonic() - start, 1)}
    (out / "results.json").write_text(json.dumps({"provenance": provenance, "options": options,
                                                   "rows": [{**r, "values": {str(k): v for k, v in r["values"].items()}}
                                                            for r in rows]}, indent=1) + "\n")
    (out / "results.md").write_text("\n".join(markdown(rows, provenance)) + "\n")
    state.save(finished=True)
    print(f"results: {out / 'results.json'}, {out / 'results.md'}")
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
    check_build(p, a.build)
    return run_ensemble(a.out.resolve(), a, argv)


if __name__ == "__main__":
    from ..io.options import guarded
    sys.exit(guarded(main, prog="python3 -m soilbag ensemble"))

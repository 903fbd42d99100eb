"""Cost of fix timestep/critical's estimate on a 10,000-disk 2D packing, one rank.

Blocks alternate without the fix and with it re-estimating at every step
(`every 1`), inside one engine run; the fix does not change the trajectory.  Its
own time from `modify_timing on` over the steps of a block is the cost of one
estimate; the overhead of the decks' setting (`every 1000`, the cyclic test:
every 10000) is that cost over 1000 steps.
"""
from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from benchlib import blocks, median  # noqa: E402
from soilbag.io.runner import ROOT, run_deck  # noqa: E402


def run(out: Path, build: str, quick: bool) -> str:
    steps, reps = (200, 2) if quick else (1000, 5)
    res = run_deck(HERE / "in.bench_dtc", out, np=1, build=build, timeout=3600,
                   variables={"libdir": ROOT / "decks" / "lib", "steps": steps, "reps": reps, "every": 1})
    (out / "screen.txt").write_text(res.output)
    bl = blocks(out / "log.liggghts")
    per_estimate = [b["fix"]["dtc"] / b["steps"] for b in bl if b["label"] == "with"]
    step = [b["loop"] / b["steps"] for b in bl if b["label"] == "without"]
    pair = [b["timer"]["Pair"] / b["steps"] for b in bl if b["label"] == "without"]
    est, st, pr = median(per_estimate), median(step), median(pair)
    return ("## fix timestep/critical: cost of the estimate (10,000 disks, 2D, 1 rank)\n\n"
            "Command: `make bench` (or `bench/run_benchmarks.py --only timestep_critical_cost`).\n\n"
            "| one estimate [ms] | in pair-force computations | step without the fix [ms] | overhead at every 1000 "
            "| blocks |\n|---|---|---|---|---|\n"
            f"| {1e3 * est:.3f} | {est / pr:.2f} | {1e3 * st:.3f} | {100 * est / (1000 * st):.3f} % "
            f"| {len(per_estimate)} |\n")

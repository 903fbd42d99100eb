"""Cost of fix stress/region on the paper's scene (the prepared soilbag of
decks/sample_prep: 180 bag disks, 479 soil disks, 0.4 m x 0.1 m; three circular
domains), one rank, evaluated every 100 steps and every step, beside LIGGGHTS'
own compute stress/atom + compute reduce/region on the same three regions (read
by fix ave/time at the same intervals).

The scene is prepared once (geometry generator + decks/sample_prep at 2 ranks,
about 15 s) and kept in <out>/scene.  All blocks run in one engine run after a
warm-up, alternating with blocks without any measurement.  Reported per kind of block: the measuring
fix's own share of the loop time (`modify_timing on`: fix stress/region does
its whole work, the extra pair loop included, inside its post_force; for the
stock computes the time of the fix ave/time that invokes them, which misses
the pair's per-atom virial tally on those steps), the loop-time ratio to the
block without measurement just before it, and the cost per evaluation.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from benchlib import blocks, median  # noqa: E402
from soilbag.io.runner import ROOT, run_deck  # noqa: E402

KINDS = [("fix100", "stress", 100), ("fix1", "stress", 1), ("stock100", "read", 100), ("stock1", "read", 1)]
LABELS = {"fix100": "fix stress/region, every 100 steps", "fix1": "fix stress/region, every step",
          "stock100": "stress/atom + reduce/region, every 100 steps",
          "stock1": "stress/atom + reduce/region, every step"}


def prepare_scene(folder: Path, build: str) -> Path:
    """The relaxed soilbag of decks/sample_prep (made once, then reused)."""
    restart = folder / "soil_packed.restart"
    if restart.exists():
        return restart
    folder.mkdir(parents=True, exist_ok=True)
    subprocess.run([sys.executable, "-m", "soilbag", "generate", "--out", str(folder / "bag.data")], check=True,
                   env={**os.environ, "PYTHONPATH": str(ROOT / "postproc")}, capture_output=True)
    run_deck(ROOT / "decks" / "sample_prep" / "in.sample_prep", folder, np=2, build=build, timeout=3600,
             variables={"libdir": ROOT / "decks" / "lib", "out": folder})
    return restart


def run(out: Path, build: str, quick: bool) -> str:
    steps, reps, warmup = (1000, 1, 1000) if quick else (5000, 5, 2000)
    restart = prepare_scene(out / "scene", build)
    res = run_deck(HERE / "in.bench_stress", out, np=1, build=build, timeout=3600,
                   variables={"libdir": ROOT / "decks" / "lib", "steps": steps, "reps": reps, "warmup": warmup,
                              "restart": restart})
    (out / "screen.txt").write_text(res.output)
    bl = blocks(out / "log.liggghts")
    rows = []
    for label, fix, every in KINDS:
        shares, ratios, per_eval = [], [], []
        for prev, b in zip(bl, bl[1:]):
            if b["label"] != label:
                continue
            t = b["fix"].get(fix, 0.0) + (b["fix"].get("read", 0.0) if fix == "stress" else 0.0)
            shares.append(t / b["loop"])
            per_eval.append(t / (b["steps"] / every) * 1e6)
            if prev["label"] == "without":
                ratios.append(b["loop"] / prev["loop"])
        rows.append((label, median(shares), median(ratios) - 1, median(per_eval), len(shares)))
    base = [b["loop"] / b["steps"] * 1e6 for b in bl if b["label"] == "without"]
    text = ["## fix stress/region cost (prepared soilbag, 659 disks, 2D, three domains, 1 rank)\n",
            "Command: `make bench` (or `bench/run_benchmarks.py --only stress_region_overhead`); "
            "goal <= 1 % of the step time at every 100 steps.\n",
            f"Step time without measurement: {median(base):.1f} us (median of {len(base)} blocks).\n",
            "| measurement | own share of loop time | loop time vs block without | cost per evaluation [us] | blocks |",
            "|---|---|---|---|---|"]
    for label, share, ratio, cost, n in rows:
        text.append(f"| {LABELS[label]} | {100 * share:.2f} % | {100 * ratio:+.1f} % | {cost:.1f} | {n} |")
    return "\n".join(text) + "\n"

"""Cost of fix bag/chain's segment contacts (keyword 'segments') in the paper's
scene as users run it: the shipped decks, decks/sample_prep (the paper's sample,
generator seed 1, prepared once and kept in runs/bench/segments_cost/prep) and
decks/soilbag_cyclic with segments 1 and timing 1 (modify_timing on, the timing
breakdown of every 10000-step block), through the preload and the first loading
at 1 and 2 ranks.

Reported per rank count (medians over the blocks after the first, and their
range): the share of the loop time spent in the segment contacts' fix
(bag_segments, style bag/chain/segments, its own timer), beside the bonds' fix
(bag) and the pair style.  The share is a ratio inside each block of one run,
so machine-speed drifts cancel.  Goal of issue 14: <= 3 % of the loop.
"""
from __future__ import annotations

import re
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from soilbag.io.runner import ROOT, run_deck  # noqa: E402

DECKS = ROOT / "decks"
LOOP = re.compile(r"^Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps")
FIXTIME = re.compile(r"^Fix (\S+) (\S+) time \(%\) = ([0-9.eE+-]+)")
PAIR = re.compile(r"^Pair\s+time \(%\) = ([0-9.eE+-]+)")


def timing_blocks(log: Path) -> list[dict]:
    """Every run's loop time, pair time and per-fix times (modify_timing on)."""
    out: list[dict] = []
    for line in log.read_text(errors="replace").splitlines():
        if m := LOOP.match(line):
            out.append({"loop": float(m[1]), "procs": int(m[2]), "steps": int(m[3]), "fix": {}})
        elif out and (m := PAIR.match(line)):
            out[-1]["pair"] = float(m[1])
        elif out and (m := FIXTIME.match(line)):
            out[-1]["fix"][m[1]] = float(m[3])
    return [b for b in out if b["steps"] == 10000 and "bag_segments" in b["fix"]]


def prepare(folder: Path, build: str) -> Path:
    restart = folder / "soil_packed.restart"
    if restart.exists():
        return folder
    folder.mkdir(parents=True, exist_ok=True)
    subprocess.run([sys.executable, "-m", "soilbag", "generate", "--out", str(folder / "bag.data"), "--seed", "1"],
                   check=True, capture_output=True)
    run_deck(DECKS / "sample_prep" / "in.sample_prep", folder, np=2, build=build, timeout=7200,
             variables={"libdir": DECKS / "lib", "out": folder})
    return folder


def run(out: Path, build: str, quick: bool) -> str:
    blocks = 4 if quick else 14
    prep = prepare(out / "prep", build)
    rows = []
    for np_ in (1, 2):
        folder = out / f"np{np_}"
        res = run_deck(DECKS / "soilbag_cyclic" / "in.soilbag_cyclic", folder, np=np_, build=build, timeout=7200,
                       variables={"libdir": DECKS / "lib", "out": folder, "restart": prep / "soil_packed.restart",
                                  "scenedir": prep, "segments": 1, "timing": 1, "cycles": 1,
                                  "max_blocks": blocks, "snapshots": 0})
        (folder / "screen.txt").write_text(res.output)
        bl = timing_blocks(folder / "log.liggghts")[1:]  # the first block holds the run's start
        share = [b["fix"]["bag_segments"] / b["loop"] for b in bl]
        bonds = [b["fix"]["bag"] / b["loop"] for b in bl]
        pair = [b["pair"] / b["loop"] for b in bl]
        us = [b["loop"] / b["steps"] * 1e6 for b in bl]
        rows.append((np_, statistics.median(share), min(share), max(share), statistics.median(bonds),
                     statistics.median(pair), statistics.median(us), len(bl)))
    text = ["## Segment contacts' cost (fix bag/chain keyword 'segments'; the paper's scene, 659 disks)\n",
            "Command: `make bench` (or `bench/run_benchmarks.py --only segments_cost`): decks/soilbag_cyclic with "
            "`segments 1 timing 1` from the paper's prepared sample (seed 1), preload and first loading, blocks "
            "of 10000 steps; shares of the loop time from `modify_timing on`.  Goal: <= 3 %.\n",
            "| ranks | segments share of loop (median) | range | bag/chain bonds share | pair share "
            "| loop [us/step] | blocks |",
            "|---|---|---|---|---|---|---|"]
    for np_, med, lo, hi, bonds, pair, us, n in rows:
        text.append(f"| {np_} | {100 * med:.2f} % | {100 * lo:.2f}-{100 * hi:.2f} % | {100 * bonds:.2f} % "
                    f"| {100 * pair:.1f} % | {us:.0f} | {n} |")
    return "\n".join(text) + "\n"

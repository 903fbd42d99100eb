"""Cost of fix bag/chain in the paper's soilbag scene (668 disks: the bag of 180
bonded disks filled with 488 soil disks, settling under gravity), at 1 and 2
ranks, beside LIGGGHTS' bond_style harmonic on the same 180 bonds.

Blocks alternate inside one engine run: fix bag/chain alone, then with harmonic
bonds of zero stiffness added (same trajectory, full bond arithmetic).  Reported
per block kind (medians): the fix's time per bond-step (modify_timing), its share
of the loop time, the harmonic bonds' time per bond-step (the engine's Bond
timer, minus the same timer in the blocks without bonds), and the loop time per
atom-step.  Goal of the issue: bag/chain <= 3 % of the step time.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from benchlib import blocks, median  # noqa: E402
from soilbag.io.bagdata import hex_fill, outline, write_data  # noqa: E402
from soilbag.model.geometry import Stadium  # noqa: E402
from soilbag.io.runner import ROOT, run_deck  # noqa: E402

NBONDS = 180


def scene(path: Path) -> int:
    """The bag on the stadium outline, soil (d = 8.6 mm) on a hexagonal lattice inside."""
    outline_ = Stadium(0.40, 0.10)
    bag = outline(NBONDS, outline_)
    soil = hex_fill(outline_, 0.0089, 0.0025 + 0.0043 + 0.0005)
    x = np.vstack([bag, soil])
    diam = [0.005] * len(bag) + [0.0086] * len(soil)
    dens = [440.0] * len(bag) + [2650.0] * len(soil)
    types = [1] * len(bag) + [2] * len(soil)
    bonds = [(k + 1, k % NBONDS + 2) for k in range(NBONDS - 1)] + [(NBONDS, 1)]
    write_data(path, x, diam, dens, ((-0.26, 0.26), (-0.08, 0.12), (-0.0025, 0.0025)), types=types,
               bonds=bonds, ntypes=2, title="soilbag benchmark scene")
    return len(x)


def run(out: Path, build: str, quick: bool) -> str:
    steps, reps = (1000, 2) if quick else (4000, 5)
    out.mkdir(parents=True, exist_ok=True)
    natoms = scene(out / "bench.data")
    rows = []
    for np_ in (1, 2):
        folder = out / f"np{np_}"
        res = run_deck(HERE / "in.bench_bag_chain", folder, np=np_, build=build, timeout=3600,
                       variables={"libdir": ROOT / "decks" / "lib", "steps": steps, "reps": reps,
                                  "data": out / "bench.data"})
        (folder / "screen.txt").write_text(res.output)
        bl = blocks(folder / "log.liggghts")
        alone = [b for b in bl if b["label"] == "bag"]
        both = [b for b in bl if b["label"] == "bag+harmonic"]
        per_bond = lambda t, b: t / (b["steps"] * NBONDS) * 1e9  # ns per bond-step (per rank's share summed)
        fix_ns = median([per_bond(b["fix"]["bag"] * np_, b) for b in alone])
        share = median([b["fix"]["bag"] / b["loop"] for b in alone])
        bond_idle = median([b["timer"].get("Bond", 0.0) for b in alone])
        harm_ns = median([per_bond((b["timer"]["Bond"] - bond_idle) * np_, b) for b in both])
        harm_share = median([(b["timer"]["Bond"] - bond_idle) / b["loop"] for b in both])
        step_ns = median([b["loop"] * np_ / (b["steps"] * natoms) * 1e9 for b in alone])
        rows.append((np_, fix_ns, share, harm_ns, harm_share, step_ns, len(alone)))
    text = [f"## fix bag/chain cost ({natoms} disks: bag of {NBONDS} bonds + soil, 2D)\n",
            "Command: `make bench` (or `bench/run_benchmarks.py --only bag_chain_cost`); goal: bag/chain "
            "<= 3 % of the step.  Times per bond-step are rank-seconds (loop share x ranks).\n",
            "| ranks | bag/chain [ns/bond-step] | bag/chain share of loop | harmonic [ns/bond-step] "
            "| harmonic share | step [ns/atom-step, rank-s] | blocks |",
            "|---|---|---|---|---|---|---|"]
    for np_, fix_ns, share, harm_ns, harm_share, step_ns, n in rows:
        text.append(f"| {np_} | {fix_ns:.1f} | {100 * share:.2f} % | {harm_ns:.1f} | {100 * harm_share:.2f} % "
                    f"| {step_ns:.1f} | {n} |")
    return "\n".join(text) + "\n"

"""Overhead of fix damping/cundall on a 10,000-disk 2D packing, one rank.

Blocks alternate without and with the fix inside one engine run; the fix runs
with gamma = 0 so both kinds of block follow the same trajectory (same pair
work) and differ only by the fix's own arithmetic, which does not depend on
gamma.  Reported: median loop-time ratio with/without, and the fix's own share
of the loop time from `modify_timing on`; for `energy yes` (default) and `energy no`.
"""
from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from benchlib import blocks, median, paired_ratios  # noqa: E402
from soilbag.io.runner import ROOT, run_deck  # noqa: E402


def run(out: Path, build: str, quick: bool) -> str:
    rows = []
    steps, reps = (500, 2) if quick else (2000, 7)
    for energy in ("yes", "no"):
        folder = out / f"energy_{energy}"
        res = run_deck(HERE / "in.bench_damping", folder, np=1, build=build, timeout=3600,
                       variables={"libdir": ROOT / "decks" / "lib", "steps": steps, "reps": reps,
                                  "energy": energy})
        (folder / "screen.txt").write_text(res.output)
        bl = blocks(folder / "log.liggghts")
        ratios = paired_ratios(bl, "without", "with")
        shares = [b["fix"]["damp"] / b["loop"] for b in bl if b["label"] == "with"]
        per_atom = [b["fix"]["damp"] / (b["steps"] * 10000) * 1e9 for b in bl if b["label"] == "with"]
        ns_step = [b["loop"] / (b["steps"] * 10000) * 1e9 for b in bl if b["label"] == "without"]
        rows.append((energy, median(ratios) - 1, min(ratios) - 1, max(ratios) - 1, median(shares),
                     median(per_atom), median(ns_step), len(ratios)))
    text = ["## fix damping/cundall overhead (10,000 disks, 2D, 1 rank)\n",
            "Command: `make bench` (or `bench/run_benchmarks.py --only damping_overhead`); goal <= 3 %.\n",
            "| energy | overhead (median of pairs) | range | fix share of loop | fix cost [ns/atom-step] "
            "| step without [ns/atom-step] | pairs |",
            "|---|---|---|---|---|---|---|"]
    for e, med, lo, hi, share, pa, ns, n in rows:
        text.append(f"| {e} | {100 * med:.2f} % | {100 * lo:.2f} .. {100 * hi:.2f} % | {100 * share:.2f} % "
                    f"| {pa:.2f} | {ns:.1f} | {n} |")
    return "\n".join(text) + "\n"

"""The main job's two cyclic cases (smooth plates, plate friction 0.2) on this
machine's cores: side by side at 1 rank each (python3 -m soilbag run
--side-by-side yes, the default at --np 2) against one after the other at 2
ranks (--side-by-side no).  The paper's prepared sample; each case runs the
shipped deck for `blocks` blocks of 10000 steps (the preload and the start of
cycle 1: the load program's phases cost alike).  The two modes alternate
(A B A B ...); the wall time of each mode's pair of cases and their ratio per
round are reported.  A ratio below 1: side by side is faster.
"""
from __future__ import annotations

import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from benchlib import load_note, median, paper_scene  # noqa: E402
from soilbag.io.runner import ROOT, run_deck  # noqa: E402

DECK = ROOT / "decks" / "soilbag_cyclic" / "in.soilbag_cyclic"
CASES = {"smooth": {}, "friction": {"mu_bw": 0.2, "kt_bw": 9.9e5}}


def run(out: Path, build: str, quick: bool) -> str:
    blocks, rounds = (3, 1) if quick else (40, 3)
    scene = paper_scene(out.parent / "paper_scene", build)
    load = [load_note()]

    def case(name: str, np_: int, tag: str) -> float:
        folder = out / f"{tag}_{name}"
        res = run_deck(DECK, folder, np=np_, build=build, timeout=7200,
                       variables={"libdir": ROOT / "decks" / "lib", "out": folder, "scenedir": scene,
                                  "max_blocks": blocks, "snapshots": 0, **CASES[name]})
        return res.wall_time

    rows = []
    for r in range(rounds):
        t0 = time.monotonic()
        with ThreadPoolExecutor(max_workers=2) as pool:
            walls = list(pool.map(lambda n: case(n, 1, f"side_{r}"), CASES))
        side = time.monotonic() - t0
        t0 = time.monotonic()
        seq = [case(n, 2, f"seq_{r}") for n in CASES]
        sequential = time.monotonic() - t0
        rows.append((side, sequential, walls, seq))
    load.append(load_note())
    text = ["## The main job's cases: side by side at 1 rank each against one after the other at 2 ranks\n",
            f"Command: `bench/run_benchmarks.py --only main_cases`. The paper's prepared sample, {blocks} blocks of "
            f"10000 steps per case (smooth plates and plate friction 0.2), {rounds} round(s) of (side by side, "
            f"one after the other); machine {load[0]} at the start, {load[1]} at the end.\n",
            "| round | side by side [s] (each case) | one after the other at 2 ranks [s] (each case) | ratio |",
            "|---|---|---|---|"]
    for r, (side, sequential, walls, seq) in enumerate(rows):
        text.append(f"| {r + 1} | {side:.1f} ({', '.join(f'{w:.1f}' for w in walls)}) | {sequential:.1f} "
                    f"({', '.join(f'{w:.1f}' for w in seq)}) | {side / sequential:.3f} |")
    ratios = [s / q for s, q, _, _ in rows]
    text.append(f"\nSide by side / one after the other: median {median(ratios):.3f} over {len(ratios)} round(s).")
    return "\n".join(text) + "\n"

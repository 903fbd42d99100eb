"""The shipped cyclic deck (decks/soilbag_cyclic, default variables, the
paper's prepared sample of soilbag generate seed 1 + decks/sample_prep), one
rank: the share of the loop time of each package style and of the engine's
parts (modify_timing on), and the cost per particle-step.

Shortened program: the deck's first block of 10000 steps (set-up), then 20
blocks of 10000 steps timed (quick: 4): the preload (about the first 100,000
steps) and the first 100,000 steps of cycle 1's loading.  Per step, the load
program's phases cost alike (same fixes and outputs; the domains move with the
bag in every phase), so these blocks stand for the 3-cycle run (about 2.9
million steps).

With ``--baseline DIR`` (run_benchmarks.py) the same program runs alternately
with DIR/liggghts-soilbag (A B A B ...), and the loop-time ratios of the rounds
are reported.
"""
from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from benchlib import cpu_line, interleaved, load_note, paper_scene, ratio_line, round_ratios, run_blocks, share_table  # noqa: E402
from soilbag.io.runner import ROOT, run_deck  # noqa: E402

DECK = ROOT / "decks" / "soilbag_cyclic" / "in.soilbag_cyclic"


def run(out: Path, build: str, quick: bool, baseline: str | None = None) -> str:
    blocks, rounds = (4, 1) if quick else (20, 3)
    scene = paper_scene(out.parent / "paper_scene", build)
    builds = {"this build": build, **({"baseline": baseline} if baseline else {})}
    load = [load_note()]

    def one(b: str, tag: str) -> list[dict]:
        folder = out / tag
        res = run_deck(HERE / "in.bench_cyclic", folder, np=1, build=b, timeout=3600,
                       variables={"deck": DECK, "libdir": ROOT / "decks" / "lib", "out": folder, "blocks": blocks,
                                  "restart": scene / "soil_packed.restart", "scenedir": scene})
        (folder / "screen.txt").write_text(res.output)
        return [x for x in run_blocks(folder / "log.liggghts") if x["label"] == "cyclic"]

    per_round = interleaved(one, builds, rounds)
    load.append(load_note())
    text = ["## Shipped deck: cyclic test (decks/soilbag_cyclic, 659 disks, 1 rank)\n",
            "Command: `make bench` (or `bench/run_benchmarks.py --only deck_cyclic`). The deck's defaults "
            f"(outputs every 2000 steps, three moving stress domains sampled every 200 steps); {blocks} blocks "
            f"of 10000 steps after the deck's first block (preload and the start of cycle 1), {rounds} "
            f"round(s); machine {load[0]} at the start, {load[1]} at the end. Shares of the loop time "
            "(modify_timing on) over all timed blocks, in brackets the range of the rounds:\n"]
    text += share_table(per_round)
    text.append("")
    text.append(cpu_line(per_round, "this build", "baseline"))
    if baseline:
        text.append(ratio_line(round_ratios(per_round, "this build", "baseline"), "this build / baseline"))
    return "\n".join(text) + "\n"

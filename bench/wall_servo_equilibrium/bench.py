"""Cost of fix wall/servo's equilibrium measure (keywords eq_ratio, eq_every) in
the shipped cyclic deck (decks/soilbag_cyclic, the paper's prepared sample of
soilbag generate seed 1 + decks/sample_prep), one rank.

Three kinds of run, interleaved (off, every 100, every step; off, ...) so that
machine drifts hit them alike: equilibrium control off (the deck's default),
eq_ratio 1e-5 measured every 100 steps (the default interval), and measured at
every step (100 times the work, so that the cost per measurement stands well
above the noise).  Each run is the deck's first block of 10000 steps, then
`blocks` timed blocks of 10000 steps (preload and the start of cycle 1's
loading) with modify_timing on.  The measure runs inside fix top's post_force:
its cost is fix top's share of the loop time minus that share without the
control, each share a ratio within one run.
"""
from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from benchlib import interleaved, load_note, median, paper_scene, run_blocks  # noqa: E402
from soilbag.io.runner import ROOT, run_deck  # noqa: E402

DECK = ROOT / "decks" / "soilbag_cyclic" / "in.soilbag_cyclic"
WRAPPER = HERE / "in.bench_eq"
KINDS = {"off": {}, "every 100": {"eq_ratio": 1e-5, "eq_every": 100}, "every step": {"eq_ratio": 1e-5, "eq_every": 1}}


def run(out: Path, build: str, quick: bool) -> str:
    blocks, rounds = (2, 1) if quick else (6, 3)
    scene = paper_scene(out.parent / "paper_scene", build)
    load = [load_note()]
    settings = {}

    def one(kind: str, tag: str) -> list[dict]:
        folder = out / tag
        res = run_deck(WRAPPER, folder, np=1, build=build, timeout=3600,
                       variables={"deck": DECK, "libdir": ROOT / "decks" / "lib", "out": folder, "blocks": blocks,
                                  "restart": scene / "soil_packed.restart", "scenedir": scene, **KINDS[kind]})
        (folder / "screen.txt").write_text(res.output)
        return [x for x in run_blocks(folder / "log.liggghts") if x["label"] == "cyclic"]

    per_round = interleaved(one, {k: k for k in KINDS}, rounds)
    load.append(load_note())

    def top_share(bl):   # fix top's time over the loop time, all blocks of one run
        return sum(b["fix"].get(("top", "wall/servo"), 0.0) for b in bl) / sum(b["loop"] for b in bl)

    def step_us(bl):
        return 1e6 * sum(b["loop"] for b in bl) / sum(b["steps"] for b in bl)

    shares = {k: [top_share(r) for r in v if r] for k, v in per_round.items()}
    steps_us = {k: [step_us(r) for r in v if r] for k, v in per_round.items()}
    # per round: the measure's share, and its cost per measurement from the every-step runs
    d100 = [a - b for a, b in zip(shares["every 100"], shares["off"])]
    d1 = [a - b for a, b in zip(shares["every step"], shares["off"])]
    per_eval = [d * s for d, s in zip(d1, steps_us["every step"])]          # us per measurement
    implied = [c / 100 / s for c, s in zip(per_eval, steps_us["off"])]      # its share at every 100 steps
    loop_ratio = [a / b for a, b in zip(steps_us["every 100"], steps_us["off"])]

    def rng(xs, scale=100, fmt="{:.3f}"):
        return (fmt.format(scale * median(xs)) + " (" + fmt.format(scale * min(xs)) + " .. " +
                fmt.format(scale * max(xs)) + ")") if xs else "-"
    text = ["## fix wall/servo: cost of the equilibrium measure (decks/soilbag_cyclic, 659 disks, 1 rank)\n",
            "Command: `make bench` (or `bench/run_benchmarks.py --only wall_servo_equilibrium`); goal <= 1 % of "
            f"the loop at the default interval (eq_every 100). {blocks} blocks of 10000 steps after the deck's first "
            f"block, {rounds} interleaved round(s) of the three kinds; machine {load[0]} at the start, {load[1]} at "
            "the end. Median over the rounds, range in brackets.\n",
            "| quantity | value |", "|---|---|",
            f"| fix top (wall/servo) share of the loop, control off | {rng(shares['off'])} % |",
            f"| fix top share, eq_ratio measured every 100 steps | {rng(shares['every 100'])} % |",
            f"| fix top share, measured every step | {rng(shares['every step'])} % |",
            f"| **measure's share at every 100 steps** (share difference) | {rng(d100)} % |",
            f"| measure's share at every 100 steps, from the every-step cost / 100 | {rng(implied, fmt='{:.4f}')} % |",
            f"| cost of one measurement | {rng(per_eval, scale=1, fmt='{:.1f}')} us |",
            f"| step time, control off | {rng(steps_us['off'], scale=1, fmt='{:.1f}')} us |",
            f"| loop time ratio every 100 / off (whole loop, noisier) | {rng(loop_ratio, scale=1, fmt='{:.4f}')} |",
            ""]
    return "\n".join(text) + "\n"

"""The shipped sample preparation (decks/sample_prep, default variables, the
paper's bag of soilbag generate seed 1), one rank: the share of the loop time
of each package style and of the engine's parts (modify_timing on), and the
cost per particle-step, for each phase of the deck.

Shortened program: the whole growth (5 rigid and 5 bonded stages of 4000
steps) and the first 25 relaxation blocks of 2000 steps (quick: 5); the full
preparation relaxes for about 700,000 steps, at the cost per step of the
relaxation blocks measured here.  With ``--baseline DIR`` the same program runs
alternately with DIR/liggghts-soilbag.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from benchlib import cpu_line, interleaved, load_note, ratio_line, round_ratios, run_blocks, share_table  # noqa: E402
from soilbag.io.runner import ROOT, run_deck  # noqa: E402

DECK = ROOT / "decks" / "sample_prep" / "in.sample_prep"
STAGES_RIGID, STAGES = 5, 5     # the deck's defaults: the first runs are the growth stages
PHASES = ("rigid growth", "bonded growth", "relaxation")


def phase_of(k: int) -> str:
    return PHASES[0] if k < STAGES_RIGID else PHASES[1] if k < STAGES_RIGID + STAGES else PHASES[2]


def run(out: Path, build: str, quick: bool, baseline: str | None = None) -> str:
    relax, rounds = (5, 1) if quick else (25, 3)
    inputs = out / "input"
    inputs.mkdir(parents=True, exist_ok=True)
    if not (inputs / "bag.data").exists():
        subprocess.run([sys.executable, "-m", "soilbag", "generate", "--out", str(inputs / "bag.data"), "--seed", "1"],
                       check=True, capture_output=True, env={**os.environ, "PYTHONPATH": str(ROOT / "postproc")})
    builds = {"this build": build, **({"baseline": baseline} if baseline else {})}
    load = [load_note()]

    def one(b: str, tag: str) -> list[dict]:
        folder = out / tag
        res = run_deck(HERE / "in.bench_prep", folder, np=1, build=b, timeout=3600,
                       variables={"deck": DECK, "libdir": ROOT / "decks" / "lib", "out": folder,
                                  "scenedir": inputs, "relax_max": relax})
        (folder / "screen.txt").write_text(res.output)
        bl = run_blocks(folder / "log.liggghts")
        for k, blk in enumerate(bl):
            blk["label"] = phase_of(k)
        return bl

    per_round = interleaved(one, builds, rounds)
    load.append(load_note())
    text = ["## Shipped deck: sample preparation (decks/sample_prep, 180 bag + 479 soil disks, 1 rank)\n",
            "Command: `make bench` (or `bench/run_benchmarks.py --only deck_sample_prep`). The deck's defaults, "
            f"relaxation cut to {relax} blocks of 2000 steps, {rounds} round(s); machine {load[0]} at the start, "
            f"{load[1]} at the end. Shares of the loop time (modify_timing on) over the runs of each phase, in brackets the range of the rounds:\n"]
    for phase in PHASES:
        text.append(f"\n{phase}:\n")
        text += share_table({k: [[b for b in r if b["label"] == phase] for r in v] for k, v in per_round.items()})
    text.append("")
    text.append(cpu_line(per_round, "this build", "baseline"))
    if baseline:
        text.append(ratio_line(round_ratios(per_round, "this build", "baseline"), "this build / baseline (all phases)"))
    return "\n".join(text) + "\n"

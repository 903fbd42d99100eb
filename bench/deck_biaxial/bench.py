"""The shipped biaxial test (decks/biaxial, default variables: sigma3 = 20 kPa,
800 disks of soilbag generate --rectangle seed 1), one rank: the share of the
loop time of each package style and of the engine's parts (modify_timing on)
and the cost per particle-step, for the deck's phases (growth, consolidation,
shear).

Shortened program: the whole growth and consolidation, then the shear to an
axial strain of 0.01 (quick: 0.002) instead of 0.15: the shear's cost per step
does not change along the test (same fixes and outputs).  With ``--baseline
DIR`` the same program runs alternately with DIR/liggghts-soilbag.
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

DECK = ROOT / "decks" / "biaxial" / "in.biaxial"
STAGES = 20     # the deck's default growth stages: its first runs
PHASES = ("growth", "consolidation", "shear")


def run(out: Path, build: str, quick: bool, baseline: str | None = None) -> str:
    strain, rounds = (0.002, 1) if quick else (0.01, 3)
    inputs = out / "input"
    inputs.mkdir(parents=True, exist_ok=True)
    if not (inputs / "biaxial.data").exists():
        subprocess.run([sys.executable, "-m", "soilbag", "generate", "--rectangle", "--out", str(inputs / "biaxial.data"),
                        "--seed", "1"], check=True, capture_output=True,
                       env={**os.environ, "PYTHONPATH": str(ROOT / "postproc")})
    builds = {"this build": build, **({"baseline": baseline} if baseline else {})}
    load = [load_note()]

    def one(b: str, tag: str) -> list[dict]:
        folder = out / tag
        res = run_deck(HERE / "in.bench_biaxial", folder, np=1, build=b, timeout=3600,
                       variables={"deck": DECK, "libdir": ROOT / "decks" / "lib", "out": folder,
                                  "data": inputs / "biaxial.data", "growth": inputs / "biaxial.growth",
                                  "wallfile": inputs / "biaxial.walls", "strain_max": strain})
        (folder / "screen.txt").write_text(res.output)
        bl = run_blocks(folder / "log.liggghts")
        for k, blk in enumerate(bl):
            blk["label"] = PHASES[0] if k < STAGES else PHASES[2] if k == len(bl) - 1 else PHASES[1]
        return bl

    per_round = interleaved(one, builds, rounds)
    load.append(load_note())
    text = ["## Shipped deck: biaxial test (decks/biaxial, 800 soil disks, four servo walls, 1 rank)\n",
            "Command: `make bench` (or `bench/run_benchmarks.py --only deck_biaxial`). The deck's defaults, "
            f"shear cut to an axial strain of {strain}, {rounds} round(s); machine {load[0]} at the start, "
            f"{load[1]} at the end. Shares of the loop time (modify_timing on) over the runs of each phase, in brackets the range of the rounds:\n"]
    for phase in PHASES:
        text.append(f"\n{phase}:\n")
        text += share_table({k: [[b for b in r if b["label"] == phase] for r in v] for k, v in per_round.items()})
    text.append("")
    text.append(cpu_line(per_round, "this build", "baseline"))
    if baseline:
        text.append(ratio_line(round_ratios(per_round, "this build", "baseline"), "this build / baseline (all phases)"))
    return "\n".join(text) + "\n"

"""The paper scene in LIGGGHTS and in LAMMPS side by side (issue 16): the
shipped cyclic deck (decks/soilbag_cyclic, default variables) on the paper's
prepared sample (soilbag generate seed 1 + decks/sample_prep, prepared once per
engine at 1 rank: a restart file belongs to its engine), at 1 and 2 ranks.

Each run: the deck's first block of 10000 steps (set-up), then `blocks` blocks
of 10000 steps timed (the preload and the start of cycle 1's loading).  The
four cases (engine x ranks) run in turn, `rounds` times (A B C D A B C D ...),
so machine drifts hit all alike; the LAMMPS/LIGGGHTS loop-time ratio is taken
within each round.  Shares of the loop: the engines' timer sections (Pair,
Neigh, Comm, Output, Modify = all fixes, Other); the package styles' own share
in LIGGGHTS from `modify_timing on` (per fix); LAMMPS 29 Sep 2021 has no
per-fix timing, so there only the fixes together (Modify) are known.

The two engines do not run the same trajectory (different draws of the same
chaotic system, and different prepared samples), so the ratio is of cost per
particle-step of the same scene and program, not of identical work.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from benchlib import PACKAGE_STYLES, load_note, median, run_blocks  # noqa: E402
from soilbag.io.runner import ROOT, engine_available, run_deck  # noqa: E402

DECK = ROOT / "decks" / "soilbag_cyclic" / "in.soilbag_cyclic"
LOG = {"liggghts": "log.liggghts", "lammps": "log.lammps"}
# LAMMPS' timing table: "Pair    | min | avg | max |%varavg| %total"
LAMMPS_SECTION = re.compile(r"^(Pair|Bond|Neigh|Comm|Output|Modify|Other)\s*\|(.*)$")
LIGGGHTS_SECTION = re.compile(r"^(Pair|Bond|Neigh|Comm|Outpt|Other|Modfy)\s+time \(%\) = ([0-9.eE+-]+)")
NAMES = {"Outpt": "Output", "Modfy": "Modify"}


def sections(log: Path) -> list[dict[str, float]]:
    """Seconds per timer section of every timed block (after "BENCH block"), both engines' formats."""
    out, current = [], None
    for line in log.read_text(errors="replace").splitlines():
        if line.startswith("BENCH block "):
            current = {}
            out.append(current)
        elif current is not None and (m := LIGGGHTS_SECTION.match(line)):
            current[NAMES.get(m[1], m[1])] = float(m[2])
        elif current is not None and (m := LAMMPS_SECTION.match(line)):
            cols = [c.strip() for c in m[2].split("|")]
            avg = cols[1] if len(cols) > 1 and cols[1] else ""
            if avg:
                current[m[1]] = float(avg)
    return out


def scene(folder: Path, build: str, engine: str) -> Path:
    if (folder / "soil_packed.restart").exists() and (folder / "scene.json").exists():
        return folder
    folder.mkdir(parents=True, exist_ok=True)
    subprocess.run([sys.executable, "-m", "soilbag", "generate", "--out", str(folder / "bag.data"), "--seed", "1"],
                   check=True, capture_output=True, env={**os.environ, "PYTHONPATH": str(ROOT / "postproc")})
    run_deck(ROOT / "decks" / "sample_prep" / "in.sample_prep", folder, np=1, build=build, timeout=3600,
             engine=engine, variables={"libdir": ROOT / "decks" / "lib", "out": folder})
    return folder


def run(out: Path, build: str, quick: bool, baseline: str | None = None) -> str:
    if not engine_available("lammps", build):
        return "## The paper scene in LIGGGHTS and LAMMPS\n\nSkipped: build/lmp-soilbag was not built.\n"
    blocks, rounds = (2, 1) if quick else (10, 2)
    scenes = {e: scene(out.parent / f"paper_scene_{e}", build, e) for e in ("liggghts", "lammps")}
    cases = [(e, n) for n in (1, 2) for e in ("liggghts", "lammps")]
    load = [load_note()]
    results: dict[tuple[str, int], list[dict]] = {c: [] for c in cases}
    for r in range(rounds):
        for engine, ranks in cases:
            folder = out / f"{engine}_np{ranks}_{r}"
            res = run_deck(HERE / "in.bench_engines", folder, np=ranks, build=build, timeout=3600, engine=engine,
                           variables={"deck": DECK, "libdir": ROOT / "decks" / "lib", "out": folder,
                                      "blocks": blocks, "restart": scenes[engine] / "soil_packed.restart",
                                      "scenedir": scenes[engine]})
            (folder / "screen.txt").write_text(res.output)
            timed = [b for b in run_blocks(folder / LOG[engine])][-blocks:]
            secs = sections(folder / LOG[engine])[-blocks:]
            loop = sum(b["loop"] for b in timed)
            atom_steps = sum(b["steps"] * b["atoms"] for b in timed)
            share = {k: sum(s.get(k, 0.0) for s in secs) / loop for k in ("Pair", "Neigh", "Comm", "Output",
                                                                            "Modify", "Other")}
            styles = None
            if engine == "liggghts":
                # modify_timing's per-fix seconds (benchlib.run_blocks) of the package's styles
                styles = sum(t for b in timed for (fid, st), t in b["fix"].items() if st in PACKAGE_STYLES) / loop
            results[(engine, ranks)].append({"ns": 1e9 * loop / atom_steps, "share": share, "styles": styles,
                                             "steps": sum(b["steps"] for b in timed),
                                             "atoms": timed[0]["atoms"] if timed else 0})
    load.append(load_note())
    lines = ["## The paper scene in LIGGGHTS and LAMMPS (shipped cyclic deck, 1 and 2 ranks)\n",
             "Command: `bench/run_benchmarks.py --only engines` (`make bench`). The deck's defaults on the paper's "
             f"sample prepared in each engine (seed 1); {blocks} blocks of 10000 steps after the deck's first block, "
             f"{rounds} round(s) of the four cases in turn; machine {load[0]} at the start, {load[1]} at the end "
             "(2 cores: the 2-rank cases share them with whatever else runs). Medians over the rounds, in brackets "
             "the range:\n",
             "| engine, ranks | ns per particle-step | Pair | Modify (all fixes) | package styles | Neigh | Comm | Output | Other |",
             "|---|---|---|---|---|---|---|---|---|"]

    def rng(xs, fmt):
        return fmt.format(median(xs)) + (f" ({fmt.format(min(xs))}-{fmt.format(max(xs))})" if len(xs) > 1 else "")
    for c in cases:
        rs = results[c]
        pct = lambda k: rng([100 * x["share"][k] for x in rs], "{:.1f}") + " %"  # noqa: E731
        styles = (rng([100 * x["styles"] for x in rs], "{:.1f}") + " %") if rs[0]["styles"] is not None else \
            "not measurable"
        lines.append(f"| {c[0]}, {c[1]} | {rng([x['ns'] for x in rs], '{:.0f}')} | {pct('Pair')} | {pct('Modify')} | "
                     f"{styles} | {pct('Neigh')} | {pct('Comm')} | {pct('Output')} | {pct('Other')} |")
    lines.append("")
    for n in (1, 2):
        ratios = [b["ns"] / a["ns"] for a, b in zip(results[("liggghts", n)], results[("lammps", n)])]
        lines.append(f"Cost per particle-step LAMMPS / LIGGGHTS at {n} rank(s): median {median(ratios):.3f} "
                     f"(range {min(ratios):.3f} .. {max(ratios):.3f}, {len(ratios)} round(s)).")
    for e in ("liggghts", "lammps"):
        ratios = [b["ns"] / a["ns"] for a, b in zip(results[(e, 1)], results[(e, 2)])]
        lines.append(f"{e}: cost per particle-step 2 ranks / 1 rank: median {median(ratios):.3f} "
                     f"(range {min(ratios):.3f} .. {max(ratios):.3f}).")
    return "\n".join(lines) + "\n"

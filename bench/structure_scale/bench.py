"""Scale and parallel cost of a structure of soilbags (issue 15, item 4; not a test):
foundations of paper bags (the paper's prepared sample, placed as copies by
python3 -m soilbag assemble, stack bond, 2 mm gaps) of 2, 16 and 150 bags (about
1.3e3, 1.05e4 and 9.9e4 atoms), settling under gravity in decks/soilbag_structure
(its default outputs, modify_timing on), at 1 and 2 ranks.  Per run: the loop cost
per particle-step over the timed blocks of 2000 steps (the first block, the set-up's
transient, left out), the package styles' share of the loop, the memory the engine
reports per rank, and the speed-up of 2 ranks.

    bench/structure_scale/bench.py --build build --out runs/bench/structure_scale [--sizes 2 16 150] [--blocks 3]
Writes <out>/structure_scale.md and .json."""
from __future__ import annotations

import argparse
import json
import math
import re
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from benchlib import load_note, paper_scene, run_blocks, shares  # noqa: E402
from soilbag.io.runner import ROOT, run_deck  # noqa: E402

DECK = ROOT / "decks" / "soilbag_structure" / "in.soilbag_structure"
MEMORY = re.compile(r"Memory usage per processor = ([0-9.]+) Mbytes")
LAYOUTS = {2: (1, 2), 16: (4, 4), 150: (10, 15)}     # bags -> courses, per course


def layout(n: int) -> tuple[int, int]:
    if n in LAYOUTS:
        return LAYOUTS[n]
    c = max(1, int(round(math.sqrt(n / 1.5))))
    return c, math.ceil(n / c)


def one(out: Path, scene: Path, build: str, np_: int, blocks: int) -> dict:
    folder = out / f"np{np_}"
    res = run_deck(DECK, folder, np=np_, build=build, timeout=7200,
                   variables={"libdir": ROOT / "decks" / "lib", "out": folder, "scenedir": scene,
                              "settle_max": blocks, "tol": 1e-12, "dump_final": 0, "timing": 1})
    (folder / "screen.txt").write_text(res.output)
    bl = run_blocks(folder / "log.liggghts")[1:blocks]      # the settling blocks after the first
    tot = shares(bl)
    mem = [float(m) for m in MEMORY.findall((folder / "log.liggghts").read_text())]
    styles = sum(tot["style"].values())
    return {"np": np_, "atoms": bl[0]["atoms"], "steps": tot["steps"], "loop_s": tot["loop"],
            "ns_per_particle_step": 1e9 * tot["loop"] / tot["atom_steps"],
            "styles_share": styles / tot["loop"], "style_shares": {k: v / tot["loop"] for k, v in tot["style"].items()},
            "pair_share": tot["engine"].get("Pair", 0.0) / tot["loop"],
            "memory_mb_per_rank": max(mem) if mem else float("nan"), "wall_s": res.wall_time}


def main(argv=None) -> int:
    a = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    a.add_argument("--build", default=str(ROOT / "build"))
    a.add_argument("--out", type=Path, default=ROOT / "runs" / "bench" / "structure_scale")
    a.add_argument("--sizes", type=int, nargs="+", default=[2, 16, 150])
    a.add_argument("--blocks", type=int, default=3, help="settling blocks of 2000 steps per run (>= 2)")
    a.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    args = a.parse_args(argv)
    if args.blocks < 2:
        a.error("--blocks must be >= 2 (the first block is left out)")
    args.out = args.out.resolve()
    args.out.mkdir(parents=True, exist_ok=True)
    src = paper_scene(args.out / "paper_scene", args.build)
    load = [load_note()]
    rows = []
    for n in args.sizes:
        courses, per = layout(n)
        scene = args.out / f"bags{n}"
        subprocess.run([sys.executable, "-m", "soilbag", "assemble", "--from", str(src), "--courses", str(courses),
                        "--per-course", str(per), "--bond", "stack", "--gap", "0.002", "--seed", "1",
                        "--out", str(scene / "structure.data")], check=True, capture_output=True)
        for np_ in args.ranks:
            r = one(scene, scene, args.build, np_, args.blocks)
            r.update(bags=courses * per, courses=courses, per_course=per)
            rows.append(r)
            print(f"{r['bags']} bags, {r['atoms']} atoms, {np_} rank(s): {r['ns_per_particle_step']:.0f} ns per "
                  f"particle-step (loop time x ranks would be the CPU cost), styles {100 * r['styles_share']:.1f} %",
                  flush=True)
    load.append(load_note())
    by = {(r["bags"], r["np"]): r for r in rows}
    lines = ["## Structures at scale: foundations of paper bags settling under gravity (decks/soilbag_structure)\n",
             f"Command: `bench/structure_scale/bench.py --sizes {' '.join(map(str, args.sizes))} --blocks {args.blocks}`; "
             f"machine {load[0]} at the start, {load[1]} at the end. Copies of the paper's prepared sample (seed 1) "
             "in stack bond, 2 mm gaps; the deck's defaults (outputs every 2000 steps, leak check, per-bag table); "
             f"{args.blocks - 1} timed block(s) of 2000 steps after the first. Cost = loop time / (steps x atoms), "
             "wall clock (at 2 ranks: the wall time of the 2 ranks together, so a speed-up of 2 halves it).\n",
             "| bags | atoms | ranks | ns per particle-step | speed-up | package styles [% of loop] | bag/chain | "
             "damping/cundall | wall/servo | Pair | memory per rank [MB] |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        one_rank = by.get((r["bags"], 1))
        sp = one_rank["ns_per_particle_step"] / r["ns_per_particle_step"] if one_rank else float("nan")
        st = r["style_shares"]
        lines.append(f"| {r['bags']} | {r['atoms']} | {r['np']} | {r['ns_per_particle_step']:.0f} | {sp:.2f} | "
                     f"{100 * r['styles_share']:.2f} | {100 * st.get('bag/chain', 0):.2f} | "
                     f"{100 * st.get('damping/cundall', 0):.2f} | {100 * st.get('wall/servo', 0):.2f} | "
                     f"{100 * r['pair_share']:.1f} | {r['memory_mb_per_rank']:.1f} |")
    (args.out / "structure_scale.md").write_text("\n".join(lines) + "\n")
    (args.out / "structure_scale.json").write_text(json.dumps(rows, indent=1) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())

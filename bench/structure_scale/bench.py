"""Scale and parallel cost of a structure of soilbags (issue 15, item 4; not a test).

Three parts (--parts, default all):
  scale    foundations of paper bags (the paper's prepared sample, placed as copies by
           python3 -m soilbag assemble, stack bond, 2 mm gaps) of 2, 16 and 150 bags (about
           1.3e3, 1.05e4 and 9.9e4 atoms), settling under gravity in decks/soilbag_structure
           (its default outputs, modify_timing on), at 1 and 2 ranks: the loop cost per
           particle-step over the timed blocks of 2000 steps (the first block, the set-up's
           transient, left out), the package styles' share of the loop, the memory the
           engine reports per rank, the speed-up of 2 ranks, and the engine's own part (the
           loop without the package's styles) per particle-step: how much of the growth of
           the cost with the scene is the engine's;
  grids    a tall wall (20 courses of 2 and 1 bags in running bond, 30 bags) settling at
           2 ranks under each processor grid (the engine's, 1 x 2, 2 x 1) in LIGGGHTS, and in
           LAMMPS, there also with fix balance on both grids (LIGGGHTS 3.8 has none): loop
           cost and the particles of the most loaded rank against the mean;
  ranks    the physics across rank counts: the 16-bag foundation settled for a fixed number
           of steps at 1, 2 and 4 ranks (4 oversubscribed on this 2-core machine): floor force,
           mean bag tension and every bag's tension, height and area at the end, compared.

    bench/structure_scale/bench.py --build build --out runs/bench/structure_scale [--parts ...]
Timings on a shared VM scatter between blocks (10-30 %): each run's cost is the median over its
timed blocks, with their range.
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


NLOCAL = re.compile(r"^Nlocal:\s+([0-9.]+) ave\s+([0-9.]+) max\s+([0-9.]+) min")
NGHOST = re.compile(r"^Nghost:\s+([0-9.]+) ave\s+([0-9.]+) max\s+([0-9.]+) min")


def log_of(folder: Path, engine: str) -> Path:
    return folder / ("log.lammps" if engine == "lammps" else "log.liggghts")


def balance_stats(log: Path, first: int) -> dict:
    """The mean over the runs from `first` of Nlocal max/ave and Nghost ave (per rank)."""
    text = log.read_text(errors="replace").splitlines()
    nl = [(float(m[1]), float(m[2])) for m in map(NLOCAL.match, text) if m][first:]
    ng = [float(m[1]) for m in map(NGHOST.match, text) if m][first:]
    return {"imbalance": sum(mx / av for av, mx in nl) / len(nl) if nl else float("nan"),
            "ghosts_per_rank": sum(ng) / len(ng) if ng else float("nan")}


def settle(scene: Path, folder: Path, build: str, np_: int, blocks: int, engine: str = "liggghts",
           timing: bool = True, **extra) -> dict:
    """The structure deck settling `blocks` blocks of 2000 steps (never reaching tol): the
    cost over the blocks after the first, and (LIGGGHTS) the styles' shares."""
    variables = {"libdir": ROOT / "decks" / "lib", "out": folder, "scenedir": scene, "settle_max": blocks,
                 "tol": 1e-12, "dump_final": 0, "timing": int(timing and engine == "liggghts"), **extra}
    res = run_deck(DECK, folder, np=np_, build=build, timeout=7200, variables=variables, engine=engine)
    (folder / "screen.txt").write_text(res.output)
    log = log_of(folder, engine)
    bl = run_blocks(log)[1:blocks]      # the settling blocks after the first
    tot = shares(bl)
    per_block = sorted(1e9 * b["loop"] / (b["steps"] * b["atoms"]) for b in bl)
    mem = [float(m) for m in MEMORY.findall(log.read_text())]
    styles = sum(tot["style"].values())
    r = {"np": np_, "engine": engine, "atoms": bl[0]["atoms"], "steps": tot["steps"], "loop_s": tot["loop"],
         "ns_per_particle_step": per_block[len(per_block) // 2],
         "ns_range": [per_block[0], per_block[-1]],
         "styles_share": styles / tot["loop"] if tot["style"] else float("nan"),
         "style_shares": {k: v / tot["loop"] for k, v in tot["style"].items()},
         "pair_share": tot["engine"].get("Pair", 0.0) / tot["loop"],
         "memory_mb_per_rank": max(mem) if mem else float("nan"), "wall_s": res.wall_time}
    r.update(balance_stats(log, 1))
    return r


def assemble(src: Path, scene: Path, courses: int, per: int, bond: str) -> None:
    if (scene / "structure.data").exists():
        return
    subprocess.run([sys.executable, "-m", "soilbag", "assemble", "--from", str(src), "--courses", str(courses),
                    "--per-course", str(per), "--bond", bond, "--gap", "0.002", "--seed", "1",
                    "--out", str(scene / "structure.data")], check=True, capture_output=True)


def part_scale(args, src: Path) -> tuple[list[dict], list[str]]:
    rows = []
    for n in args.sizes:
        courses, per = layout(n)
        scene = args.out / f"bags{n}"
        assemble(src, scene, courses, per, "stack")
        for np_ in args.ranks:
            r = settle(scene, scene / f"np{np_}", args.build, np_, args.blocks)
            r.update(bags=courses * per, courses=courses, per_course=per)
            rows.append(r)
            print(f"scale: {r['bags']} bags, {r['atoms']} atoms, {np_} rank(s): {r['ns_per_particle_step']:.0f} ns "
                  f"per particle-step, styles {100 * r['styles_share']:.1f} %", flush=True)
    by = {(r["bags"], r["np"]): r for r in rows}
    lines = ["### Scale: foundations of paper bags settling under gravity\n",
             f"Copies of the paper's prepared sample (seed 1) in stack bond, 2 mm gaps; the deck's defaults (outputs "
             f"every 2000 steps, leak check, per-bag table); {args.blocks - 1} timed block(s) of 2000 steps after the "
             "first. Cost = loop time / (steps x atoms), wall clock (at 2 ranks the wall time of the ranks together, "
             "so a speed-up of 2 halves it): the median over the timed blocks (range). The package styles "
             "include fix check/finite. Engine = the loop without the package's styles (pair, neighbour, "
             "integration, the engine's fixes), per particle-step.\n",
             "| bags | atoms | ranks | ns per particle-step (range) | speed-up | engine [ns] | package styles "
             "[% of loop] | bag/chain | damping/cundall | check/finite | wall/servo | Pair | memory per rank [MB] | "
             "kB per atom |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        one_rank = by.get((r["bags"], 1))
        sp = one_rank["ns_per_particle_step"] / r["ns_per_particle_step"] if one_rank else float("nan")
        st = r["style_shares"]
        lo, hi = r["ns_range"]
        lines.append(f"| {r['bags']} | {r['atoms']} | {r['np']} | {r['ns_per_particle_step']:.0f} ({lo:.0f}-{hi:.0f}) | "
                     f"{sp:.2f} | {(1 - r['styles_share']) * r['ns_per_particle_step']:.0f} | "
                     f"{100 * r['styles_share']:.2f} | {100 * st.get('bag/chain', 0):.2f} | "
                     f"{100 * st.get('damping/cundall', 0):.2f} | {100 * st.get('check/finite', 0):.2f} | "
                     f"{100 * st.get('wall/servo', 0):.2f} | {100 * r['pair_share']:.1f} | "
                     f"{r['memory_mb_per_rank']:.1f} | {1e3 * r['memory_mb_per_rank'] * r['np'] / r['atoms']:.2f} |")
    return rows, lines


def part_grids(args, src: Path) -> tuple[list[dict], list[str]]:
    scene = args.out / "tall_wall"
    assemble(src, scene, 20, 2, "running")
    cases = [("liggghts", 0, 0, 0), ("liggghts", 1, 2, 0), ("liggghts", 2, 1, 0),
             ("lammps", 0, 0, 0), ("lammps", 1, 2, 0), ("lammps", 1, 2, 500), ("lammps", 2, 1, 0),
             ("lammps", 2, 1, 500)]
    rows = []
    for engine, px, py, bal in cases:
        if engine == "lammps" and not args.lammps:
            continue
        folder = scene / f"{engine}_{px}x{py}_bal{bal}"
        r = settle(scene, folder, args.build, 2, args.blocks, engine=engine, procs_x=px, procs_y=py,
                   balance_every=bal)
        grid = re.search(r"(\d+) by (\d+) by 1 MPI processor grid", (folder / "screen.txt").read_text())
        r.update(grid=f"{grid[1]} x {grid[2]}" if grid else "?", asked=f"{px or '*'} x {py or '*'}", balance=bal)
        rows.append(r)
        print(f"grids: {engine} {r['grid']} balance {bal}: {r['ns_per_particle_step']:.0f} ns per particle-step, "
              f"imbalance {r['imbalance']:.3f}", flush=True)
    lines = ["### Processor grids and load balance: a tall wall at 2 ranks\n",
             f"20 courses of 2 and 1 paper bags in running bond (30 bags, {rows[0]['atoms']} atoms, about 0.8 m wide "
             "and 2.1 m tall), settling; 2 ranks; imbalance = the particles of the most loaded rank / the mean "
             "(LAMMPS' fix balance: every 500 steps, shift xy, threshold 1.05).\n",
             "| engine | asked | grid | fix balance | ns per particle-step (range) | imbalance | ghosts per rank |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['engine']} | {r['asked']} | {r['grid']} | {r['balance'] or 'no'} | "
                     f"{r['ns_per_particle_step']:.0f} ({r['ns_range'][0]:.0f}-{r['ns_range'][1]:.0f}) | "
                     f"{r['imbalance']:.3f} | {r['ghosts_per_rank']:.0f} |")
    return rows, lines


def final_bags(folder: Path) -> dict[int, list[float]]:
    """Every bag's last row of bags.txt: bag -> [T_mean, height, area]."""
    last: dict[int, list[float]] = {}
    for line in (folder / "bags.txt").read_text().splitlines():
        if line.startswith("#") or not line.strip():
            continue
        v = line.split()
        last[int(v[1])] = [float(v[2]), float(v[9]), float(v[10])]
    return last


def part_ranks(args, src: Path) -> tuple[list[dict], list[str]]:
    scene = args.out / "bags16"
    assemble(src, scene, 4, 4, "stack")
    rows = []
    for np_ in (1, 2, 4):
        folder = scene / f"ranks_np{np_}"
        settle(scene, folder, args.build, np_, args.physics_blocks, timing=False)
        st = [line.split() for line in (folder / "structure.txt").read_text().splitlines() if not line.startswith("#")]
        last = st[-1]
        rows.append({"np": np_, "steps": int(float(last[1])), "floor_over_weight": float(last[3]) / float(last[4]),
                     "T_mean": float(last[13]), "bags": final_bags(folder)})
        print(f"ranks: {np_} rank(s): floor/weight {rows[-1]['floor_over_weight']:.5f}, mean tension "
              f"{rows[-1]['T_mean']:.4f} N/m", flush=True)
    ref = {r["np"]: r for r in rows}

    def worst(a, b, k):
        return max(abs(a["bags"][n][k] - b["bags"][n][k]) / abs(b["bags"][n][k]) for n in b["bags"])
    ens = json.loads((ROOT / "postproc" / "soilbag" / "data" / "ensemble.json").read_text())
    lines = ["### The physics across rank counts: the 16-bag foundation\n",
             f"Settled {args.physics_blocks} blocks of 2000 steps ({rows[0]['steps']} steps) at 1, 2 and 4 ranks "
             "(4 oversubscribed); the largest relative difference over the 16 bags of each bag's mean tension, "
             "height and area at the end, against the 1-rank run.\n",
             "| ranks | floor force / weight | mean bag tension [N/m] | largest bag tension diff | largest height diff | "
             "largest area diff |", "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['np']} | {r['floor_over_weight']:.5f} | {r['T_mean']:.5f} | "
                     f"{worst(r, ref[1], 0):.2e} | {worst(r, ref[1], 1):.2e} | {worst(r, ref[1], 2):.2e} |")
    lines.append(f"\nFor scale: the bag tension of the paper's cyclic test scatters by {ens_scatter(ens)} (sd / mean) "
                 "over the ensemble's 8 samples, and by 7 % between round-off twins (docs/ensemble.md).")
    for r in rows:
        r["bags"] = {str(k): v for k, v in r["bags"].items()}
    return rows, lines


def ens_scatter(ens: dict) -> str:
    """The sample-to-sample scatter (sd / mean) of the bag tension in the ensemble of the
    paper's cyclic test (smooth plates, cycle 1), as published."""
    for r in ens.get("rows", []):
        if r.get("case") == "smooth" and r.get("cycle") == 1 and r.get("output", "").startswith("T_dem"):
            return f"{100 * r['sd'] / r['mean']:.1f} %"
    return "(not in the published ensemble)"


def main(argv=None) -> int:
    a = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    a.add_argument("--build", default=str(ROOT / "build"))
    a.add_argument("--out", type=Path, default=ROOT / "runs" / "bench" / "structure_scale")
    a.add_argument("--parts", nargs="+", choices=["scale", "grids", "ranks"], default=["scale", "grids", "ranks"])
    a.add_argument("--sizes", type=int, nargs="+", default=[2, 16, 150])
    a.add_argument("--blocks", type=int, default=5, help="settling blocks of 2000 steps per timed run (>= 2)")
    a.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    a.add_argument("--physics-blocks", type=int, default=10, help="blocks of the rank comparison (part ranks)")
    a.add_argument("--no-lammps", dest="lammps", action="store_false", help="part grids in LIGGGHTS only")
    args = a.parse_args(argv)
    if args.blocks < 2:
        a.error("--blocks must be >= 2 (the first block is left out)")
    if args.lammps and not (Path(args.build) / "lmp-soilbag").exists():
        print("bench: no lmp-soilbag in the build: part grids in LIGGGHTS only", flush=True)
        args.lammps = False
    args.out = args.out.resolve()
    args.out.mkdir(parents=True, exist_ok=True)
    src = paper_scene(args.out / "paper_scene", args.build)
    load = [load_note()]
    result, text = {}, []
    scale_rows: list[dict] = []
    if "scale" in args.parts:
        scale_rows, lines = part_scale(args, src)
        result["scale"] = scale_rows
        text += lines + [""]
    if "grids" in args.parts:
        result["grids"], lines = part_grids(args, src)
        text += lines + [""]
    if "ranks" in args.parts:
        result["ranks"], lines = part_ranks(args, src)
        text += lines + [""]
    load.append(load_note())
    head = ["## Structures at scale (decks/soilbag_structure)\n",
            f"Command: `bench/structure_scale/bench.py --parts {' '.join(args.parts)} --sizes "
            f"{' '.join(map(str, args.sizes))} --blocks {args.blocks}`; machine {load[0]} at the start, {load[1]} at "
            "the end.\n"]
    (args.out / "structure_scale.md").write_text("\n".join(head + text) + "\n")
    (args.out / "structure_scale.json").write_text(json.dumps(result, indent=1) + "\n")
    print("\n".join(head + text))
    return 0


if __name__ == "__main__":
    sys.exit(main())

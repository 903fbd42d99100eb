"""Helpers shared by the benchmarks: parse alternating timing blocks from a log."""
from __future__ import annotations

import re
import statistics
from pathlib import Path

LOOP = re.compile(r"^Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps")
FIXTIME = re.compile(r"^Fix (\S+) (\S+) time \(%\) = ([0-9.eE+-]+) \(([0-9.eE+-]+)\)")
TIMER = re.compile(r"^(Pair|Bond|Neigh|Comm|Outpt|Other|Modfy)\s+time \(%\) = ([0-9.eE+-]+)")


def blocks(log: str | Path) -> list[dict]:
    """The timing blocks that follow ``BENCH block <label>`` lines: label, loop
    time, steps, the per-fix times (from ``modify_timing on``) and the engine's
    timer lines (``timer``: Pair, Bond, Neigh, Comm, Outpt, Other, Modfy)."""
    out: list[dict] = []
    current: dict | None = None
    for line in Path(log).read_text(errors="replace").splitlines():
        if line.startswith("BENCH block "):
            current = {"label": line.split(None, 2)[2].strip(), "fix": {}, "timer": {}}
            out.append(current)
        elif current is not None and (m := LOOP.match(line)):
            if "loop" in current:
                current = None
                continue
            current.update(loop=float(m[1]), procs=int(m[2]), steps=int(m[3]))
        elif current is not None and (m := FIXTIME.match(line)):
            current["fix"][m[1]] = float(m[3])
        elif current is not None and (m := TIMER.match(line)):
            current["timer"][m[1]] = float(m[2])
    return [b for b in out if "loop" in b]


def paired_ratios(bl: list[dict], without: str, with_: str) -> list[float]:
    """Loop-time ratios with/without of consecutive pairs of blocks."""
    ratios = []
    for a, b in zip(bl, bl[1:]):
        if a["label"] == without and b["label"] == with_:
            ratios.append(b["loop"] / a["loop"])
    return ratios


def median(xs):
    return statistics.median(xs) if xs else float("nan")


# --- benchmarks of the shipped decks ------------------------------------------------

# The package's styles (the fixes this package adds); everything else in a
# deck's loop is the engine's own work.
PACKAGE_STYLES = ("bag/chain", "bag/chain/segments", "check/finite", "damping/cundall", "energy/balance", "stress/region", "timestep/critical",
                  "wall/servo")
# The engine's parts reported beside the styles: its timer lines, and the
# integrator fixes (inside "Modfy" of the timer, so listed apart).
ENGINE_TIMERS = ("Pair", "Neigh", "Comm", "Outpt", "Other")
ENGINE_FIXES = ("nve/sphere", "enforce2d")
FIXLINE = re.compile(r"^Fix (\S+) (\S+) time \(%\) = ([0-9.eE+-]+) \(([0-9.eE+-]+)\)")
LOOP_ATOMS = re.compile(r"^Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def run_blocks(log: str | Path) -> list[dict]:
    """Every run of a log with its timing (``modify_timing on``): loop time,
    steps, atoms, the timer lines and the per-fix times keyed by (ID, style).
    Runs of 0 steps are left out.  Labels (``BENCH block <label>``) are kept
    when present, else the label is ''."""
    out: list[dict] = []
    label = ""
    current: dict | None = None
    for line in Path(log).read_text(errors="replace").splitlines():
        if line.startswith("BENCH block "):
            label = line.split(None, 2)[2].strip()
        elif m := LOOP_ATOMS.match(line):
            current = {"label": label, "loop": float(m[1]), "procs": int(m[2]), "steps": int(m[3]),
                       "atoms": int(m[4]), "fix": {}, "timer": {}}
            out.append(current)
        elif current is not None and (m := FIXLINE.match(line)):
            current["fix"][(m[1], m[2])] = float(m[3])
        elif current is not None and (m := TIMER.match(line)):
            current["timer"][m[1]] = float(m[2])
    return [b for b in out if b["steps"] > 0]


def shares(bl: list[dict]) -> dict:
    """Sums over blocks: loop time, particle-steps and the time of each part
    (package styles by style name, fixes of the same style added; engine
    timers; integrator fixes; the other fixes together)."""
    tot = {"loop": 0.0, "steps": 0, "atom_steps": 0.0, "style": {}, "engine": {}, "other_fixes": 0.0}
    for b in bl:
        tot["loop"] += b["loop"]
        tot["steps"] += b["steps"]
        tot["atom_steps"] += b["steps"] * b["atoms"]
        for k in ENGINE_TIMERS:
            tot["engine"][k] = tot["engine"].get(k, 0.0) + b["timer"].get(k, 0.0)
        for (fid, style), t in b["fix"].items():
            if style in PACKAGE_STYLES:
                tot["style"][style] = tot["style"].get(style, 0.0) + t
            elif style in ENGINE_FIXES:
                tot["engine"][style] = tot["engine"].get(style, 0.0) + t
            else:
                tot["other_fixes"] += t
    return tot


def share_table(runs: dict[str, list[list[dict]]]) -> list[str]:
    """Markdown rows: one column per kind of run (e.g. 'this build',
    'baseline'), each with the parts' shares of the loop time over all its
    rounds and, with several rounds, the range of the rounds' own shares (the
    machine is shared: the scatter is part of the figure); then the cost per
    particle-step.  `runs` maps a column title to its rounds' blocks."""
    tots = {k: shares([b for r in v for b in r]) for k, v in runs.items()}
    per_round = {k: [shares(r) for r in v if r] for k, v in runs.items()}
    styles = sorted({s for t in tots.values() for s in t["style"]})
    head = "| part | " + " | ".join(tots) + " |"
    rows = [head, "|---|" + "---|" * len(tots)]

    def cell(k, get):
        t = tots[k]
        v = get(t)
        if v is None:
            return "-"
        text = f"{100 * v / t['loop']:.2f} %"
        rs = [get(r) or 0.0 for r in per_round[k]]
        if len(rs) > 1:
            fr = [100 * x / r["loop"] for x, r in zip(rs, per_round[k])]
            text += f" ({min(fr):.2f}-{max(fr):.2f})"
        return text

    def row(name, get):
        rows.append(f"| {name} | " + " | ".join(cell(k, get) for k in tots) + " |")
    for s in styles:
        row(f"fix {s}", lambda t, s=s: t["style"].get(s))
    row("**package styles together**", lambda t: sum(t["style"].values()))
    for k in ENGINE_TIMERS[:1] + ENGINE_FIXES + ENGINE_TIMERS[1:]:
        row(k if k in ENGINE_TIMERS else f"fix {k}", lambda t, k=k: t["engine"].get(k))
    row("other fixes (engine: print, property/global, store/force, ...)", lambda t: t["other_fixes"])
    cells = [f"{1e9 * t['loop'] / t['atom_steps']:.1f}" for t in tots.values()]
    rows.append("| loop cost [ns per particle-step] | " + " | ".join(cells) + " |")
    cells = [f"{1e6 * t['loop'] / t['steps']:.1f}" for t in tots.values()]
    rows.append("| loop cost [us per step] | " + " | ".join(cells) + " |")
    cells = [f"{t['steps']} in {len(per_round[k])} round(s)" for k, t in tots.items()]
    rows.append("| steps timed | " + " | ".join(cells) + " |")
    return rows


def ratio_line(ratios: list[float], what: str) -> str:
    """Median and range of loop-time ratios of interleaved rounds."""
    if not ratios:
        return ""
    return (f"Loop time {what}: median ratio {median(ratios):.3f} (range {min(ratios):.3f} .. "
            f"{max(ratios):.3f}, {len(ratios)} interleaved pairs of rounds).\n")


def load_note() -> str:
    """The machine's load average at the time of the call (shared machine)."""
    try:
        return "load average " + " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "load average unknown"


def paper_scene(folder: Path, build: str, np: int = 1) -> Path:
    """The paper's prepared sample (soilbag generate defaults, seed 1, then
    decks/sample_prep at `np` ranks), made once in `folder` and reused; the
    folder holding soil_packed.restart and the scene (scene.json, scene.in)."""
    import os
    import subprocess
    import sys
    from soilbag.io.runner import ROOT, run_deck
    if (folder / "soil_packed.restart").exists() and (folder / "scene.json").exists():
        return folder
    folder.mkdir(parents=True, exist_ok=True)
    subprocess.run([sys.executable, "-m", "soilbag", "generate", "--out", str(folder / "bag.data"), "--seed", "1"],
                   check=True, capture_output=True, env={**os.environ, "PYTHONPATH": str(ROOT / "postproc")})
    run_deck(ROOT / "decks" / "sample_prep" / "in.sample_prep", folder, np=np, build=build, timeout=3600,
             variables={"libdir": ROOT / "decks" / "lib", "out": folder})
    return folder


def children_cpu() -> float:
    """CPU seconds (user + system) of the finished child processes so far
    (mpirun and the ranks it waited for): unlike the wall time it hardly
    depends on how many other jobs share the machine."""
    import resource
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def interleaved(run_one, builds: dict[str, str], rounds: int) -> dict[str, list[list[dict]]]:
    """Runs `run_one(build, folder_tag) -> blocks` for every build in turn,
    `rounds` times (A B A B ...), so machine drifts hit all builds alike.
    Returns, per build title, the blocks of each round; each round's first
    block carries the round's CPU time ("cpu": seconds of the whole run)."""
    out: dict[str, list[list[dict]]] = {k: [] for k in builds}
    for r in range(rounds):
        for title, build in builds.items():
            before = children_cpu()
            bl = run_one(build, f"{title.replace(' ', '_')}_{r}")
            if bl:
                bl[0]["cpu"] = children_cpu() - before
            out[title].append(bl)
    return out


def cpu_line(per_round: dict[str, list[list[dict]]], num: str | None = None, den: str | None = None) -> str:
    """CPU time of each round's whole run (set-up included) per build and, for
    two builds, the ratios of the same rounds."""
    parts = []
    for k, v in per_round.items():
        cpus = [r[0].get("cpu", float("nan")) for r in v if r]
        parts.append(f"{k}: " + ", ".join(f"{c:.1f}" for c in cpus) + " s")
    text = "CPU time of each round's run (user + system, set-up included): " + "; ".join(parts) + "."
    if num and den and num in per_round and den in per_round:
        ratios = [a[0]["cpu"] / b[0]["cpu"] for a, b in zip(per_round[num], per_round[den]) if a and b]
        if ratios:
            text += (f" CPU time {num} / {den}: median {median(ratios):.3f} (range {min(ratios):.3f} .. "
                     f"{max(ratios):.3f}).")
    return text + "\n"


def round_ratios(per_round: dict[str, list[list[dict]]], num: str, den: str) -> list[float]:
    """Loop-time ratios num/den of the same round."""
    return [sum(b["loop"] for b in a) / sum(b["loop"] for b in c)
            for a, c in zip(per_round[num], per_round[den])]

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

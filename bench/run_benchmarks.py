#!/usr/bin/env python3
"""Benchmarks and studies (``make bench``): not tests, and never timed in tests.

Each folder ``bench/<name>/`` with a ``bench.py`` defining ``run(out, build, quick)``
is one benchmark; it writes its results into ``runs/bench/<name>/`` and returns a
Markdown summary, printed here and collected in ``runs/bench/summary.md``.
Ratios are measured inside one engine run (blocks alternating with and without
the style), so machine speed drifts cancel.

With ``--baseline DIR`` the benchmarks that take one (the shipped decks',
``bench/deck_*``) also run DIR/liggghts-soilbag, alternating with this build
(A B A B ...), and report both and the loop-time ratios: a before/after
comparison measured in one session.

Usage: bench/run_benchmarks.py [--build build] [--only name ...] [--quick] [--baseline DIR]
"""
from __future__ import annotations

import argparse
import importlib.util
import inspect
import platform
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "postproc"))


def machine() -> str:
    cpu = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import os
    return f"{platform.node()}, {cpu}, {os.cpu_count()} cores, {time.strftime('%Y-%m-%d')}"


def main(argv=None) -> int:
    from soilbag.io.options import Parser, check_build
    p = Parser(prog="bench/run_benchmarks.py", description=__doc__,
               formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--build", default=str(ROOT / "build"))
    p.add_argument("--only", nargs="*", default=None)
    p.add_argument("--quick", action="store_true", help="shorter blocks (a smoke run, noisier)")
    p.add_argument("--baseline", default=None,
                   help="folder holding another liggghts-soilbag to compare with (deck benchmarks)")
    a = p.parse_args(argv)
    names = sorted(d.name for d in HERE.iterdir() if (d / "bench.py").exists())
    unknown = [n for n in a.only or [] if n not in names]
    if unknown:
        p.error(f"--only {' '.join(unknown)}: no such benchmark (the benchmarks: {', '.join(names)})")
    check_build(p, a.build)
    if a.baseline is not None:
        check_build(p, a.baseline, flag="--baseline")
    if a.only:
        names = [n for n in names if n in a.only]
    out_root = ROOT / "runs" / "bench"
    out_root.mkdir(parents=True, exist_ok=True)
    parts = [f"# Benchmarks\n\nMachine: {machine()}\n"]
    for name in names:
        spec = importlib.util.spec_from_file_location(f"bench_{name}", HERE / name / "bench.py")
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        print(f"== {name}", flush=True)
        if a.baseline and "baseline" in inspect.signature(mod.run).parameters:
            text = mod.run(out_root / name, a.build, a.quick, baseline=str(Path(a.baseline).resolve()))
        else:
            text = mod.run(out_root / name, a.build, a.quick)
        print(text, flush=True)
        parts.append(text)
    (out_root / "summary.md").write_text("\n".join(parts))
    print(f"summary: {out_root / 'summary.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Soak test of the paper's cyclic test (issue 12, item 10; `make soak`, not in the
test suite): the main job's sample preparation, then decks/soilbag_cyclic with
`--cycles` cycles (20) and its energy outputs on, while the resident memory (RSS)
of every engine rank is sampled every second.  Reports, per cycle, the energy
balance (plate work against the changes of kinetic and elastic energy and the
dissipation: soilbag.analysis.accuracy.energy_balance), the soil outside the bag
and the bonds beyond the leak limit, the atom count of every run block (the deck
stops on a lost atom: thermo_modify lost error) and the RSS over time.

    bench/soak.py --build build --np 2 --out runs/soak                       # the paper's bag
    bench/soak.py --build build --np 2 --out runs/soak_small --B 0.2 --H 0.06 --count 100
Writes <out>/soak.md and <out>/soak.json (and the runs' folders)."""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import threading
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "postproc"))

from soilbag.analysis.accuracy import energy_balance  # noqa: E402
from soilbag.io.options import Parser, check_build, folder_to_write, positive_int  # noqa: E402
from soilbag.io.readers import read_table  # noqa: E402
from soilbag.io.runner import driver_path, run_deck  # noqa: E402
from soilbag.presentation.progress import Progress  # noqa: E402
from soilbag.studies.paper import DECKS, GENERATOR_OPTIONS, PHASES, prepare  # noqa: E402


class RssSampler(threading.Thread):
    """Samples VmRSS of the engine processes running in `folder` every `period` s."""

    def __init__(self, driver: Path, folder: Path, period: float = 1.0):
        super().__init__(daemon=True)
        self.driver, self.folder, self.period = os.path.realpath(driver), str(folder), period
        self.samples: list[tuple[float, dict[int, int]]] = []     # (time since start, {pid: RSS kB})
        self.stop = threading.Event()
        self.t0 = time.monotonic()

    def pids(self) -> list[int]:
        out = []
        for d in Path("/proc").iterdir():
            if not d.name.isdigit():
                continue
            try:
                cmd = (d / "cmdline").read_bytes().split(b"\0")
            except OSError:
                continue
            words = [w.decode(errors="replace") for w in cmd]
            if words and words[0] and os.path.realpath(words[0]) == self.driver and self.folder in words:
                out.append(int(d.name))
        return out

    @staticmethod
    def rss(pid: int) -> int | None:
        try:
            for line in Path(f"/proc/{pid}/status").read_text().splitlines():
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
        except OSError:
            return None
        return None

    def run(self):
        with open(self.folder + "/rss.txt", "w") as f:
            f.write("# t[s] rss_total[kB] rss_of_each_rank[kB]...\n")
            while not self.stop.wait(self.period):
                got = {p: r for p in self.pids() if (r := self.rss(p)) is not None}
                if got:
                    t = time.monotonic() - self.t0
                    self.samples.append((t, got))
                    f.write(f"{t:.3f} {sum(got.values())} " + " ".join(str(got[k]) for k in sorted(got)) + "\n")
                    f.flush()


def read_rss(path: Path) -> list[tuple[float, dict[int, int]]]:
    """The samples of an rss.txt (t, total, each rank) as RssSampler keeps them."""
    out = []
    for line in path.read_text().splitlines():
        w = line.split()
        if w and not w[0].startswith("#") and len(w) > 2:
            out.append((float(w[0]), {k: int(v) for k, v in enumerate(w[2:])}))
    return out


def memory_summary(samples) -> dict:
    """RSS summed over the ranks: after start-up (the first sample past 5 % of the
    run), at the end, the largest, and the growth from the start-up value."""
    if len(samples) < 3:
        return {"samples": len(samples)}
    t = [s[0] for s in samples]
    total = [sum(s[1].values()) for s in samples]
    k0 = next(i for i, x in enumerate(t) if x >= 0.05 * t[-1])
    first, last, peak = total[k0], total[-1], max(total[k0:])
    # least-squares slope over the rest of the run, kB per minute
    ts, ys = t[k0:], total[k0:]
    n = len(ts)
    mt, my = sum(ts) / n, sum(ys) / n
    var = sum((x - mt) ** 2 for x in ts)
    slope = sum((x - mt) * (y - my) for x, y in zip(ts, ys)) / var * 60 if var > 0 else 0.0
    return {"samples": len(samples), "ranks": max(len(s[1]) for s in samples), "rss_start_kB": first,
            "rss_end_kB": last, "rss_peak_kB": peak, "growth_kB": last - first,
            "growth_percent": 100.0 * (last - first) / first, "slope_kB_per_min": slope,
            "t_start_s": t[k0], "t_end_s": t[-1]}


def main(argv=None) -> int:
    p = Parser(prog="bench/soak.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--np", type=positive_int, default=2, help="MPI ranks (2)")
    p.add_argument("--cycles", type=positive_int, default=20, help="load cycles (20)")
    p.add_argument("--seed", type=positive_int, default=1)
    p.add_argument("--out", type=folder_to_write, default=str(ROOT / "runs" / "soak"))
    p.add_argument("--build", default=None, help="build folder holding liggghts-soilbag")
    p.add_argument("--report-only", action="store_true",
                   help="no run: the report of the soak in --out as far as it got (a soak stopped before its end: "
                        "the complete cycles)")
    p.add_argument("--rss", default=None, help="with --report-only: the RSS samples (default <out>/cyclic/rss.txt)")
    g = p.add_argument_group("the sample (soilbag.io.generator; the paper's bag unless given)")
    for flag, typ, what in GENERATOR_OPTIONS:
        g.add_argument(flag, type=typ, default=None, help=what)
    a = p.parse_args(argv)
    if not a.report_only:
        check_build(p, a.build)
    out = Path(a.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    geometry_args = []
    for flag, _, _ in GENERATOR_OPTIONS:
        v = getattr(a, flag[2:].replace("-", "_"))
        if v is not None:
            geometry_args += [flag, str(v)]
    folder = out / "cyclic"
    if a.report_only:
        if not (folder / "cyclic.txt").is_file():
            p.error(f"--report-only: {folder / 'cyclic.txt'}: no such file (run the soak first)")
        rss_file = Path(a.rss) if a.rss else folder / "rss.txt"
        samples = read_rss(rss_file) if rss_file.is_file() else []
        log = (folder / "log.liggghts").read_text(errors="replace")
        run_info = json.loads((folder / "run_soilbag_cyclic.json").read_text()) if (
            folder / "run_soilbag_cyclic.json").is_file() else {}
        wall = cyclic_wall = float(run_info.get("wall_s") or (samples[-1][0] if samples else 0.0))
        load0 = load1 = os.getloadavg()
        seed = a.seed
    else:
        start = time.monotonic()
        load0 = os.getloadavg()
        prep = prepare(out, a.seed, a.np, a.build, 1, {}, geometry_args)
        seed = prep.seed
        folder.mkdir(parents=True, exist_ok=True)
        sampler = RssSampler(driver_path(a.build).resolve(), folder)
        sampler.start()

        def parse(v):
            return v[3], f"cycle {int(v[1])}, {PHASES.get(int(v[2]), v[2])}, strain {v[6]:.3f}"
        prog = Progress(parse, label="soak, cyclic test ")
        res = run_deck(DECKS / "soilbag_cyclic" / "in.soilbag_cyclic", folder, np=a.np, build=a.build, check=False,
                       timeout=None, on_line=prog.feed,
                       variables={"libdir": DECKS / "lib", "out": folder, "scenedir": prep.folder,
                                  "cycles": a.cycles, "energy": 1, "snapshots": 0})
        prog.close()
        sampler.stop.set()
        sampler.join()
        samples = sampler.samples
        wall, cyclic_wall = time.monotonic() - start, res.wall_time
        load1 = os.getloadavg()
        if res.returncode != 0:
            print("\n".join(res.errors()) or res.output[-2000:], file=sys.stderr)
            raise SystemExit(f"the cyclic test failed (exit {res.returncode})")
        log = res.output

    cyc = read_table(folder / "cyclic.txt")
    en = read_table(folder / "energy.txt")
    finished = len(cyc["progress[-]"]) > 0 and cyc["progress[-]"][-1] >= 1
    by_step = {int(s): k for k, s in enumerate(cyc["step[-]"])}
    n = min(len(en["step[-]"]), len(cyc["step[-]"]))
    en = {k: v[:n] for k, v in en.items()}
    rows = [by_step[int(s)] for s in en["step[-]"]]
    balance = energy_balance(en, cyc["cycle[-]"][rows])
    if not finished:
        balance = balance[:-1]        # the cycle the run was stopped in is not complete
    atoms = [int(line.split(" with ")[1].split()[0]) for line in log.splitlines()
             if line.startswith("Loop time") and " with " in line]
    mem = memory_summary(samples)
    per_cycle = []
    rss = [sum(s[1].values()) for s in samples]
    for b in balance:
        idx = [k for k, c in enumerate(cyc["cycle[-]"]) if int(c) == b.cycle]
        t_end = float(cyc["t[s]"][idx[-1]])
        # RSS at the end of the cycle: the sample nearest in wall time to the cycle's share of the rows
        frac = (idx[-1] + 1) / len(cyc["t[s]"])
        k = min(len(rss) - 1, int(frac * len(rss))) if rss else None
        per_cycle.append({"cycle": b.cycle, "t_end[s]": t_end, "W_plate[J/m]": b.work, "dKE[J/m]": b.d_kinetic,
                          "dE_elastic[J/m]": b.d_elastic, "D_damp[J/m]": b.damping, "D_visc[J/m]": b.viscous,
                          "D_tang[J/m]": b.friction, "imbalance[J/m]": b.imbalance,
                          "relative_imbalance[-]": b.relative_imbalance,
                          "outside_end[-]": int(cyc["outside[-]"][idx[-1]]),
                          "stretched_max[-]": int(max(cyc["stretched[-]"][idx])),
                          "strain_max_bond[-]": float(max(cyc["strain_max[-]"][idx])),
                          "strain_end[-]": float(cyc["strain[-]"][idx[-1]]),
                          "rss_kB": rss[k] if k is not None else None})
    summary = {"command": "bench/soak.py " + " ".join(sys.argv[1:] if argv is None else argv),
               "date": time.strftime("%Y-%m-%d %H:%M"), "machine": f"{platform.node()}, {os.cpu_count()} cores",
               "load_average_start": load0, "load_average_end": load1, "np": a.np, "cycles": a.cycles,
               "finished": bool(finished), "cycles_complete": len(per_cycle),
               "generator_args": geometry_args, "seed": seed, "wall_s": wall, "cyclic_wall_s": cyclic_wall,
               "atoms_per_block": {"min": min(atoms), "max": max(atoms), "blocks": len(atoms)} if atoms else {},
               "memory": mem, "cycles_table": per_cycle}
    (out / "soak.json").write_text(json.dumps(summary, indent=1) + "\n")
    worst = max(abs(c["relative_imbalance[-]"]) for c in per_cycle)
    title = (f"# Soak: {a.cycles} cycles of the paper's cyclic test" if finished else
             f"# Soak: {len(per_cycle)} of {a.cycles} cycles of the paper's cyclic test (stopped in cycle "
             f"{int(cyc['cycle[-]'][-1])}; the complete cycles below)")
    lines = [title,
             "", (f"`{summary['command']}`, {summary['date']}, {summary['machine']}: the report of the run in "
                  f"{folder} as far as it got (the RSS samples span {mem.get('t_end_s', 0) / 60:.1f} min)."
                  if a.report_only else
                  f"`{summary['command']}`, {summary['date']}, {summary['machine']}, {a.np} ranks, load average "
                  f"{load0[0]:.1f} at the start and {load1[0]:.1f} at the end; wall time {wall / 60:.1f} min "
                  f"(cyclic test {cyclic_wall / 60:.1f} min)."), "",
             f"* atoms in every one of the {len(atoms)} run blocks: {min(atoms)}..{max(atoms)} "
             "(the deck stops on a lost atom: thermo_modify lost error)" if atoms else "* no run block",
             f"* largest |imbalance| / plate work of a cycle: {worst:.2e}",
             f"* RSS summed over {mem.get('ranks')} ranks: {mem.get('rss_start_kB', 0) / 1024:.1f} MiB after start-up, "
             f"{mem.get('rss_end_kB', 0) / 1024:.1f} MiB at the end (peak {mem.get('rss_peak_kB', 0) / 1024:.1f} MiB; "
             f"growth {mem.get('growth_kB', 0)} kB = {mem.get('growth_percent', 0):+.2f} %, fitted slope "
             f"{mem.get('slope_kB_per_min', 0):+.1f} kB/min over {mem.get('samples')} samples)", "",
             "| cycle | t_end [s] | W_plate [J/m] | dKE [J/m] | dE_elastic [J/m] | D_damp [J/m] | D_visc [J/m] | "
             "D_tang [J/m] | imbalance / W | outside at end | bonds beyond the leak limit (max) | largest bond strain | "
             "strain at end | RSS [MiB] |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in per_cycle:
        lines.append(f"| {c['cycle']} | {c['t_end[s]']:.3f} | {c['W_plate[J/m]']:.4g} | {c['dKE[J/m]']:.2e} | "
                     f"{c['dE_elastic[J/m]']:.4g} | {c['D_damp[J/m]']:.4g} | {c['D_visc[J/m]']:.4g} | "
                     f"{c['D_tang[J/m]']:.4g} | {c['relative_imbalance[-]']:.2e} | {c['outside_end[-]']} | "
                     f"{c['stretched_max[-]']} | {c['strain_max_bond[-]']:.4f} | {c['strain_end[-]']:.4f} | "
                     f"{(c['rss_kB'] or 0) / 1024:.1f} |")
    (out / "soak.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines[:8]))
    print(f"\nsoak report: {out / 'soak.md'}")
    return 0


if __name__ == "__main__":
    from soilbag.io.options import guarded
    sys.exit(guarded(main, prog="bench/soak.py"))

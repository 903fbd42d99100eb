"""The main job (``make run``).

Until the paper's soilbag decks exist this runs the demonstration deck of
``fix damping/cundall`` (``decks/damping_demo``): disks settle under gravity,
damping removes their energy.  It shows progress, then writes a figure and a
short report into the run folder and prints their paths.
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
from pathlib import Path

import numpy as np

from .progress import Progress, steps_parser
from .readers import read_table
from .runner import ROOT, run_deck


def demo(out: Path, np_ranks: int, build: str | None, time_s: float) -> int:
    deck = ROOT / "decks" / "damping_demo" / "in.damping_demo"
    dt = 2e-5  # the deck's time step
    progress = Progress(steps_parser(round(time_s / dt)), label="damping demo ")
    result = run_deck(deck, out, np=np_ranks, build=build, check=False, timeout=3600,
                      variables={"libdir": ROOT / "decks" / "lib", "time": time_s, "out": out},
                      on_line=progress.feed)
    progress.close()
    if result.returncode != 0:
        print("\n".join(result.errors()) or result.output[-2000:], file=sys.stderr)
        return result.returncode

    e = read_table(out / "energy.txt")
    t = e["t[s]"]
    kinetic = e["E_kin[J]"] + e["E_rot[J]"]
    balance = kinetic + e["E_pot[J]"] + e["E_diss[J]"]

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    ax[0].semilogy(t, np.maximum(kinetic, 1e-12), label="kinetic (translation + rotation)")
    ax[0].set_xlabel("time t [s]")
    ax[0].set_ylabel("energy per metre of thickness [J/m]")
    ax[0].set_title("Settling: kinetic energy")
    ax[0].legend()
    ax[1].plot(t, e["E_pot[J]"] - e["E_pot[J]"][0], label="gravitational energy change")
    ax[1].plot(t, e["E_diss[J]"], label="dissipated by damping/cundall")
    ax[1].plot(t, balance[0] - balance, "k--", label="friction losses + energy stored in contacts")
    ax[1].set_xlabel("time t [s]")
    ax[1].set_ylabel("energy per metre of thickness [J/m]")
    ax[1].set_title("Where the energy went")
    ax[1].legend(fontsize=8)
    figure = out / "damping_demo.png"
    fig.savefig(figure, dpi=120)
    plt.close(fig)

    report = out / "report.md"
    report.write_text(
        "# Damping demonstration (fix damping/cundall)\n\n"
        f"Deck `decks/damping_demo/in.damping_demo`, {np_ranks} MPI rank(s), "
        f"{time_s:g} s simulated, wall time {result.wall_time:.1f} s on {platform.node()}.\n\n"
        "| quantity | value |\n|---|---|\n"
        f"| peak kinetic energy [J/m] | {kinetic.max():.4g} |\n"
        f"| final kinetic energy [J/m] | {kinetic[-1]:.3g} |\n"
        f"| gravitational energy released [J/m] | {e['E_pot[J]'][0] - e['E_pot[J]'][-1]:.4g} |\n"
        f"| dissipated by local damping [J/m] | {e['E_diss[J]'][-1]:.4g} |\n\n"
        f"![energy]({figure.name})\n")
    print(f"figure: {figure}\nreport: {report}\nrun folder: {out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--np", type=int, default=2, help="MPI ranks (default 2)")
    p.add_argument("--build", default=None, help="build folder holding liggghts-soilbag")
    p.add_argument("--out", default=str(ROOT / "runs" / "main"), help="run folder")
    p.add_argument("--time", type=float, default=0.6, help="simulated time [s]")
    a = p.parse_args(argv)
    out = Path(a.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    return demo(out, a.np, a.build, a.time)


if __name__ == "__main__":
    sys.exit(main())

"""The front door: ``python3 -m soilbag COMMAND [options]`` (``--help`` on each).

    run        the paper's cyclic test end to end (the main job, ``make run``), any bag
    generate   write a bag (or a stack of bags, or a biaxial sample) as a LIGGGHTS data file
               with its scene description
    assemble   place prepared bags in a layout: a column, a wall, a foundation (structures)
    post       tables, figures, report and summary.json of a run folder
    compare    runs side by side: metrics with differences, overlaid figures, what differs
    deck       run one deck through the driver under mpirun, here
    biaxial    the biaxial tests of the soil alone: phi_s, c_s (``make biaxial``)
    stability  the stiff and extreme cases (``make stability``)
    study      error against run time of the cyclic test (``make study``)
    failure    bags compressed to failure against the strength formula (``make failure``)
    ensemble   the cyclic test over independently generated samples, with intervals (``make ensemble``)
    engines    the reduced paper test in LIGGGHTS and in LAMMPS over samples, paired (``make engines``)
"""
from __future__ import annotations

import importlib
import sys

COMMANDS = {
    "run": ("soilbag.studies.paper", "the paper's cyclic test end to end, any bag (the main job, make run)"),
    "generate": ("soilbag.io.generator", "write a bag, a stack of bags or a biaxial sample as a data file, "
                 "with its scene description"),
    "assemble": ("soilbag.io.assembly", "place prepared bags in a layout: a column, a wall in running bond, a "
                 "foundation (structures of many bags)"),
    "post": ("soilbag.presentation.post", "tables, figures, report and summary.json of one run folder"),
    "compare": ("soilbag.presentation.compare", "runs side by side: metrics with differences, overlaid "
                "figures, what differs between their scenes and variables"),
    "deck": ("soilbag.io.runner", "run one deck through the driver under mpirun, here"),
    "biaxial": ("soilbag.studies.biaxial", "the biaxial tests of the soil alone: phi_s, c_s (make biaxial)"),
    "stability": ("soilbag.studies.stability", "the stiff and extreme cases (make stability)"),
    "study": ("soilbag.studies.accuracy", "error against run time of the cyclic test (make study)"),
    "failure": ("soilbag.studies.failure", "bags compressed to failure against the strength formula (make failure)"),
    "ensemble": ("soilbag.studies.ensemble", "the cyclic test over independently generated samples, with intervals "
                 "(make ensemble)"),
    "engines": ("soilbag.studies.engines", "the reduced paper test in LIGGGHTS and in LAMMPS over generated samples, "
                "paired, with an in-engine twin as the control (make engines)"),
}


def usage() -> str:
    width = max(map(len, COMMANDS))
    rows = "\n".join(f"  {name:<{width}}  {what}" for name, (_, what) in COMMANDS.items())
    return (f"usage: python3 -m soilbag COMMAND [options]   (python3 -m soilbag COMMAND --help)\n\n"
            f"commands:\n{rows}\n")


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(usage(), end="")
        return 0
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"soilbag: unknown command '{name}'\n\n{usage()}", end="", file=sys.stderr)
        return 2
    module = importlib.import_module(COMMANDS[name][0])
    sys.argv[0] = f"python3 -m soilbag {name}"      # argparse's prog in the usage lines
    from .io.options import guarded
    return guarded(module.main, rest, prog=f"python3 -m soilbag {name}")


if __name__ == "__main__":
    sys.exit(main())

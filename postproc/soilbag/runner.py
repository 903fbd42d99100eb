"""Run decks through the driver, under mpirun, from Python.

One place knows how a deck is launched: the driver binary of the engine
(LIGGGHTS: ``build/liggghts-soilbag`` or ``$SOILBAG_DRIVER``; LAMMPS:
``build/lmp-soilbag`` or ``$SOILBAG_LMP_DRIVER``) and the launcher
``scripts/soilbag-mpirun`` (which adds the flags this platform needs:
``--allow-run-as-root`` as root, ``--oversubscribe``).  Tests, the main job and
the benchmarks all call :func:`run_deck`.  The driver itself sets the deck
variable ``engine`` (liggghts or lammps) that selects the engine's lines of
the decks (decks/lib/<engine>/).
"""
from __future__ import annotations

import os
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping, Sequence

# LIGGGHTS 3.8's Error::all() sometimes appends a "Tip of the day" read from
# freed memory (an engine bug, about one error exit in ten): never let its
# bytes break decoding.
TEXT = {"encoding": "utf-8", "errors": "replace"}

ROOT = Path(os.environ.get("SOILBAG_ROOT", Path(__file__).resolve().parents[2]))


ENGINES = ("liggghts", "lammps")
DRIVERS = {"liggghts": "liggghts-soilbag", "lammps": "lmp-soilbag"}
DRIVER_ENV = {"liggghts": "SOILBAG_DRIVER", "lammps": "SOILBAG_LMP_DRIVER"}
LOG_FILES = {"liggghts": "log.liggghts", "lammps": "log.lammps"}


def check_engine(engine: str) -> str:
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    return engine


def driver_path(build: str | os.PathLike | None = None, engine: str = "liggghts") -> Path:
    """The driver executable of ``engine``: ``$SOILBAG_DRIVER`` (LIGGGHTS) or
    ``$SOILBAG_LMP_DRIVER`` (LAMMPS; set but empty: not built), else
    ``<build>/liggghts-soilbag`` or ``<build>/lmp-soilbag``."""
    env = os.environ.get(DRIVER_ENV[check_engine(engine)])
    if build is None and env is not None:
        return Path(env) if env else Path("/nonexistent") / DRIVERS[engine]
    path = Path(build or ROOT / "build") / DRIVERS[engine]
    return path if path.is_absolute() else (Path.cwd() / path)


def engine_available(engine: str, build: str | os.PathLike | None = None) -> bool:
    """Whether the driver of ``engine`` was built (LAMMPS is optional)."""
    return driver_path(build, engine).is_file()


def mpirun_path() -> Path:
    return Path(os.environ.get("SOILBAG_MPIRUN", ROOT / "scripts" / "soilbag-mpirun"))


@dataclass
class RunResult:
    """What a run left behind: its exit code, its screen output and its folder."""
    returncode: int
    stdout: str
    stderr: str
    cwd: Path
    wall_time: float
    command: list[str] = field(default_factory=list)
    engine: str = "liggghts"

    @property
    def output(self) -> str:
        return self.stdout + self.stderr

    @property
    def log(self) -> Path:
        """The engine's log file (log.liggghts or log.lammps)."""
        return self.cwd / LOG_FILES[self.engine]

    def errors(self) -> list[str]:
        """The engine's ERROR lines (all ranks)."""
        return [l for l in self.output.splitlines() if l.startswith("ERROR")]

    def warnings(self) -> list[str]:
        return [l for l in self.output.splitlines() if l.startswith("WARNING")]


class DeckError(RuntimeError):
    pass


def command(deck: str | os.PathLike, np: int = 1, variables: Mapping[str, object] | None = None,
            build: str | os.PathLike | None = None, extra: Sequence[str] = (),
            engine: str = "liggghts") -> list[str]:
    cmd = [str(mpirun_path()), "-np", str(np), str(driver_path(build, engine)), "-in", str(deck)]
    for name, value in (variables or {}).items():
        cmd += ["-var", str(name), str(value)]
    return cmd + list(extra)


def run_deck(deck: str | os.PathLike, cwd: str | os.PathLike, np: int = 1,
             variables: Mapping[str, object] | None = None, build: str | os.PathLike | None = None,
             check: bool = True, timeout: float | None = 600,
             on_line: Callable[[str], None] | None = None, extra: Sequence[str] = (),
             engine: str = "liggghts") -> RunResult:
    """Runs ``deck`` with ``np`` ranks in folder ``cwd`` (created if needed),
    through the driver of ``engine`` (liggghts or lammps).

    ``variables`` become ``-var name value`` switches.  ``on_line`` receives each
    screen line as it arrives (progress display).  With ``check`` a failed run
    raises :class:`DeckError` carrying the engine's ERROR lines.
    """
    cwd = Path(cwd)
    cwd.mkdir(parents=True, exist_ok=True)
    deck = Path(deck).resolve()
    cmd = command(deck, np, variables, build, extra, engine)
    start = time.monotonic()
    if on_line is None:
        proc = subprocess.run(cmd, cwd=cwd, capture_output=True, timeout=timeout,
                              stdin=subprocess.DEVNULL, **TEXT)
        out, err, code = proc.stdout, proc.stderr, proc.returncode
    else:
        lines = []
        with subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                              stdin=subprocess.DEVNULL, bufsize=1, **TEXT) as proc:
            assert proc.stdout is not None
            for line in proc.stdout:
                lines.append(line)
                on_line(line.rstrip("\n"))
            code = proc.wait(timeout=timeout)
        out, err = "".join(lines), ""
    result = RunResult(code, out, err, cwd, time.monotonic() - start, cmd, engine)
    if check and code != 0:
        msgs = "\n".join(result.errors()) or result.output[-3000:]
        raise DeckError(f"deck {deck.name} failed (exit {code}) with {np} rank(s) in {engine}:\n{msgs}")
    return result


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m soilbag.runner -np N deck [name=value ...]``: run a deck here."""
    import argparse
    p = argparse.ArgumentParser(description=main.__doc__)
    p.add_argument("deck")
    p.add_argument("-np", type=int, default=1)
    p.add_argument("--engine", choices=ENGINES, default="liggghts")
    p.add_argument("vars", nargs="*", help="deck variables as name=value")
    a = p.parse_args(argv)
    variables = dict(v.split("=", 1) for v in a.vars)
    res = run_deck(a.deck, Path.cwd(), a.np, variables, check=False, on_line=print, engine=a.engine)
    return res.returncode


if __name__ == "__main__":
    sys.exit(main())

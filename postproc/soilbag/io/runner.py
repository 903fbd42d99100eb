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

import json
import os
import platform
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

ROOT = Path(os.environ.get("SOILBAG_ROOT", Path(__file__).resolve().parents[3]))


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


def variables_from_pairs(pairs, what: str = "-var") -> dict[str, str]:
    """(name, value) pairs as a dict; a repeated name is an error (LIGGGHTS
    would keep the first and ignore the second without a word)."""
    out: dict[str, str] = {}
    for name, value in pairs:
        if name in out:
            raise DeckError(f"{what} {name} given twice ({out[name]} and {value}): give each variable once")
        out[name] = value
    return out


def check_variables(deck: Path, variables: Mapping[str, object], cwd: Path, extra: Sequence[str] = (),
                    engine: str = "liggghts"):
    """The deck's declared variables (soilbag.io.decks.read_deck) with these
    values; DeckError for a name the deck and its includes do not declare, or a
    name given twice (also through `extra` -var switches).  ``engine`` is the
    value the driver gives the variable ``engine`` (the engine's includes)."""
    from .decks import read_deck
    names = [str(n) for n in variables]
    extra = list(extra)
    for k, word in enumerate(extra):
        if word in ("-var", "-v") and k + 1 < len(extra):
            names.append(extra[k + 1])
    seen = set()
    for n in names:
        if n in seen:
            raise DeckError(f"deck {deck.name}: -var {n} given twice: give each variable once (LIGGGHTS keeps the "
                            "first and ignores the second)")
        seen.add(n)
    if "engine" in names:
        raise DeckError(f"deck {deck.name}: -var engine: the driver sets the variable engine ({engine}); "
                        "choose the engine by its driver (--engine) instead")
    if "quit_error" in names:
        raise DeckError(f"deck {deck.name}: -var quit_error: the driver sets it (the engine's command that ends a "
                        "deck with a failing exit status)")
    info = read_deck(deck, {str(k): v for k, v in variables.items()}, cwd, engine=engine)
    unknown = info.unknown(names)
    if unknown:
        listed = ", ".join(sorted(info.declared))
        files = ", ".join(_short(f) for f in info.files)
        missing = (f" (includes not found: {', '.join(info.missing_includes)})" if info.missing_includes else "")
        raise DeckError(f"deck {deck.name}: no variable {', '.join(repr(u) for u in unknown)} in the deck or its "
                        f"includes ({files}){missing}; LIGGGHTS would ignore it without a word. The deck's "
                        f"variables: {listed}")
    return info


def _short(p: Path) -> str:
    try:
        return str(Path(p).resolve().relative_to(ROOT))
    except ValueError:
        return str(p)


def record_name(deck: Path) -> str:
    """The run record's file name: run_<deck>.json (in.soilbag_cyclic -> run_soilbag_cyclic.json)."""
    stem = deck.name[3:] if deck.name.startswith("in.") else deck.stem
    return f"run_{stem}.json"


def _commit() -> str:
    try:
        return subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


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
             record: bool = True, engine: str = "liggghts") -> RunResult:
    """Runs ``deck`` with ``np`` ranks in folder ``cwd`` (created if needed),
    through the driver of ``engine`` (liggghts or lammps).

    ``variables`` become ``-var name value`` switches; each name must be a
    variable the deck or its includes declare (``variable NAME index ...``),
    else :class:`DeckError` before the run.  ``on_line`` receives each screen
    line as it arrives (progress display).  With ``check`` a failed run raises
    :class:`DeckError` carrying the engine's ERROR lines.  With ``record`` the
    run's record goes to ``cwd/run_<deck>.json``: the command, the variables
    given and the values of every declared variable the run used, ranks, wall
    time, exit code, the package's commit.
    """
    cwd = Path(cwd)
    cwd.mkdir(parents=True, exist_ok=True)
    deck = Path(deck).resolve()
    info = check_variables(deck, variables or {}, cwd, extra, engine)
    cmd = command(deck, np, variables, build, extra, engine)
    start = time.monotonic()
    started = time.strftime("%Y-%m-%d %H:%M:%S")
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
    if record:
        rec = {"deck": str(deck), "command": " ".join(str(c) for c in cmd), "np": np, "engine": engine,
               "cwd": str(cwd.resolve()),
               "given": {str(k): str(v) for k, v in (variables or {}).items()}, "variables": info.record(),
               "declared_in": {n: _short(f) for n, f in info.declared.items()},
               "unresolved": info.unresolved, "started": started, "wall_s": result.wall_time, "returncode": code,
               "errors": result.errors()[:5], "commit": _commit(),
               "machine": f"{platform.node()}, {os.cpu_count()} cores"}
        (cwd / record_name(deck)).write_text(json.dumps(rec, indent=1) + "\n")
    if check and code != 0:
        msgs = "\n".join(result.errors()) or result.output[-3000:]
        raise DeckError(f"deck {deck.name} failed (exit {code}) with {np} rank(s) in {engine}:\n{msgs}")
    return result


def main(argv: Sequence[str] | None = None) -> int:
    """``python3 -m soilbag deck DECK [-np N] [--in FOLDER] [name=value ...]``: run a deck
    through the driver under mpirun (in FOLDER, default here), checking every
    variable against the deck's declarations and writing the run record
    run_<deck>.json beside its outputs.  A deck that declares libdir gets the
    package's decks/lib unless libdir is given."""
    from .options import Parser, check_build, existing_file, folder_to_write, positive_int
    p = Parser(prog="python3 -m soilbag deck", description=main.__doc__)
    p.add_argument("deck", type=existing_file)
    p.add_argument("-np", type=positive_int, default=1, help="MPI ranks (1)")
    p.add_argument("--in", dest="folder", type=folder_to_write, default=".",
                   help="folder to run in (created; default: here)")
    p.add_argument("--build", default=None, help="build folder holding liggghts-soilbag (and lmp-soilbag)")
    p.add_argument("--engine", choices=ENGINES, default="liggghts",
                   help="the engine: liggghts (liggghts-soilbag, default) or lammps (lmp-soilbag)")
    p.add_argument("vars", nargs="*", help="deck variables as name=value")
    a = p.parse_intermixed_args(argv)
    bad = [v for v in a.vars if "=" not in v or not v.split("=", 1)[0]]
    if bad:
        p.error(f"variables are name=value, got {' '.join(bad)}")
    check_build(p, a.build, a.engine)
    try:
        variables = variables_from_pairs((v.split("=", 1) for v in a.vars), "variable")
        from .decks import range_errors, read_deck
        if "libdir" not in variables and "libdir" in read_deck(a.deck, {}, ROOT, engine=a.engine).declared:
            variables["libdir"] = str(ROOT / "decks" / "lib")   # the package's includes from any folder
        check_variables(Path(a.deck).resolve(), variables, Path(a.folder), engine=a.engine)
        errors = range_errors(a.deck, variables, a.folder)
        if errors:
            p.error("; ".join(errors))
        res = run_deck(a.deck, Path(a.folder), a.np, variables, build=a.build, check=False, on_line=print,
                       timeout=None, engine=a.engine)
    except DeckError as e:
        p.error(str(e))
    return res.returncode


if __name__ == "__main__":
    from .options import guarded
    sys.exit(guarded(main, prog="python3 -m soilbag deck"))

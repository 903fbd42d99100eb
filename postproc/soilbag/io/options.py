"""Command-line options of every ``python3 -m soilbag`` command, checked before any
work (issue 12): a bad option or file is one line on stderr, ``prog: error: ...``,
exit status 2, no traceback.

* :class:`Parser`: argparse with one-line errors (argparse prints the usage line
  first; the usage is one ``--help`` away).
* argparse ``type=`` checkers: :func:`positive_int`, :func:`nonnegative_int`,
  :func:`positive_float`, :func:`nonnegative_float`, :func:`finite_float`,
  :func:`fraction`, :func:`existing_file`, :func:`existing_folder`,
  :func:`folder_to_write`; :func:`check_build` for the driver.
* :func:`guarded`: runs a command's ``main`` and turns the package's own errors
  (a missing scene, a deck that failed, a file a reader cannot read) into one line.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path
from typing import Callable, Sequence

INT_MAX = 2147483647          # the engine's int: a larger count would wrap in the decks


class Parser(argparse.ArgumentParser):
    """argparse.ArgumentParser whose errors are one line: ``prog: error: message``."""

    def error(self, message: str):              # noqa: D401 (argparse's name)
        self.exit(2, f"{self.prog}: error: {message} (--help lists the options)\n")


def _int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got '{text}'") from None
    if abs(v) > INT_MAX:
        raise argparse.ArgumentTypeError(f"{text} does not fit in 32 bits (at most {INT_MAX})")
    return v


def positive_int(text: str) -> int:
    v = _int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text}")
    return v


def nonnegative_int(text: str) -> int:
    v = _int(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text}")
    return v


def finite_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got '{text}'") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be a finite number, got '{text}'")
    return v


def positive_float(text: str) -> float:
    v = finite_float(text)
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return v


def nonnegative_float(text: str) -> float:
    v = finite_float(text)
    if v < 0:
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text}")
    return v


def fraction(text: str) -> float:
    """A number in (0, 1)."""
    v = finite_float(text)
    if not 0 < v < 1:
        raise argparse.ArgumentTypeError(f"must be a number > 0 and < 1, got {text}")
    return v


def existing_file(text: str) -> Path:
    p = Path(text)
    if p.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a folder, expected a file")
    if not p.is_file():
        raise argparse.ArgumentTypeError(f"{text}: no such file")
    return p


def existing_folder(text: str) -> Path:
    p = Path(text)
    if p.is_file():
        raise argparse.ArgumentTypeError(f"{text} is a file, expected a folder")
    if not p.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: no such folder")
    return p


def folder_to_write(text: str) -> Path:
    """An output folder: an existing folder, or one that can be created (its
    nearest existing parent is a writable folder)."""
    p = Path(text)
    if p.exists() and not p.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a file, expected an output folder")
    q = p.resolve()
    while not q.exists():
        q = q.parent
    if not q.is_dir():
        raise argparse.ArgumentTypeError(f"{text}: {q} is a file, so the output folder cannot be made")
    if not os.access(q, os.W_OK):
        raise argparse.ArgumentTypeError(f"{text}: {q} is not writable")
    return p


def check_build(parser: argparse.ArgumentParser, build: str | os.PathLike | None, engine: str = "liggghts",
                flag: str = "--build") -> None:
    """The driver the command will run exists (``<build>/liggghts-soilbag`` or
    ``$SOILBAG_DRIVER``; for LAMMPS ``<build>/lmp-soilbag`` or
    ``$SOILBAG_LMP_DRIVER``), else the parser's one-line error, before any work."""
    from .runner import DRIVERS, driver_path
    path = driver_path(build, engine)
    if build is not None and not Path(build).is_dir():
        parser.error(f"{flag} {build}: no such folder (the build folder holding {DRIVERS[engine]})")
    if not path.is_file() or not os.access(path, os.X_OK):
        how = "`make build` makes it" if build is None else f"is {flag} the build folder?"
        if engine == "lammps":
            how += "; the LAMMPS driver is built only when CMake finds LAMMPS (apt-get install lammps liblammps-dev libfmt-dev)"
        parser.error(f"the driver {path} does not exist or is not executable ({how})")


def guarded(main: Callable[[Sequence[str] | None], int], argv: Sequence[str] | None = None,
            prog: str | None = None) -> int:
    """main(argv), with the package's errors as one line on stderr and exit 2:
    SceneError, DeckError, ReaderError and files that cannot be read.  Other
    exceptions are bugs: their traceback stays."""
    from .readers import ReaderError
    from .runner import DeckError
    from .scene import SceneError
    prog = prog or Path(sys.argv[0]).name
    try:
        return main(argv)
    except (SceneError, DeckError, ReaderError, FileNotFoundError, IsADirectoryError, NotADirectoryError,
            PermissionError) as e:
        text = str(e).strip()
        first = text.splitlines()[0] if text else type(e).__name__
        more = len(text.splitlines()) - 1
        print(f"{prog}: error: {first}" + (f" (and {more} more line(s):)" if more else ""), file=sys.stderr)
        if more:
            print("\n".join(text.splitlines()[1:]), file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130

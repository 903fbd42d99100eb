"""Shared helpers of the style tests: run a test deck through the driver of an
engine under mpirun and read what it wrote.

Tests that take the ``engine`` fixture run in every engine that was built:
LIGGGHTS always, LAMMPS when CMake found it (``$SOILBAG_LMP_DRIVER``); without
it their LAMMPS cases are skipped, naming why.  The other tests run in LIGGGHTS
(``engine`` defaults to liggghts)."""
from __future__ import annotations

from pathlib import Path

import pytest

from soilbag.io.runner import RunResult, engine_available, run_deck

DECKS = Path(__file__).resolve().parent / "decks"
LIBDIR = Path(__file__).resolve().parents[2] / "decks" / "lib"


def run(deck: str, folder: Path, np: int = 1, check: bool = True, timeout: float = 300,
        engine: str = "liggghts", **variables) -> RunResult:
    """Runs tests/styles/decks/<deck> with ``np`` ranks in ``folder`` through
    the driver of ``engine`` (decks include decks/lib: ``libdir`` is set)."""
    if "variable libdir " in (DECKS / deck).read_text():
        variables.setdefault("libdir", LIBDIR)
    return run_deck(DECKS / deck, folder, np=np, variables=variables, check=check, timeout=timeout, engine=engine)


def error_message(result: RunResult) -> str:
    """The first ERROR line of a failed run, without the source location."""
    assert result.returncode != 0, "the run was expected to fail but exited 0"
    errors = result.errors()
    assert errors, f"the run failed without an ERROR line:\n{result.output[-2000:]}"
    return errors[0]


@pytest.fixture(params=[1, 2], ids=["np1", "np2"])
def ranks(request) -> int:
    return request.param


@pytest.fixture(params=["liggghts", "lammps"])
def engine(request) -> str:
    """Each engine whose driver was built (LAMMPS is optional: skipped if absent)."""
    if not engine_available(request.param):
        pytest.skip(f"{request.param} driver not built (CMake found no LAMMPS: apt-get install lammps "
                    "liblammps-dev libfmt-dev)")
    return request.param

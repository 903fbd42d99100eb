"""Shared helpers of the style tests: run a test deck through the driver under
mpirun and read what it wrote."""
from __future__ import annotations

from pathlib import Path

import pytest

from soilbag.io.runner import RunResult, run_deck

DECKS = Path(__file__).resolve().parent / "decks"


def run(deck: str, folder: Path, np: int = 1, check: bool = True, timeout: float = 300,
        **variables) -> RunResult:
    """Runs tests/styles/decks/<deck> with ``np`` ranks in ``folder``."""
    return run_deck(DECKS / deck, folder, np=np, variables=variables, check=check, timeout=timeout)


def error_message(result: RunResult) -> str:
    """The first ERROR line of a failed run, without the source location."""
    assert result.returncode != 0, "the run was expected to fail but exited 0"
    errors = result.errors()
    assert errors, f"the run failed without an ERROR line:\n{result.output[-2000:]}"
    return errors[0]


@pytest.fixture(params=[1, 2], ids=["np1", "np2"])
def ranks(request) -> int:
    return request.param

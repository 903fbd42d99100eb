"""The reduced soilbag of the deck tests (B 0.2 m, H 0.06 m, 100 soil disks, seed 3)
and its fast preparation, shared by the cyclic and the failure deck tests."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from soilbag.io.runner import ROOT, run_deck
from soilbag.studies.engines import REDUCED_PREP, generator_args

GEN = generator_args(3)          # the reduced bag of seed 3 (the engines study runs it over seeds)
PREP = dict(REDUCED_PREP)


def prepare(folder: Path, ranks: int, engine: str = "liggghts") -> None:
    """Generates the reduced bag in `folder` and prepares it (decks/sample_prep) in `engine`."""
    folder.mkdir(parents=True, exist_ok=True)
    subprocess.run([sys.executable, "-m", "soilbag", "generate", "--out", str(folder / "bag.data"), *GEN],
                   check=True, capture_output=True)
    run_deck(ROOT / "decks/sample_prep/in.sample_prep", folder, np=ranks, timeout=600, engine=engine,
             variables={"libdir": ROOT / "decks/lib", "out": folder, **PREP})

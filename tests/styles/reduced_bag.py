"""The reduced soilbag of the deck tests (B 0.2 m, H 0.06 m, 100 soil disks, seed 3)
and its fast preparation, shared by the cyclic and the failure deck tests."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from soilbag.io.runner import ROOT, run_deck

GEN = ["--B", "0.2", "--H", "0.06", "--count", "100", "--seed", "3"]
PREP = {"stages_rigid": 3, "stages": 3, "stage_steps": 2000, "tol": 1e-4, "relax_max": 150}


def prepare(folder: Path, ranks: int, engine: str = "liggghts") -> None:
    """Generates the reduced bag in `folder` and prepares it (decks/sample_prep) in `engine`."""
    folder.mkdir(parents=True, exist_ok=True)
    subprocess.run([sys.executable, "-m", "soilbag", "generate", "--out", str(folder / "bag.data"), *GEN],
                   check=True, capture_output=True)
    run_deck(ROOT / "decks/sample_prep/in.sample_prep", folder, np=ranks, timeout=600, engine=engine,
             variables={"libdir": ROOT / "decks/lib", "out": folder, **PREP})

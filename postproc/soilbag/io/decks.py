"""What the decks declare: the ``variable NAME index VALUE`` lines of a deck and
its include files (decks/lib is the one source of truth of the paper's contact
and plate parameters)."""
from __future__ import annotations

import re
from pathlib import Path

from .runner import ROOT

DECKS = ROOT / "decks"


def deck_variables(*files: Path) -> dict[str, float]:
    """`variable NAME index VALUE` lines with a numeric VALUE of deck include files."""
    out = {}
    for f in files:
        for line in Path(f).read_text().splitlines():
            m = re.match(r"\s*variable\s+(\w+)\s+index\s+(\S+)", line)
            if m:
                try:
                    out[m.group(1)] = float(m.group(2))
                except ValueError:
                    pass
    return out


def materials() -> dict[str, float]:
    return deck_variables(DECKS / "lib" / "materials_paper.in", DECKS / "lib" / "plates_paper.in")

"""The package's calibrated constants (``postproc/soilbag/data``): phi_s and c_s
of the paper's soil from the biaxial study (``soil_strength.json``, ``make
biaxial``) and the accuracy study's errors (``accuracy.json``, ``make study``)."""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

DATA = Path(__file__).resolve().parents[1] / "data"
PACKAGE_STRENGTH = DATA / "soil_strength.json"
STRENGTH_FILE = PACKAGE_STRENGTH
ACCURACY_FILE = DATA / "accuracy.json"
ENSEMBLE_FILE = DATA / "ensemble.json"          # make ensemble (soilbag.studies.ensemble --publish)
QUASISTATIC_FILE = DATA / "quasistatic.json"    # make study, its quasi-static part (soilbag.studies.quasistatic)


@dataclass
class SoilStrength:
    phi_deg: float
    c: float                 # Pa
    phi_se_deg: float
    c_se: float
    source: Path

    @property
    def phi(self) -> float:
        """phi_s in radians (what soilbag.model.formulas takes)."""
        return math.radians(self.phi_deg)


def load_strength(path: str | os.PathLike | None = None) -> SoilStrength:
    """phi_s and c_s of the paper's soil from ``data/soil_strength.json`` (written by ``make biaxial``)."""
    path = Path(path) if path is not None else PACKAGE_STRENGTH
    d = json.loads(path.read_text())
    return SoilStrength(d["phi_deg"], d["c_Pa"], d["phi_se_deg"], d["c_se_Pa"], path)


def provenance_text(strength: dict) -> str:
    """One line saying where a soil_strength.json came from (for reports)."""
    p = strength.get("provenance")
    if not isinstance(p, dict):
        return str(p or "biaxial tests")
    stresses = ", ".join(f"{s / 1e3:g}" for s in strength.get("confining_stresses_Pa", []))
    return (f"Mohr-Coulomb fit of biaxial tests at sigma3 = {stresses} kPa on {p.get('disks')} disks, seed "
            f"{p.get('seed')}; +- {strength.get('phi_se_deg', float('nan')):.2f} deg, "
            f"+- {strength.get('c_se_Pa', float('nan')):.0f} Pa; `{p.get('command')}`, {p.get('date')}")


def soil_strength() -> dict | None:
    """The contents of data/soil_strength.json, or None when there is none."""
    if STRENGTH_FILE.exists():
        return json.loads(STRENGTH_FILE.read_text())
    return None

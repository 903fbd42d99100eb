"""Helpers of the fix stress/region tests: write the output fragment a deck
includes (a fix print of chosen columns of the fix's global array, full
precision) and read it back per region and column."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from soilbag.io.readers import read_table

# The documented column order of fix stress/region (docs/fix_stress_region.md).
COLUMNS_2D = ["sxx", "syy", "sxy", "wxy", "s1", "s3", "theta", "p", "q", "contacts", "bonds", "particles",
              "Z", "solid", "fxx", "fyy", "fxy", "fa", "ftheta", "V"]
COLUMNS_3D = ["sxx", "syy", "szz", "sxy", "sxz", "syz", "wxy", "wxz", "wyz", "s1", "s2", "s3",
              "n1x", "n1y", "n1z", "n3x", "n3y", "n3z", "p", "q", "contacts", "bonds", "particles", "Z", "solid",
              "fxx", "fyy", "fzz", "fxy", "fxz", "fyz", "V"]


def write_spec(folder: Path, regions: list[str], fix: str = "s", every: str = "${every}",
               file: str = "stress.txt", dim: int = 2, columns: list[str] | None = None,
               name: str = "spec.in") -> Path:
    """A deck fragment printing f_<fix>[i][j] for every region i and column j
    (all columns by default) every `every` steps into `file`."""
    names = COLUMNS_2D if dim == 2 else COLUMNS_3D
    columns = columns or names
    lines, values, title = [], ["$(step)"], ["step"]
    for i, region in enumerate(regions, start=1):
        for c in columns:
            j = names.index(c) + 1
            var = f"{fix}_{i}_{j}"
            lines.append(f"variable {var} equal f_{fix}[{i}][{j}]")
            values.append("${" + var + "}")
            title.append(f"{region}_{c}")
    lines.append(f'fix {fix}_out all print {every} "{" ".join(values)}" file {file} screen no '
                 f'title "# {" ".join(title)}"')
    path = Path(folder) / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return path


def read_spec(path: Path) -> dict[str, np.ndarray]:
    """The table written by write_spec's fragment: keys 'step' and '<region>_<column>'."""
    return read_table(path)

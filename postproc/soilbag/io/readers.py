"""Readers for what LIGGGHTS runs write: log thermo blocks, dump custom files,
``fix ave/time`` and ``fix print`` tables.  Each returns plain numpy arrays keyed
by column name (style of LAMMPS' python/lammps/formats.py and lammps-logfile).
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

PathOrText = str | os.PathLike


def _text(source: PathOrText) -> str:
    if isinstance(source, os.PathLike) or (isinstance(source, str) and "\n" not in source
                                           and Path(source).exists()):
        return Path(source).read_text(errors="replace")
    return str(source)


def _is_number(token: str) -> bool:
    try:
        float(token)
        return True
    except ValueError:
        return False


def read_thermo(source: PathOrText) -> list[dict[str, np.ndarray]]:
    """Thermo blocks of a LIGGGHTS log (or screen text), one dict per ``run``.

    A block starts at the header line whose first word is ``Step`` and ends at
    ``Loop time``; lines inside that are not all-numeric (warnings) are skipped.
    """
    blocks: list[dict[str, np.ndarray]] = []
    header: list[str] | None = None
    rows: list[list[float]] = []

    def close() -> None:
        if header is not None:
            data = np.array(rows, dtype=float).reshape(-1, len(header))
            blocks.append({name: data[:, j] for j, name in enumerate(header)})

    for line in _text(source).splitlines():
        words = line.split()
        if not words:
            continue
        if words[0] == "Step" and not _is_number(words[-1]):
            close()
            header, rows = words, []
        elif header is not None and words[0] == "Loop":
            close()
            header = None
        elif header is not None and len(words) == len(header) and all(map(_is_number, words)):
            rows.append([float(w) for w in words])
    close()
    return blocks


def thermo_table(source: PathOrText) -> dict[str, np.ndarray]:
    """All thermo blocks of a log joined (the first row of a later run repeats
    the last row of the run before it; it is dropped)."""
    blocks = read_thermo(source)
    if not blocks:
        raise ValueError("no thermo output found")
    out = {k: v.copy() for k, v in blocks[0].items()}
    for b in blocks[1:]:
        if list(b) != list(out):
            raise ValueError("thermo columns change between runs; read the blocks separately")
        skip = 1 if len(b["Step"]) and len(out["Step"]) and b["Step"][0] == out["Step"][-1] else 0
        for k in out:
            out[k] = np.concatenate([out[k], b[k][skip:]])
    return out


@dataclass
class Frame:
    """One snapshot of a ``dump custom`` file."""
    step: int
    box: np.ndarray            # 3 x 2 (lo, hi)
    columns: dict[str, np.ndarray]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def sorted_by(self, name: str = "id") -> "Frame":
        order = np.argsort(self.columns[name], kind="stable")
        return Frame(self.step, self.box, {k: v[order] for k, v in self.columns.items()})


def read_dump(source: PathOrText) -> list[Frame]:
    """Frames of a LIGGGHTS/LAMMPS ``dump custom`` text file."""
    lines = _text(source).splitlines()
    frames: list[Frame] = []
    i = 0
    while i < len(lines):
        if not lines[i].startswith("ITEM: TIMESTEP"):
            i += 1
            continue
        step = int(lines[i + 1])
        n = int(lines[i + 3])
        box = np.array([[float(t) for t in lines[i + 5 + k].split()[:2]] for k in range(3)])
        names = lines[i + 8].split()[2:]
        data = np.array([[float(t) for t in l.split()] for l in lines[i + 9:i + 9 + n]], dtype=float)
        data = data.reshape(n, len(names))
        frames.append(Frame(step, box, {name: data[:, j] for j, name in enumerate(names)}))
        i += 9 + n
    return frames


def read_table(source: PathOrText) -> dict[str, np.ndarray]:
    """A whitespace table with a ``#`` header naming the columns: the files that
    ``fix ave/time`` (``# TimeStep c_a c_b``) and our decks' ``fix print`` write.

    The last comment line before the data names the columns; ``name[unit]``
    labels keep their unit in the key.
    """
    names: list[str] | None = None
    rows: list[list[float]] = []
    for line in _text(source).splitlines():
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            if not rows:
                names = s.lstrip("#").split()
            continue
        words = s.split()
        if all(map(_is_number, words)):
            rows.append([float(w) for w in words])
    if names is None:
        raise ValueError("table has no '# name ...' header line")
    if rows and len(rows[0]) != len(names):
        raise ValueError(f"header names {len(names)} columns, data has {len(rows[0])}")
    data = np.array(rows, dtype=float).reshape(-1, len(names))
    return {name: data[:, j] for j, name in enumerate(names)}


_UNIT = re.compile(r"^(?P<name>[^\[]+)\[(?P<unit>[^\]]*)\]$")


def split_unit(label: str) -> tuple[str, str]:
    """``'sigma_yy[Pa]'`` -> ``('sigma_yy', 'Pa')``; no unit -> ``(label, '')``."""
    m = _UNIT.match(label)
    return (m["name"], m["unit"]) if m else (label, "")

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


class ReaderError(ValueError):
    """A file (or text) that is not what the reader expects; the message names the
    path and what was expected."""


def _text(source: PathOrText, expected: str) -> tuple[str, str]:
    """(text, what to call it in a message).  A path (os.PathLike, or a str without
    a line break) must be a readable file: a missing path is an error naming it,
    never text to parse (which would give an empty result)."""
    if isinstance(source, os.PathLike) or (isinstance(source, str) and "\n" not in source):
        p = Path(source)
        if p.is_dir():
            raise ReaderError(f"{p}: is a folder, expected {expected}")
        if not p.is_file():
            raise ReaderError(f"{p}: no such file (expected {expected})")
        return p.read_text(errors="replace"), str(p)
    return str(source), "the text given"


def _is_number(token: str) -> bool:
    try:
        float(token)
        return True
    except ValueError:
        return False


THERMO = "a LIGGGHTS log or screen output with thermo output"
DUMP = "a LIGGGHTS 'dump custom' or 'dump local' text file"
TABLE = "a table with a '# name ...' header line (fix print, fix ave/time)"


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

    text, name = _text(source, THERMO)
    for line in text.splitlines():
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
    if not blocks:
        raise ReaderError(f"{name}: no thermo block (a 'Step ...' header line), expected {THERMO}")
    return blocks


def thermo_table(source: PathOrText) -> dict[str, np.ndarray]:
    """All thermo blocks of a log joined (the first row of a later run repeats
    the last row of the run before it; it is dropped)."""
    blocks = read_thermo(source)
    if not blocks:
        raise ReaderError("no thermo output found")
    out = {k: v.copy() for k, v in blocks[0].items()}
    for b in blocks[1:]:
        if list(b) != list(out):
            raise ReaderError("thermo columns change between runs; read the blocks separately")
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
    text, name = _text(source, DUMP)
    lines = text.splitlines()
    frames: list[Frame] = []
    i = 0
    while i < len(lines):
        if not lines[i].startswith("ITEM: TIMESTEP"):
            i += 1
            continue
        try:
            step = int(lines[i + 1])
            n = int(lines[i + 3])
            box = np.array([[float(t) for t in lines[i + 5 + k].split()[:2]] for k in range(3)])
            names = lines[i + 8].split()[2:]
            body = lines[i + 9:i + 9 + n]
            if len(body) < n:
                raise ValueError(f"{n} rows announced, {len(body)} present (a truncated file?)")
            data = np.array([[float(t) for t in l.split()] for l in body], dtype=float)
            data = data.reshape(n, len(names))
        except (ValueError, IndexError) as e:
            raise ReaderError(f"{name}: frame {len(frames) + 1} (line {i + 1}) is not readable ({e}); "
                              f"expected {DUMP}") from None
        frames.append(Frame(step, box, {c: data[:, j] for j, c in enumerate(names)}))
        i += 9 + n
    if not frames:
        raise ReaderError(f"{name}: no 'ITEM: TIMESTEP' line, expected {DUMP}")
    return frames


def read_table(source: PathOrText, one_row_per_step: bool = False) -> dict[str, np.ndarray]:
    """A whitespace table with a ``#`` header naming the columns: the files that
    ``fix ave/time`` (``# TimeStep c_a c_b``) and our decks' ``fix print`` write.

    The last comment line before the data names the columns; ``name[unit]``
    labels keep their unit in the key.

    ``one_row_per_step`` (the decks' state tables, one row per output step; not the event and
    per-bag tables, which hold several rows of a step): keep one row per value of the step
    column (``step[-]`` or ``step``), the first.  LAMMPS' fix print also prints at the
    set-up of every run whose first step is a multiple of its interval, so at a boundary
    between two runs it writes the step twice (the end of one run, then the start of the
    next after the commands between them); LIGGGHTS 3.8 writes the first only
    (docs/lammps.md).  A table with a time column ``t[s]`` also loses a first row at t = 0
    when the time then runs on: LAMMPS' set-up row at the start, before any step (some
    fixes' outputs are not computed yet there), which LIGGGHTS does not print.
    """
    names: list[str] | None = None
    rows: list[list[float]] = []
    text, name = _text(source, TABLE)
    for k, line in enumerate(text.splitlines()):
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            if not rows:
                names = s.lstrip("#").split()
            continue
        words = s.split()
        if all(map(_is_number, words)):
            if names is not None and len(words) != len(names):
                raise ReaderError(f"{name}: line {k + 1} has {len(words)} columns, the header names "
                                  f"{len(names)}; expected {TABLE}")
            rows.append([float(w) for w in words])
    if names is None:
        raise ReaderError(f"{name}: no '# name ...' header line, expected {TABLE}")
    data = np.array(rows, dtype=float).reshape(-1, len(names))
    if one_row_per_step:
        step = next((j for j, n in enumerate(names) if n in ("step[-]", "step")), None)
        if step is not None and len(data) > 1:
            data = data[np.r_[True, data[1:, step] != data[:-1, step]]]
        t = next((j for j, n in enumerate(names) if n == "t[s]"), None)
        if t is not None and len(data) > 1 and data[0, t] == 0.0 < data[1, t]:
            data = data[1:]     # LAMMPS' set-up row at the table's start (t = 0): LIGGGHTS prints none
    return {name: data[:, j] for j, name in enumerate(names)}


_UNIT = re.compile(r"^(?P<name>[^\[]+)\[(?P<unit>[^\]]*)\]$")


def split_unit(label: str) -> tuple[str, str]:
    """``'sigma_yy[Pa]'`` -> ``('sigma_yy', 'Pa')``; no unit -> ``(label, '')``."""
    m = _UNIT.match(label)
    return (m["name"], m["unit"]) if m else (label, "")

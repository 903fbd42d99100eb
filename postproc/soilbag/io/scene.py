"""The scene description: every geometric quantity of a generated sample, written
once by the generator and read everywhere else (docs/your_own_bag.md).

``python3 -m soilbag generate --out FOLDER/bag.data`` writes, beside the data file:

* ``scene.json``: the machine-readable description (the bags' B, H, r0, l0,
  perimeter and area, bag particle size and count, bond count, the stack layout;
  the soil's count, size range, target porosity; the seed; the materials include;
  the files of the sample);
* ``scene.in``: the same values as LIGGGHTS variables (``scene_*``) for the decks,
  which include it as ``${scenedir}/scene.in``.  It also defines the geometry
  variables the decks use (``B H d_bag yc nbags``) and stops the deck with a
  message naming both values when a ``-var`` on the command line contradicts
  the scene.

Post-processing reads the geometry only from here (:func:`load`): a run folder
without a scene description is an error that says how to make one, never the
paper's bag.  Every length in metres, per metre of thickness (2D).
"""
from __future__ import annotations

import json
import math
import os
import shlex
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

from ..model.geometry import Stadium

FORMAT = "soilbag scene 1"
SCENE_FILE = "scene.json"
DECK_INCLUDE = "scene.in"
# the geometry variables of the decks, defined (and checked) by scene.in: name, scene key, what, unit
DECK_GEOMETRY = (("B", "the bag width B", "m"),
                 ("H", "the bag height H", "m"),
                 ("d_bag", "the bag particle diameter d_bag", "m"),
                 ("yc", "the centre height of the lowest bag yc", "m"),
                 ("nbags", "the number of stacked bags nbags", ""))


class SceneError(RuntimeError):
    """A run folder without a usable scene description."""


def how_to_make(folder: Path) -> str:
    return (f"make the sample with `python3 -m soilbag generate --out {folder}/bag.data [--B ... --H ...]` (it writes "
            f"{SCENE_FILE} and {DECK_INCLUDE} beside the data file) and run the decks with `-var scenedir` set to "
            "that folder, or let `python3 -m soilbag run` do all of it")


@dataclass
class Scene:
    """One generated sample: `nbags` equal bags stacked vertically (centres
    `pitch` apart from `yc`), each a closed chain of `n_bag` particles of
    diameter `d_bag` on the stadium B x H around `soil_count` soil disks."""
    B: float
    H: float
    d_bag: float
    n_bag: int                       # bag particles per bag (= bonds per bag: a closed chain)
    nbags: int
    pitch: float                     # vertical distance between the centres of stacked bags
    xc: float
    yc: float                        # centre of the lowest bag
    chains: list[tuple[int, int]]    # 1-based atom ID range of each bag
    soil_count: int                  # soil disks per bag
    d_min: float                     # soil diameters drawn in [d_min, d_max], then scaled to the porosity
    d_max: float
    porosity: float                  # target 2D porosity of the soil in the bag's inner area
    start_scale: float               # soil placed at this fraction of its final diameter
    soil_d_final: tuple[float, float]  # smallest and largest final soil diameter
    seed: int
    materials: str                   # the contact and bond parameters' include (path)
    data: str                        # files of the sample, names relative to the scene's folder
    growth: str
    box: list[list[float]]           # xlo xhi, ylo yhi, zlo zhi
    atoms: int
    written_by: dict = field(default_factory=dict)
    # an assembly of prepared bags (python3 -m soilbag assemble, soilbag.io.assembly): its layout
    # (each bag's centre, source, symmetry, chain and soil IDs), else None (the generator's stack)
    layout: dict | None = None
    # the file of every bond's reference length (relative to the scene's folder; fix bag/chain
    # keyword 'lengths'), else None (the bonds' lengths when the fix is defined)
    chain_lengths: str | None = None
    source: Path | None = None       # where it was read from

    OPTIONAL = ("written_by", "layout", "chain_lengths")

    # --- geometry (paper Eqs. 8-9) ---------------------------------------------------------
    @property
    def n_bonds(self) -> int:
        """Bonds per bag (closed chains: one per particle)."""
        return self.n_bag

    @property
    def r0(self) -> float:
        return 0.5 * self.H

    @property
    def l0(self) -> float:
        return self.B - self.H

    @property
    def perimeter(self) -> float:
        """L0 = 2 pi r0 + 2 l0 (Eq. 8)."""
        return self.stadium().perimeter

    @property
    def area(self) -> float:
        """S0 = pi r0^2 + 2 r0 l0 (Eq. 9)."""
        return self.stadium().area

    def stadium(self, k: int = 0) -> Stadium:
        """The centreline of bag k (0: the lowest; an assembly's bags in its layout's order) as
        generated (an assembly's bags are prepared copies: their actual outline is the chain's)."""
        if self.layout:
            b = self.layout["bags"][k]
            return Stadium(self.B, self.H, b["xc[m]"], b["yc[m]"])
        return Stadium(self.B, self.H, self.xc, self.yc + k * self.pitch)

    @property
    def prepared(self) -> bool:
        """An assembly of prepared bags (not to be grown by decks/sample_prep)."""
        return bool(self.layout)

    def inner(self, k: int = 0) -> Stadium:
        """The bag's inner boundary: the centreline offset inward by d_bag/2."""
        return self.stadium(k).inset(0.5 * self.d_bag)

    @property
    def is_paper_bag(self) -> bool:
        return (self.nbags == 1 and math.isclose(self.B, 0.40) and math.isclose(self.H, 0.10)
                and math.isclose(self.d_bag, 0.005) and self.n_bag == 180)

    def describe(self) -> str:
        if self.layout:
            L = self.layout
            stack = (f"an assembly of {self.nbags} prepared bags ({L['courses']} course(s) of {L['per_course']}, "
                     f"{L['bond']} bond, batter {L['batter[deg]']:g} deg, gap {L['gap[m]']:g} m, "
                     f"{len(L['sources'])} source(s))")
        else:
            stack = f"a stack of {self.nbags} bags" if self.nbags > 1 else "one bag"
        return (f"{stack}, B = {self.B:g} m, H = {self.H:g} m (r0 = {self.r0:g} m, l0 = {self.l0:g} m), "
                f"{self.n_bag} bag particles of {1e3 * self.d_bag:g} mm and {self.n_bonds} bonds per bag, "
                f"{self.soil_count} soil disks per bag, seed {self.seed}")

    # --- files -----------------------------------------------------------------------------
    def to_json(self) -> dict:
        d = asdict(self)
        d.pop("source")
        for k in ("layout", "chain_lengths"):
            if d[k] is None:
                d.pop(k)
        d["chains"] = [list(c) for c in self.chains]
        d["soil_d_final"] = list(self.soil_d_final)
        out = {"format": FORMAT,
               "units": "SI: lengths [m], per metre of thickness (2D); counts [-]",
               **d,
               "derived": {"r0[m]": self.r0, "l0[m]": self.l0, "perimeter_L0[m]": self.perimeter,
                           "area_S0[m^2]": self.area, "n_bonds_per_bag[-]": self.n_bonds,
                           "inner_area[m^2]": self.inner().area,
                           "spacing_L0_over_n[m]": self.perimeter / self.n_bag}}
        return out

    @classmethod
    def from_json(cls, d: dict, source: Path | None = None) -> "Scene":
        if d.get("format") != FORMAT:
            raise SceneError(f"{source}: not a soilbag scene description (format {d.get('format')!r}, "
                             f"expected {FORMAT!r})")
        names = {f for f in cls.__dataclass_fields__ if f != "source"}
        missing = sorted(n for n in names if n not in d and n not in cls.OPTIONAL)
        if missing:
            raise SceneError(f"{source}: scene description without {', '.join(missing)}")
        kw = {n: d[n] for n in names if n in d}
        kw["chains"] = [tuple(c) for c in kw["chains"]]
        kw["soil_d_final"] = tuple(kw["soil_d_final"])
        return cls(**kw, source=source)

    def deck_include(self) -> str:
        """scene.in: the scene's values as LIGGGHTS variables, the decks' geometry
        variables and the contradiction checks."""
        spec = " ".join(f"chain ids {a} {b} closed" for a, b in self.chains)
        cmd = self.written_by.get("command", "python3 -m soilbag generate")
        v = [("B", self.B, "bag width: the stadium through the bag particle centres [m]"),
             ("H", self.H, "bag height, centreline [m]"),
             ("r0", self.r0, "radius of the semicircles, H/2 [m]"),
             ("l0", self.l0, "straight sides, B - H [m]"),
             ("L0", self.perimeter, "perimeter 2 pi r0 + 2 l0 (Eq. 8) [m]"),
             ("S0", self.area, "enclosed area pi r0^2 + 2 r0 l0 (Eq. 9) [m^2]"),
             ("d_bag", self.d_bag, "bag particle diameter [m]"),
             ("n_bag", self.n_bag, "bag particles per bag [-]"),
             ("n_bonds", self.n_bonds, "bonds per bag (closed chain) [-]"),
             ("nbags", self.nbags, "bags in the stack [-]"),
             ("pitch", self.pitch, "vertical distance of stacked bag centres [m]"),
             ("yc", self.yc, "centre height of the lowest bag [m]"),
             ("n_soil", self.soil_count, "soil disks per bag [-]"),
             ("d_min", self.d_min, "smallest soil diameter drawn, before scaling [m]"),
             ("d_max", self.d_max, "largest soil diameter drawn, before scaling [m]"),
             ("porosity", self.porosity, "target 2D porosity of the soil in the inner area [-]"),
             ("seed", self.seed, "seed of the generator [-]"),
             ("atoms", self.atoms, "atoms in the data file [-]")]
        lines = [f"# The scene of {self.data}: the values of {SCENE_FILE} beside this file as LIGGGHTS variables.",
                 f"# Written by `{cmd}`; do not edit (generate the bag again).",
                 f"# The decks include it as ${{scenedir}}/{DECK_INCLUDE}: it defines scene_* (the scene's values),",
                 "# scene_chains (fix bag/chain's chain specification), scene_materials (the contact and bond",
                 "# parameters), scene_data, scene_growth (the sample's files), and the geometry variables the",
                 "# decks use, " + " ".join(n for n, *_ in DECK_GEOMETRY) + ", each stopping the deck when a -var",
                 "# on the command line gives it another value."]
        for name, value, what in v:
            lines.append(f"variable scene_{name} string {_num(value)}   # {what}")
        # (index style: a deck may define it as 0 before, for scene.in files written before it existed)
        lines.append(f"variable scene_prepared index {int(self.prepared)}   # 1: an assembly of prepared bags "
                     "(python3 -m soilbag assemble) [-]")
        if self.chain_lengths:
            lines.append(f"variable scene_lengths string ${{scenedir}}/{self.chain_lengths}   # every bond's "
                         "reference length (fix bag/chain keyword lengths)")
        if self.layout:
            xmin, xmax, ymin, ymax = self.layout["extent[m]"]
            lines += [f"variable scene_xmin string {_num(xmin)}   # the assembly's extent (particle edges) [m]",
                      f"variable scene_xmax string {_num(xmax)}",
                      f"variable scene_ymin string {_num(ymin)}",
                      f"variable scene_ymax string {_num(ymax)}",
                      f"variable scene_courses string {self.layout['courses']}   # courses of the layout [-]",
                      f"variable scene_per_course string {self.layout['per_course']}   # bags per course [-]"]
        lines += [f'variable scene_chains string "{spec}"',
                  f"variable scene_materials string {self.materials}",
                  f"variable scene_data string ${{scenedir}}/{self.data}",
                  f"variable scene_growth string ${{scenedir}}/{self.growth}",
                  "# the decks' geometry: from the scene; a contradicting -var stops the deck"]
        for name, what, unit in DECK_GEOMETRY:
            u = f" {unit}" if unit else ""
            lines += [f"variable {name} index ${{scene_{name}}}",
                      f'if "${{{name}}} != ${{scene_{name}}}" then &',
                      f"  \"print 'ERROR: scene ${{scenedir}}/{SCENE_FILE}: {what} is ${{scene_{name}}}{u}, but the "
                      f"command line gives -var {name} ${{{name}}}; the geometry comes from the scene (generate "
                      f"another sample to change it)'\" \"${{quit_error}}\""]
        return "\n".join(lines) + "\n"

    def write(self, folder: Path) -> tuple[Path, Path]:
        folder = Path(folder)
        js = folder / SCENE_FILE
        js.write_text(json.dumps(self.to_json(), indent=1) + "\n")
        inc = folder / DECK_INCLUDE
        inc.write_text(self.deck_include())
        return js, inc


def _num(v) -> str:
    """Shortest text that reads back as the same number."""
    if isinstance(v, int):
        return str(v)
    return repr(float(v))


def provenance(argv: list[str] | None, command: str = "python3 -m soilbag generate") -> dict:
    """Who wrote a scene: the command line, the date, the package's commit."""
    args = sys.argv[1:] if argv is None else list(argv)
    commit = ""
    try:
        root = Path(__file__).resolve().parents[3]
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return {"command": command + " " + " ".join(shlex.quote(a) for a in args),
            "date": time.strftime("%Y-%m-%d %H:%M:%S"), "commit": commit}


def find(folder: str | os.PathLike) -> Path | None:
    """The scene description of a run folder: its scene.json, else None."""
    p = Path(folder) / SCENE_FILE
    return p if p.exists() else None


def load(folder_or_file: str | os.PathLike) -> Scene:
    """The scene of a run folder (its scene.json) or of a scene.json file;
    SceneError, saying how to make one, when there is none."""
    p = Path(folder_or_file)
    path = p if p.is_file() else find(p)
    if path is None:
        raise SceneError(f"{p}: no scene description ({SCENE_FILE}) in this folder, and post-processing never "
                         f"assumes the paper's bag: {how_to_make(p)}")
    try:
        d = json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise SceneError(f"{path}: not readable as JSON ({e})") from None
    return Scene.from_json(d, path)

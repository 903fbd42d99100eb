"""Structures of many soilbags (issue 15): prepared bags placed in a layout.

    python3 -m soilbag assemble --from runs/prep_a runs/prep_b --courses 4 --per-course 5 \\
        --bond running --gap 0.002 --out runs/wall/structure.data

Method: **a few prepared bags placed many times.**  Each source is a folder of
one bag prepared by decks/sample_prep (``python3 -m soilbag run`` leaves one per
seed, ``prep_seed<S>``; or the generator and the deck by hand).  Every bag of the
structure is a copy of one source, chosen at random, turned by one of the four
symmetries of the stadium (as prepared; mirrored left-right; mirrored top-bottom;
turned by 180 degrees), and placed in the layout.  The preparation costs that of
the sources (about a minute of one core per bag of the paper's size), not of
every bag, and every placed bag *is* a prepared bag: its soil keeps the
porosity, the coordination and the fabric anisotropy (F_xx - F_yy)/mean, which
the four symmetries leave unchanged (they flip only the sign of F_xy).  The
alternatives were rejected: growing all bags at once needs the preparation's
two plates at every bag's top and bottom (decks/sample_prep: without them the
flexible bag rounds off and the soil unjams), which a wall in running bond does
not have; preparing every bag costs N preparations.

What a copy keeps and loses: positions and sizes exactly; the bonds' reference
lengths exactly (the source's, from its generated data file, written to
``<stem>.r0`` and given to fix bag/chain with its keyword ``lengths``), so the bag carries its prepared tension from the first step; the
velocities (zero: the sources are at rest, force ratio < tol), and the bonds'
shear force and moment (zero: the bonds start straight in shear; a prepared
bag's are small, and the structure deck's first relaxation finds them again).

Layout (``--courses C --per-course M``): courses of M bags side by side, C
courses stacked; ``--bond stack`` (bags above one another; M = 1 is a column)
or ``running`` (every second course has M - 1 bags, each over a joint of the
course below, as a wall is laid: its ends step in by half a bag);
``--batter DEG`` sets every course back by its height times tan(DEG) in +x (a
wall leaning into a backfill at +x).  Bags are ``--gap`` apart (between the
extents of neighbouring bags, along x in a course and along y between courses);
the lowest course stands on y = 0 (a floor there touches it), the lowest
course is centred on x = 0.  Atom IDs: every bag's particles, bag by bag (the
chains), then every bag's soil, bag by bag; types 1 (bag) and 2 (soil) as the
generator's.

Beside the data file: the scene description (scene.json, scene.in; soilbag.io.scene)
with the layout (each bag's centre, source, symmetry, chain and soil IDs) and
the per-bag reference lengths, and ``<stem>.growth`` (the soil's diameters,
final: an assembly is not grown again; decks/sample_prep refuses it).
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .generator import RHO_BAG, RHO_SOIL, Particles, write_data, write_growth
from .readers import ReaderError, read_dump
from .scene import Scene, SceneError, load as load_scene, provenance

SYMMETRIES = ("as prepared", "mirrored left-right", "mirrored top-bottom", "turned 180 degrees")
_FLIP = {0: (1.0, 1.0), 1: (-1.0, 1.0), 2: (1.0, -1.0), 3: (-1.0, -1.0)}


@dataclass
class Source:
    """One prepared bag: generated and prepared positions, sizes, the chain's
    reference lengths, in the source's ID order."""
    folder: Path
    scene: Scene
    bag_gen: np.ndarray       # (n, 2) generated centres (the reference lengths' positions)
    bag_xy: np.ndarray        # (n, 2) prepared centres, chain order
    bag_r: np.ndarray         # (n,) radii
    soil_xy: np.ndarray       # (m, 2)
    soil_r: np.ndarray
    centre: np.ndarray        # centre of the prepared extent
    extent: tuple[float, float]   # width, height of the prepared extent (particles' edges) [m]
    outside: int              # soil outside the bag at the end of the preparation (prep_state.txt)
    force_ratio: float

    @property
    def r0(self) -> np.ndarray:
        """Reference length of each bond k (atom k to k+1, closed), as the
        preparation's fix bag/chain took them: the generated centre distances."""
        return np.hypot(*(np.roll(self.bag_gen, -1, axis=0) - self.bag_gen).T)


def read_data_atoms(path: Path) -> dict[int, tuple[int, float, float, float]]:
    """id -> (type, diameter, x, y) from a data file of the generator."""
    try:
        lines = path.read_text().splitlines()
    except OSError as e:
        raise ReaderError(f"{path}: cannot read the data file ({e.strerror})") from None
    try:
        start = next(i for i, l in enumerate(lines) if l.strip() == "Atoms") + 1
    except StopIteration:
        raise ReaderError(f"{path}: no 'Atoms' section, expected a data file of python3 -m soilbag generate") \
            from None
    out = {}
    for l in lines[start:]:
        w = l.split("#")[0].split()
        if not w:
            if out:
                break
            continue
        if len(w) < 6:
            break
        out[int(w[0])] = (int(w[1]), float(w[2]), float(w[4]), float(w[5]))
    return out


def read_source(folder: Path) -> Source:
    """A prepared one-bag folder; ReaderError/SceneError naming what is missing."""
    folder = Path(folder)
    scene = load_scene(folder)
    if scene.nbags != 1:
        raise SceneError(f"{folder}: a sample of {scene.nbags} bags; a source of an assembly is one prepared bag")
    if getattr(scene, "layout", None):
        raise SceneError(f"{folder}: an assembly itself; a source is one prepared bag")
    for name in ("prep_atoms.dump", "prep_state.txt"):
        if not (folder / name).is_file():
            raise ReaderError(f"{folder}: no {name}, so not a prepared sample (run decks/sample_prep on it, or "
                              "python3 -m soilbag run, which prepares in prep_seed<S>)")
    atoms = read_dump(folder / "prep_atoms.dump")[-1]
    gen = read_data_atoms(folder / scene.data)
    first, last = scene.chains[0]
    ids = np.arange(first, last + 1)
    order = {int(i): k for k, i in enumerate(atoms["id"])}
    missing = [int(i) for i in ids if int(i) not in order or int(i) not in gen]
    if missing:
        raise ReaderError(f"{folder}: bag atom ID {missing[0]} missing from prep_atoms.dump or {scene.data}")
    kb = np.array([order[int(i)] for i in ids])
    bag_xy = np.column_stack([atoms["x"][kb], atoms["y"][kb]])
    bag_gen = np.array([[gen[int(i)][2], gen[int(i)][3]] for i in ids])
    soil = np.nonzero(atoms["type"] == 2)[0]
    soil = soil[np.argsort(atoms["id"][soil])]
    soil_xy = np.column_stack([atoms["x"][soil], atoms["y"][soil]])
    r_all = np.concatenate([atoms["radius"][kb], atoms["radius"][soil]])
    xy_all = np.vstack([bag_xy, soil_xy])
    lo, hi = (xy_all - r_all[:, None]).min(axis=0), (xy_all + r_all[:, None]).max(axis=0)
    state = np.loadtxt(folder / "prep_state.txt", ndmin=1)
    return Source(folder, scene, bag_gen, bag_xy, atoms["radius"][kb], soil_xy, atoms["radius"][soil],
                  0.5 * (lo + hi), (float(hi[0] - lo[0]), float(hi[1] - lo[1])),
                  int(state[5]) if len(state) > 5 else -1, float(state[2]))


def renumbering(src: Source, sym: int) -> np.ndarray:
    """Chain order of a copy turned by symmetry `sym`: counter-clockwise, from the
    particle nearest the middle of the bottom side (the generator's convention).
    Returns the source indices in the copy's chain order."""
    n = len(src.bag_gen)
    fx, fy = _FLIP[sym]
    c = src.bag_gen.mean(axis=0)
    g = (src.bag_gen - c) * (fx, fy)
    bottom = np.array([0.0, g[:, 1].min()])
    start = int(np.argmin(np.hypot(*(g - bottom).T)))
    step = 1 if fx * fy > 0 else -1       # one mirror reverses the orientation
    return (start + step * np.arange(n)) % n


def signed_area(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


@dataclass
class Layout:
    courses: int
    per_course: int
    bond: str          # stack | running
    batter: float      # degrees
    gap: float         # m

    def centres(self, width: float, height: float) -> list[tuple[float, float, int, int]]:
        """(x, y, course, index) of every bag, course by course from the bottom."""
        px, py = width + self.gap, height + self.gap
        setback = py * math.tan(math.radians(self.batter))
        out = []
        for c in range(self.courses):
            # running bond: every second course one bag fewer, each over a joint of the course below
            # (a bag that overhung the end would tip off; a mason fills the ends with half bags)
            m = self.per_course - 1 if (self.bond == "running" and c % 2) else self.per_course
            for j in range(m):
                out.append(((j - 0.5 * (m - 1)) * px + c * setback, 0.5 * height + c * py, c, j))
        return out


def assemble(sources: list[Source], layout: Layout, seed: int, mirror: bool = True):
    """Places the copies; returns the particles (bag atoms bag by bag, then soil
    bag by bag) and the per-bag records."""
    s0 = sources[0].scene
    for s in sources[1:]:
        for key in ("B", "H", "d_bag", "n_bag", "soil_count", "materials"):
            if getattr(s.scene, key) != getattr(s0, key):
                raise SceneError(f"sources {sources[0].folder} and {s.folder} differ in {key} "
                                 f"({getattr(s0, key)} and {getattr(s.scene, key)}); an assembly is of equal bags")
    width = max(s.extent[0] for s in sources)
    height = max(s.extent[1] for s in sources)
    rng = np.random.default_rng(seed)
    bags, soils, records = [], [], []
    next_id = 1
    places = layout.centres(width, height)
    n_bag_total = sum(len(sources[0].bag_gen) for _ in places)
    next_soil = n_bag_total + 1
    for k, (x, y, course, index) in enumerate(places):
        si = int(rng.integers(len(sources)))
        sym = int(rng.integers(4)) if mirror else 0
        src = sources[si]
        fx, fy = _FLIP[sym]
        perm = renumbering(src, sym)
        bag = (src.bag_xy[perm] - src.centre) * (fx, fy) + (x, y)
        if signed_area(bag) <= 0:
            raise RuntimeError(f"bag {k + 1}: the copy's chain is not counter-clockwise (a bug in renumbering)")
        # bond k of the copy joins its atoms k and k+1: source atoms perm[k], perm[k+1]
        r0 = np.hypot(*(src.bag_gen[np.roll(perm, -1)] - src.bag_gen[perm]).T)
        soil = (src.soil_xy - src.centre) * (fx, fy) + (x, y)
        n, m = len(bag), len(soil)
        bags.append((bag, src.bag_r[perm]))
        soils.append((soil, src.soil_r))
        records.append({"bag": k + 1, "course": course, "index": index, "xc[m]": x, "yc[m]": y,
                        "source": str(src.folder), "source_seed": src.scene.seed, "symmetry": SYMMETRIES[sym],
                        "chain": [next_id, next_id + n - 1], "soil_ids": [next_soil, next_soil + m - 1],
                        "r0": r0})
        next_id += n
        next_soil += m
    return bags, soils, records, (width, height)


def write(out: Path, sources: list[Source], layout: Layout, seed: int, mirror: bool, argv) -> tuple[Scene, dict]:
    bags, soils, records, (width, height) = assemble(sources, layout, seed, mirror)
    s0 = sources[0].scene
    # bag particles bag by bag (the chains), then the soil bag by bag: (positions, radii, type, density, bag)
    parts = ([(xy, r, 1, RHO_BAG, k) for k, (xy, r) in enumerate(bags)] +
             [(xy, r, 2, RHO_SOIL, k) for k, (xy, r) in enumerate(soils)])
    xy, rad = np.vstack([q[0] for q in parts]), np.concatenate([q[1] for q in parts])
    each = [np.full(len(q[1]), 1.0) for q in parts]
    d = 2 * rad                                    # prepared: the data file's sizes are the final ones
    p = Particles(xy[:, 0], xy[:, 1], d, d, np.concatenate([e * q[2] for e, q in zip(each, parts)]).astype(int),
                  np.concatenate([e * q[3] for e, q in zip(each, parts)]),
                  np.concatenate([e * q[4] for e, q in zip(each, parts)]).astype(int),
                  [tuple(r["chain"]) for r in records])
    lo, hi = (xy - rad[:, None]).min(axis=0), (xy + rad[:, None]).max(axis=0)
    box = (float(lo[0] - width), float(hi[0] + width), -2 * s0.d_bag, float(hi[1] + 2 * height))
    out.parent.mkdir(parents=True, exist_ok=True)
    title = (f"soilbag assembly: {layout.courses} course(s) of {layout.per_course} bag(s), {layout.bond} bond, "
             f"batter {layout.batter:g} deg, gap {layout.gap:g} m, seed {seed}")
    write_data(p, out, box, s0.d_bag, title)
    growth = out.with_suffix(".growth")
    write_growth(p, growth)
    r0_file = out.with_suffix(".r0")
    text = ["# reference length [m] of every bond (fix bag/chain keyword lengths), bag by bag in chain order"]
    for rec in records:
        text.append(f"# bag {rec['bag']}: chain IDs {rec['chain'][0]}..{rec['chain'][1]}, closed")
        text += [f"{v:.15g}" for v in rec.pop("r0")]
    r0_file.write_text("\n".join(text) + "\n")
    lengths = r0_file.name
    all_soil_r = np.concatenate([r for _, r in soils])
    layout_json = {"method": "prepared bags placed (soilbag.io.assembly): copies of the sources turned by a "
                             "symmetry of the stadium",
                   "courses": layout.courses, "per_course": layout.per_course, "bond": layout.bond,
                   "batter[deg]": layout.batter, "gap[m]": layout.gap, "bag_extent[m]": [width, height],
                   "course_pitch[m]": height + layout.gap, "mirror": mirror,
                   "extent[m]": [float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])],
                   "sources": [{"folder": str(s.folder), "seed": s.scene.seed, "extent[m]": list(s.extent),
                                "force_ratio[-]": s.force_ratio, "outside[-]": s.outside} for s in sources],
                   "bags": records}
    scene = Scene(B=s0.B, H=s0.H, d_bag=s0.d_bag, n_bag=s0.n_bag, nbags=len(records), pitch=height + layout.gap,
                  xc=float(records[0]["xc[m]"]), yc=float(records[0]["yc[m]"]),
                  chains=[tuple(r["chain"]) for r in records], soil_count=s0.soil_count, d_min=s0.d_min,
                  d_max=s0.d_max, porosity=s0.porosity, start_scale=s0.start_scale,
                  soil_d_final=(float(2 * all_soil_r.min()), float(2 * all_soil_r.max())), seed=seed,
                  materials=s0.materials, data=out.name, growth=growth.name,
                  box=[[box[0], box[1]], [box[2], box[3]], [-0.5 * s0.d_bag, 0.5 * s0.d_bag]],
                  atoms=len(p), written_by=provenance(argv, "python3 -m soilbag assemble"),
                  layout=layout_json, chain_lengths=lengths)
    scene.write(out.parent)
    return scene, layout_json


def parser() -> argparse.ArgumentParser:
    from .options import Parser, finite_float, nonnegative_float, nonnegative_int, positive_int
    a = Parser(prog="python3 -m soilbag assemble",
               description="Place prepared soilbags in a layout (a column, a wall in running bond, a foundation "
                           "of bags side by side): a data file with its scene description (docs/structures.md).")
    a.add_argument("--from", dest="sources", type=Path, nargs="+", required=True,
                   help="prepared one-bag folders (scene.json, prep_atoms.dump, prep_state.txt: decks/sample_prep)")
    a.add_argument("--courses", type=positive_int, required=True, help="courses (layers) of bags, stacked")
    a.add_argument("--per-course", type=positive_int, required=True, help="bags side by side in every course")
    a.add_argument("--bond", choices=("stack", "running"), required=True,
                   help="stack: bags above one another; running: every second course has one bag fewer, each "
                        "over a joint of the course below (needs --per-course >= 2)")
    a.add_argument("--gap", type=nonnegative_float, required=True, help="gap between neighbouring bags, m")
    a.add_argument("--batter", type=finite_float, default=0.0,
                   help="setback of every course in +x by its height times tan(batter), degrees in (-60, 60) (0)")
    a.add_argument("--seed", type=nonnegative_int, default=1, help="seed of the choice of source and symmetry (1)")
    a.add_argument("--no-mirror", action="store_true", help="place every copy as prepared (no symmetry)")
    a.add_argument("--out", type=Path, required=True, help="data file to write (scene.json, scene.in, "
                                                           "<name>.growth and <name>.r0 go beside it)")
    return a


def main(argv: list[str] | None = None) -> int:
    a = parser()
    args = a.parse_args(argv)
    errors = []
    if args.bond == "running" and args.per_course < 2 and args.courses > 1:
        errors.append(f"--bond running needs --per-course >= 2 (every second course has one bag fewer), got "
                      f"{args.per_course}")
    if not -60 < args.batter < 60:
        errors.append(f"--batter must be in (-60, 60) degrees, got {args.batter:g}")
    if args.out.is_dir():
        errors.append(f"--out {args.out} is a folder, expected the data file to write (e.g. {args.out}/structure.data)")
    for f in args.sources:
        if not f.is_dir():
            errors.append(f"--from {f}: no such folder")
    if len({f.resolve() for f in args.sources}) != len(args.sources):
        errors.append("--from lists a folder twice")
    if any(f.resolve() == args.out.resolve().parent for f in args.sources if f.is_dir()):
        errors.append("--out must not be in a source folder (its scene.json would be replaced)")
    if errors:
        a.error("; ".join(errors))
    sources = [read_source(f) for f in args.sources]
    for s in sources:
        if s.outside > 0:
            a.error(f"--from {s.folder}: {s.outside} soil disk(s) left the bag in its preparation (prep_state.txt); "
                    "a leaking bag is not a source")
    layout = Layout(args.courses, args.per_course, args.bond, args.batter, args.gap)
    scene, lj = write(args.out, sources, layout, args.seed, not args.no_mirror, argv)
    w, h = lj["bag_extent[m]"]
    print(f"{args.out}: {scene.nbags} bags ({args.courses} x {args.per_course}, {args.bond} bond), {scene.atoms} atoms, "
          f"bag extent {w:.4f} x {h:.4f} m, from {len(sources)} prepared source(s); scene: "
          f"{args.out.parent / 'scene.json'}")
    return 0


if __name__ == "__main__":
    from .options import guarded
    sys.exit(guarded(main, prog="python3 -m soilbag assemble"))

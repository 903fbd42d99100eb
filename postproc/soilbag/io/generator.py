"""Geometry of 2D soilbags: the bag as a closed chain of disks on a stadium
(two semicircles joined by straight sides, paper Fig. 2-3), soil disks placed
inside it, written as a LIGGGHTS data file (atom_style granular).  Also the
rectangular sample of the same soil alone for the biaxial test
(decks/biaxial, docs/biaxial.md).

Beside the data file it writes the scene description (``scene.json``) and the
same values as a deck include (``scene.in``): soilbag.io.scene.

Conventions (docs/sample_preparation.md):
* The bag particles' centres lie on the stadium of width B and height H:
  r0 = H/2, l0 = B - H, perimeter L0 = 2 pi r0 + 2 l0 (paper Eq. 8), enclosed
  area S0 = pi r0^2 + 2 r0 l0 (Eq. 9).  For the paper B = 0.4 m, H = 0.1 m.
* n bag particles of diameter d_bag are evenly spaced along L0 (arc length);
  the default n keeps the paper's spacing ratio L0/(n d_bag) = 1.0158 (180 disks
  of 5 mm on 0.9142 m).  Atom IDs 1..n in order around the bag, counter-clockwise
  from the middle of the bottom side; type 1.
* Soil: `count` disks (type 2), diameters drawn uniformly in [d_min, d_max] and
  then all scaled by one factor so that their total area fills the bag's inner
  area (the stadium offset inward by d_bag/2) at the target porosity, the PFC
  radius-expansion method.  They are placed at `start_scale` times their final
  size by random sequential addition without overlap (deterministic per seed);
  the preparation deck grows them to full size inside the bag.
* Rectangle (`--rectangle`): `count` soil disks (type 1, the only type) with the
  same distribution and scaling rule, filling a W x H rectangle at the target porosity; by
  default W and H (aspect H/W) are chosen so that the disks have the bag
  soil's sizes (the same mean disk area as the bag's soil at its porosity).
* Every length in metres; per metre of thickness (2D).
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..model.geometry import Rectangle, Stadium, default_bag_count
from .runner import ROOT
from .scene import Scene, provenance

MATERIALS = ROOT / "decks" / "lib" / "materials_paper.in"


@dataclass
class BagSpec:
    """One bag: its geometry and its soil (paper defaults)."""
    width: float = 0.40
    height: float = 0.10
    d_bag: float = 0.005
    n_bag: int | None = None          # None: paper spacing ratio
    count: int = 479
    d_min: float = 0.004
    d_max: float = 0.016
    porosity: float = 0.18            # target 2D porosity of the soil in the bag's inner area
    start_scale: float = 0.5          # soil placed at this fraction of its final diameter
    xc: float = 0.0
    yc: float = 0.0

    def stadium(self) -> Stadium:
        return Stadium(self.width, self.height, self.xc, self.yc)


@dataclass
class Particles:
    x: np.ndarray
    y: np.ndarray
    d: np.ndarray                     # diameter placed in the data file
    d_final: np.ndarray               # target diameter after growth (= d for bag)
    type: np.ndarray
    rho: np.ndarray
    bag_of: np.ndarray                # bag index of each particle (bag and soil)
    chains: list[tuple[int, int]] = field(default_factory=list)   # 1-based ID ranges of the bags

    def __len__(self) -> int:
        return len(self.x)


def scaled_diameters(count: int, d_min: float, d_max: float, porosity: float, area: float,
                     rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """`count` diameters drawn uniformly in [d_min, d_max], all scaled by one
    factor so that the disks fill `area` at `porosity` (PFC's radius expansion);
    returns them and the factor."""
    if not (0 < d_min <= d_max):
        raise ValueError(f"soil diameters need 0 < d_min <= d_max, got {d_min}, {d_max}")
    if not (0 < porosity < 1):
        raise ValueError(f"porosity must be in (0,1), got {porosity}")
    d = rng.uniform(d_min, d_max, count)
    solid = (1 - porosity) * area
    scale = math.sqrt(solid / np.sum(math.pi / 4 * d ** 2))
    return d * scale, scale


def soil_diameters(spec: BagSpec, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """Final soil diameters of a bag and the scale factor applied to the [d_min, d_max] draw."""
    inner = spec.stadium().inset(0.5 * spec.d_bag).area
    return scaled_diameters(spec.count, spec.d_min, spec.d_max, spec.porosity, inner, rng)


def place_soil(inner: Stadium | Rectangle, d: np.ndarray, rng: np.random.Generator,
               max_tries: int = 20000) -> tuple[np.ndarray, np.ndarray]:
    """Random sequential addition without overlap inside `inner`, largest first."""
    order = np.argsort(-d)
    xs = np.empty(len(d))
    ys = np.empty(len(d))
    placed: list[int] = []
    for k in order:
        r = 0.5 * d[k]
        xlo, xhi, ylo, yhi = inner.bounds(r)
        for _ in range(max_tries):
            x = rng.uniform(xlo, xhi)
            y = rng.uniform(ylo, yhi)
            if not inner.contains(x, y, r):
                continue
            if placed:
                p = np.array(placed)
                if np.any(np.hypot(xs[p] - x, ys[p] - y) < 0.5 * (d[p] + d[k])):
                    continue
            xs[k], ys[k] = x, y
            placed.append(k)
            break
        else:
            raise RuntimeError(f"could not place soil disk {len(placed) + 1} of {len(d)}: lower start_scale")
    return xs, ys


RHO_BAG, RHO_SOIL = 440.0, 2650.0    # densities written to the data files (the decks set the materials' own)


def build(specs: list[BagSpec], seed: int, rho_bag: float = RHO_BAG, rho_soil: float = RHO_SOIL) -> Particles:
    """All bags (bag particles first, bag by bag, then all soil)."""
    rng = np.random.default_rng(seed)
    cols: dict[str, list] = {k: [] for k in ("x", "y", "d", "d_final", "type", "rho", "bag_of")}
    chains = []
    next_id = 1
    for b, spec in enumerate(specs):
        st = spec.stadium()
        n = spec.n_bag or default_bag_count(st, spec.d_bag)
        spacing = st.perimeter / n
        if spacing < spec.d_bag:
            raise ValueError(f"bag {b}: {n} particles of {spec.d_bag} m overlap on a {st.perimeter:.4f} m perimeter")
        pts = [st.point(i * spacing) for i in range(n)]
        cols["x"] += [p[0] for p in pts]
        cols["y"] += [p[1] for p in pts]
        cols["d"] += [spec.d_bag] * n
        cols["d_final"] += [spec.d_bag] * n
        cols["type"] += [1] * n
        cols["rho"] += [rho_bag] * n
        cols["bag_of"] += [b] * n
        chains.append((next_id, next_id + n - 1))
        next_id += n
    for b, spec in enumerate(specs):
        d_final, _ = soil_diameters(spec, rng)
        d0 = spec.start_scale * d_final
        inner = spec.stadium().inset(0.5 * spec.d_bag)
        x, y = place_soil(inner, d0, rng)
        cols["x"] += list(x)
        cols["y"] += list(y)
        cols["d"] += list(d0)
        cols["d_final"] += list(d_final)
        cols["type"] += [2] * len(x)
        cols["rho"] += [rho_soil] * len(x)
        cols["bag_of"] += [b] * len(x)
    arr = {k: np.asarray(v) for k, v in cols.items()}
    return Particles(arr["x"], arr["y"], arr["d"], arr["d_final"], arr["type"].astype(int), arr["rho"],
                     arr["bag_of"].astype(int), chains)


@dataclass
class SampleSpec:
    """A rectangular sample of the soil alone (the biaxial test): `count` disks,
    the bag soil's size distribution and scaling rule, in a W x H rectangle with
    its bottom on y = 0, centred on x = 0."""
    count: int = 800
    aspect: float = 2.0               # H / W
    width: float | None = None        # W; None: the width at which the disks have the bag soil's sizes
    d_min: float = 0.004
    d_max: float = 0.016
    porosity: float = 0.18            # target 2D porosity of the rectangle
    start_scale: float = 0.5
    bag: BagSpec = field(default_factory=BagSpec)   # whose soil sizes the default W matches

    def rectangle(self) -> Rectangle:
        if self.count < 1 or not self.aspect > 0:
            raise ValueError(f"sample needs count >= 1 and aspect > 0, got {self.count}, {self.aspect}")
        if self.width is None:
            # same mean disk area as the bag's soil: (1 - n_bag) S_inner / count_bag per disk
            bag_inner = self.bag.stadium().inset(0.5 * self.bag.d_bag).area
            area = self.count * (1 - self.bag.porosity) * bag_inner / self.bag.count / (1 - self.porosity)
            width = math.sqrt(area / self.aspect)
        else:
            width = self.width
        height = self.aspect * width
        return Rectangle(width, height, 0.0, 0.5 * height)


def rectangle_sample(spec: SampleSpec, seed: int, rho_soil: float = 2650.0) -> tuple[Particles, Rectangle]:
    """The soil disks of a biaxial sample (IDs 1..count), placed at `start_scale`
    of their final size without overlap (deterministic per seed).  Atom type 1:
    LIGGGHTS refuses a granular run whose atom types do not start at 1, so the
    soil alone cannot keep the bag scenes' type 2 (decks/lib/materials_soil.in
    gives type 1 the soil's contact)."""
    rng = np.random.default_rng(seed)
    rect = spec.rectangle()
    d_final, _ = scaled_diameters(spec.count, spec.d_min, spec.d_max, spec.porosity, rect.area, rng)
    d0 = spec.start_scale * d_final
    x, y = place_soil(rect, d0, rng)
    n = spec.count
    return Particles(x, y, d0, d_final, np.full(n, 1), np.full(n, rho_soil), np.full(n, -1)), rect


def write_walls(rect: Rectangle, path: Path) -> None:
    """Deck include with the rectangle's edges, the initial wall planes."""
    xl, xr, yb, yt = rect.edges
    path.write_text(f"# wall planes of the sample in {path.with_suffix('.data').name} [m]\n"
                    f"variable x_left0 equal {xl:.15g}\nvariable x_right0 equal {xr:.15g}\n"
                    f"variable y_floor0 equal {yb:.15g}\nvariable y_top0 equal {yt:.15g}\n")


def write_data(p: Particles, path: Path, box: tuple[float, float, float, float], thickness: float,
               title: str) -> None:
    """LIGGGHTS data file, atom_style granular: id type diameter density x y z.

    read_data in 2D sets the disk mass pi r^2 rho from the density given here
    (the true material density); never re-read a write_data file in 2D (it
    stores a 3D density)."""
    xlo, xhi, ylo, yhi = box
    lines = [f"# {title}", "", f"{len(p)} atoms", f"{int(p.type.max())} atom types", "",
             f"{xlo:.10g} {xhi:.10g} xlo xhi", f"{ylo:.10g} {yhi:.10g} ylo yhi",
             f"{-0.5 * thickness:.10g} {0.5 * thickness:.10g} zlo zhi", "", "Atoms", ""]
    for i in range(len(p)):
        lines.append(f"{i + 1} {p.type[i]} {p.d[i]:.12g} {p.rho[i]:.12g} {p.x[i]:.15g} {p.y[i]:.15g} 0")
    path.write_text("\n".join(lines) + "\n")


def write_growth(p: Particles, path: Path, soil_type: int = 2) -> None:
    """Final soil diameters per atom ID for the preparation deck, in the format of
    a LIGGGHTS `variable ... atomfile` (comment, count, then `id value` lines)."""
    ids = np.nonzero(p.type == soil_type)[0]
    rows = "\n".join(f"{i + 1} {p.d_final[i]:.12g}" for i in ids)
    path.write_text(f"# id d_final[m] of the soil disks\n{len(ids)}\n{rows}\n")


def write_rectangle(spec: SampleSpec, seed: int, out: Path) -> tuple[Particles, Rectangle]:
    """Writes a biaxial sample: <out> (data), .growth (final diameters), .walls (wall planes)."""
    p, rect = rectangle_sample(spec, seed)
    # Room for the sample to widen as it is sheared (side walls move out:
    # 0.3 W on each side) and for the top plate to back off a little.
    xl, xr, yb, yt = rect.edges
    box = (xl - 0.3 * rect.width, xr + 0.3 * rect.width, yb - 0.02 * rect.height, yt + 0.05 * rect.height)
    write_data(p, out, box, float(p.d_final.max()),
               f"biaxial sample W={rect.width:.6g} H={rect.height:.6g} count={spec.count} seed={seed}")
    write_growth(p, out.with_suffix(".growth"), soil_type=1)
    write_walls(rect, out.with_suffix(".walls"))
    return p, rect


def scene_of(specs: list[BagSpec], p: Particles, seed: int, box, materials: Path, data: Path,
             argv: list[str] | None = None) -> Scene:
    """The scene description of bags built from `specs` (equal bags, stacked)."""
    s0 = specs[0]
    soil = p.type == 2
    return Scene(B=s0.width, H=s0.height, d_bag=s0.d_bag, n_bag=p.chains[0][1] - p.chains[0][0] + 1,
                 nbags=len(specs), pitch=(specs[1].yc - s0.yc) if len(specs) > 1 else s0.height + s0.d_bag,
                 xc=s0.xc, yc=s0.yc, chains=list(p.chains), soil_count=s0.count, d_min=s0.d_min, d_max=s0.d_max,
                 porosity=s0.porosity, start_scale=s0.start_scale,
                 soil_d_final=(float(p.d_final[soil].min()), float(p.d_final[soil].max())), seed=seed,
                 materials=str(materials), data=data.name, growth=data.with_suffix(".growth").name,
                 box=[[float(box[0]), float(box[1])], [float(box[2]), float(box[3])],
                      [-0.5 * s0.d_bag, 0.5 * s0.d_bag]],
                 atoms=len(p), written_by=provenance(argv))


def option_errors(a: argparse.Namespace) -> list[str]:
    """What is wrong with the generator's options (checked before anything is
    written; the main job checks its geometry options with it before any run)."""
    errors = []
    for name in ("B", "H", "d_bag", "d_min", "d_max", "aspect", "width"):
        v = getattr(a, name)
        if v is not None and not (math.isfinite(v) and v > 0):
            errors.append(f"--{name.replace('_', '-')} must be a finite number > 0, got {v}")
    if not (math.isfinite(a.porosity) and 0 < a.porosity < 1):
        errors.append(f"--porosity must be a number > 0 and < 1, got {a.porosity}")
    for name, low in (("n_bag", 3), ("count", 1), ("bags", 1), ("seed", 0)):
        v = getattr(a, name)
        if v is not None and not low <= v <= 2147483647:
            errors.append(f"--{name.replace('_', '-')} must be an integer >= {low} (and < 2^31), got {v}")
    if errors:
        return errors
    if not a.rectangle:
        if a.B < a.H:
            errors.append(f"--B {a.B:g} must be >= --H {a.H:g} (the stadium: two semicircles of diameter H joined "
                          "by straight sides B - H)")
        elif a.d_bag >= 0.5 * a.H:
            errors.append(f"--d-bag {a.d_bag:g} must be < H/2 = {0.5 * a.H:g} (the bag particles on its outline "
                          "must leave room for soil inside)")
    if a.d_min > a.d_max:
        errors.append(f"--d-min {a.d_min:g} must be <= --d-max {a.d_max:g}")
    if a.out.is_dir():
        errors.append(f"--out {a.out} is a folder, expected the data file to write (e.g. {a.out}/bag.data)")
    else:
        q = a.out.resolve().parent
        while not q.exists():
            q = q.parent
        if not q.is_dir():
            errors.append(f"--out {a.out}: {q} is a file, so the data file's folder cannot be made")
    if not a.rectangle and not Path(a.materials).is_file():
        errors.append(f"--materials {a.materials}: no such file (the contact and bond parameters' include)")
    return errors


def parser() -> argparse.ArgumentParser:
    from .options import Parser
    a = Parser(prog="python3 -m soilbag generate",
               description="Write a 2D soilbag, or a stack of bags, as a LIGGGHTS data file with "
                           "its scene description (scene.json and the deck include scene.in beside it; "
                           "docs/your_own_bag.md), or, with --rectangle, a rectangular sample of its soil for "
                           "the biaxial test.")
    a.add_argument("--B", type=float, default=0.40, help="bag width (centreline), m (default: the paper's 0.40)")
    a.add_argument("--H", type=float, default=0.10, help="bag height (centreline), m (default: the paper's 0.10)")
    a.add_argument("--d-bag", type=float, default=0.005, help="bag particle diameter, m (default 0.005)")
    a.add_argument("--n-bag", type=int, default=None,
                   help="bag particles per bag (default: the paper's spacing ratio, 180 for its bag)")
    a.add_argument("--count", type=int, default=None, help="soil particles per bag (479) or in the rectangle (800)")
    a.add_argument("--d-min", type=float, default=0.004, help="smallest soil diameter before scaling, m (0.004)")
    a.add_argument("--d-max", type=float, default=0.016, help="largest soil diameter before scaling, m (0.016)")
    a.add_argument("--porosity", type=float, default=0.18, help="target 2D porosity in the bag or rectangle (0.18)")
    a.add_argument("--bags", type=int, default=1, help="bags stacked vertically, touching (1)")
    a.add_argument("--seed", type=int, default=1, help="random seed (1)")
    a.add_argument("--materials", type=Path, default=MATERIALS,
                   help=f"contact and bond parameters the decks include (default {MATERIALS.relative_to(ROOT)})")
    a.add_argument("--out", type=Path, required=True,
                   help="data file to write (its folder is created; scene.json, scene.in and <name>.growth go "
                        "beside it)")
    r = a.add_argument_group("rectangular sample (biaxial test)")
    r.add_argument("--rectangle", action="store_true", help="write a rectangular soil sample instead of bags")
    r.add_argument("--aspect", type=float, default=2.0, help="height / width of the rectangle")
    r.add_argument("--width", type=float, default=None,
                   help="rectangle width, m (default: disks of the bag soil's size, from --B --H --d-bag)")
    return a


def main(argv: list[str] | None = None) -> int:
    a = parser()
    args = a.parse_args(argv)
    errors = option_errors(args)
    if errors:
        a.error("; ".join(errors))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    if args.rectangle:
        bag = BagSpec(args.B, args.H, args.d_bag)
        spec = SampleSpec(args.count or 800, args.aspect, args.width, args.d_min, args.d_max, args.porosity,
                          bag=bag)
        p, rect = write_rectangle(spec, args.seed, args.out)
        d = p.d_final
        print(f"{args.out}: {len(p)} disks in {rect.width:.4f} x {rect.height:.4f} m, "
              f"diameters {1e3 * d.min():.2f}-{1e3 * d.max():.2f} mm")
        return 0
    materials = args.materials.resolve()
    args.count = args.count or 479
    specs = [BagSpec(args.B, args.H, args.d_bag, args.n_bag, args.count, args.d_min, args.d_max,
                     args.porosity, yc=k * (args.H + args.d_bag)) for k in range(args.bags)]
    try:
        p = build(specs, args.seed)
    except (ValueError, RuntimeError) as e:
        a.error(str(e))
    # The box must hold the bag flattened under load: at a vertical strain of 0.6
    # the constant-area shape (Eqs. 13, 10) is about 2.3 B wide for the paper's bag.
    margin = 2 * args.d_bag
    top = specs[-1].yc + 0.5 * args.H + 0.5 * args.d_bag
    half_width = 1.25 * args.B
    box = (-half_width, half_width, -0.5 * args.H - margin, top + margin)
    write_data(p, args.out, box, args.d_bag, f"soilbag B={args.B} H={args.H} bags={args.bags} seed={args.seed}")
    write_growth(p, args.out.with_suffix(".growth"))
    scene = scene_of(specs, p, args.seed, box, materials, args.out, argv)
    js, inc = scene.write(args.out.parent)
    print(f"{args.out}: {len(p)} atoms, chains {p.chains}; scene: {js}, deck include {inc}")
    return 0


if __name__ == "__main__":
    from .options import guarded
    sys.exit(guarded(main, prog="python3 -m soilbag generate"))

/* fix stress/region: Love-Weber average stress in measurement domains (paper Eq. 17).

   Where the contact forces come from.  Neither engine keeps per-contact
   forces.  The fix runs one more pass over the pair style's contacts
   (soilbag::PairContactPass, pair_contacts.h: LIGGGHTS re-runs the granular
   pair's force loop through its compute pair/gran/local mechanism, LAMMPS
   calls the pair style's single() over its neighbour list), from post_force()
   on sampling steps only: positions, velocities and contact history are then
   exactly those the step's force computation used, so the forces are those
   applied (stock `compute pair/gran/local` runs at the end of the step, after
   the velocity update, so its velocity-dependent damping forces differ).  One
   more pair loop per sample, over the atoms near a domain, is most of the
   cost; on other steps post_force() returns at once.
   Regions that move by a translation (`region ... move v_x v_y v_z`, no
   rotation, fixed shape) keep their shape: on each sample the fix reads the
   region's current displacement and tests points in the region's own frame
   (x - d, the region's own inverse transform), so the bounding-box filter,
   the partial pair loop and the exact overlaps apply to them as to static
   regions.  Without that a moving domain cost a region test per point of the
   256-point quadrature of every particle (in the paper's deck: 3.8 ms per
   sample, sixty pair loops).  Keyword `reference yes` keeps the unoptimised
   computation (every point by the region's test, every particle by quadrature,
   the pair loop over all atoms) for the tests to compare with.
   Interactions of the package's own force styles (walls, bonds) come through
   soilbag::InteractionSource.  */

#include "fix_stress_region.h"

#include <mpi.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "input.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "region.h"
#include "soilbag_interactions.h"
#include "style_args.h"
#include "update.h"
#include "variable.h"

using namespace LAMMPS_NS;
using namespace FixConst;
namespace core = soilbag::core;

namespace {

const char *const kKeywords[] = {"rule", "average", "pair", "walls", "bonds", "volume", "reference"};

bool is_keyword(const char *s) {
  for (const char *k : kKeywords)
    if (!std::strcmp(s, k)) return true;
  return false;
}

constexpr int kMaxDomains = 64;  // bits of the per-atom membership mask

using soilbag::number_text;  // %g, NaN as "nan"

}  // namespace

/* ---------------------------------------------------------------------- */

FixStressRegion::FixStressRegion(LAMMPS *lmp, int narg, char **arg)
    : soilbag::StyleFix(lmp, narg, arg), rule_(core::StraddleRule::kContactPoint), period_(0), sample_every_(0),
      repeat_(1), use_pair_(true), use_walls_(true), use_bonds_(true), reference_(false), scheduled_(false),
      next_output_(0),
      next_sample_(0), ncols_(0) {
  const soilbag::StyleArgs args(lmp, "Fix", "stress/region", id);
  if (narg < 5)
    fail("expected 'fix ID group stress/region N region-ID [region-ID ...] [keyword value ...]', got " +
         std::to_string(narg - 3) + " argument(s) after the style name");
  long n = 0;
  if (soilbag::parse_integer(arg[3], n) == soilbag::Parsed::kNotNumber || n < 1)
    fail(std::string("N must be a positive integer, got '") + arg[3] + "'");
  if (soilbag::parse_integer(arg[3], n) != soilbag::Parsed::kOk || n > soilbag::kMaxInt)
    fail("N must be <= " + std::to_string(soilbag::kMaxInt) + ", got " + arg[3]);
  period_ = static_cast<int>(n);
  sample_every_ = period_;

  int iarg = 4;
  for (; iarg < narg && !is_keyword(arg[iarg]); ++iarg) {
    if (domain->find_region(arg[iarg]) < 0) fail(std::string("region '") + arg[iarg] + "' does not exist");
    for (const Domain &d : domains_)
      if (d.region_id == arg[iarg]) fail(std::string("region '") + arg[iarg] + "' is given twice");
    Domain d;
    d.region_id = arg[iarg];
    domains_.push_back(d);
  }
  if (domains_.empty()) fail("needs at least one region ID after N");
  if (static_cast<int>(domains_.size()) > kMaxDomains)
    fail("at most " + std::to_string(kMaxDomains) + " regions, got " + std::to_string(domains_.size()));

  auto yes_no = [&](int i, const char *key) {
    args.need(i, narg, 1, key, "'yes' or 'no'");
    if (!std::strcmp(arg[i + 1], "yes")) return true;
    if (!std::strcmp(arg[i + 1], "no")) return false;
    fail(std::string("keyword '") + key + "' needs 'yes' or 'no', got '" + arg[i + 1] + "'");
  };
  bool average_given = false;
  while (iarg < narg) {
    const char *key = arg[iarg];
    if (!std::strcmp(key, "rule")) {
      args.need(iarg, narg, 1, key, "'contact', 'centres', 'pfc' or 'particles'");
      const char *v = arg[iarg + 1];
      if (!std::strcmp(v, "contact")) rule_ = core::StraddleRule::kContactPoint;
      else if (!std::strcmp(v, "centres")) rule_ = core::StraddleRule::kBothCentres;
      else if (!std::strcmp(v, "pfc")) rule_ = core::StraddleRule::kParticle;
      else if (!std::strcmp(v, "particles")) rule_ = core::StraddleRule::kParticleHalves;
      else fail(std::string("keyword 'rule' needs 'contact', 'centres', 'pfc' or 'particles', got '") + v + "'");
      iarg += 2;
    } else if (!std::strcmp(key, "average")) {
      args.need(iarg, narg, 2, key, "Nevery Nrepeat");
      long e = 0, r = 0;
      if (soilbag::parse_integer(arg[iarg + 1], e) == soilbag::Parsed::kNotNumber || e < 1)
        fail(std::string("keyword 'average': Nevery must be a positive integer, got '") + arg[iarg + 1] + "'");
      if (soilbag::parse_integer(arg[iarg + 2], r) == soilbag::Parsed::kNotNumber || r < 1)
        fail(std::string("keyword 'average': Nrepeat must be a positive integer, got '") + arg[iarg + 2] + "'");
      for (int k = 1; k <= 2; ++k) {
        long v = 0;
        if (soilbag::parse_integer(arg[iarg + k], v) != soilbag::Parsed::kOk || v > soilbag::kMaxInt)
          fail(std::string("keyword 'average': ") + (k == 1 ? "Nevery" : "Nrepeat") + " must be <= " +
               std::to_string(soilbag::kMaxInt) + ", got " + arg[iarg + k]);
      }
      if (period_ % e)
        fail("keyword 'average': N (" + std::to_string(period_) + ") must be a multiple of Nevery (" +
             std::to_string(e) + ")");
      if (e * (r - 1) >= period_ && r > 1)
        fail("keyword 'average': the window (Nrepeat-1)*Nevery = " + std::to_string(e * (r - 1)) +
             " must be shorter than N (" + std::to_string(period_) + ")");
      sample_every_ = static_cast<int>(e);
      repeat_ = static_cast<int>(r);
      average_given = true;
      iarg += 3;
    } else if (!std::strcmp(key, "pair")) {
      use_pair_ = yes_no(iarg, key);
      iarg += 2;
    } else if (!std::strcmp(key, "walls")) {
      use_walls_ = yes_no(iarg, key);
      iarg += 2;
    } else if (!std::strcmp(key, "bonds")) {
      use_bonds_ = yes_no(iarg, key);
      iarg += 2;
    } else if (!std::strcmp(key, "reference")) {
      reference_ = yes_no(iarg, key);
      iarg += 2;
    } else if (!std::strcmp(key, "volume")) {
      args.need(iarg, narg, 2, key, "a region ID and a value (number or v_name)");
      Domain *d = nullptr;
      for (Domain &c : domains_)
        if (c.region_id == arg[iarg + 1]) d = &c;
      if (!d) fail(std::string("keyword 'volume': region '") + arg[iarg + 1] + "' is not one of this fix's regions");
      const char *v = arg[iarg + 2];
      d->volume_given = 0.0;
      d->volume_var.clear();
      if (!std::strncmp(v, "v_", 2)) {
        d->volume_var = v + 2;
        if (d->volume_var.empty()) fail("keyword 'volume' got an empty variable name 'v_'");
      } else {
        double vol = 0.0;
        if (!soilbag::parse_double(v, vol) || !(vol > 0.0))
          fail(std::string("keyword 'volume': the volume of region '") + d->region_id +
               "' must be a finite number > 0 or v_name, got '" + v + "'");
        d->volume_given = vol;
      }
      iarg += 3;
    } else {
      fail(std::string("unknown keyword '") + key + "'");
    }
  }
  if (!average_given) sample_every_ = period_;
  if (!atom->radius_flag) fail("needs per-atom radius (atom_style granular or sphere)");
  if (!use_pair_ && !use_walls_ && !use_bonds_) fail("'pair no', 'walls no' and 'bonds no' leave nothing to measure");

  ncols_ = static_cast<int>(core::columns(domain->dimension).size());
  output_.assign(domains_.size() * ncols_, 0.0);
  array_flag = 1;
  size_array_rows = static_cast<int>(domains_.size());
  size_array_cols = ncols_;
  global_freq = period_;
  extarray = 0;
  dynamic_group_allow = 1;
}

FixStressRegion::~FixStressRegion() = default;

int FixStressRegion::setmask() { return POST_FORCE; }

void FixStressRegion::fail(const std::string &msg) const {
  soilbag::StyleArgs(lmp, "Fix", "stress/region", id).fail(msg);
}

/* ---------------------------------------------------------------------- */

void FixStressRegion::init() {
  if (std::strncmp(update->integrate_style, "respa", 5) == 0) fail("run_style respa is not supported");

  for (Domain &d : domains_) {
    const int ireg = domain->find_region(d.region_id.c_str());
    if (ireg < 0) fail("region '" + d.region_id + "' does not exist");
    d.region = domain->regions[ireg];
    classify(d);
    if (!d.volume_var.empty()) {
      d.volume_var_index = input->variable->find(const_cast<char *>(d.volume_var.c_str()));
      if (d.volume_var_index < 0)
        fail("variable '" + d.volume_var + "' for the volume of region '" + d.region_id + "' does not exist");
      if (!input->variable->equalstyle(d.volume_var_index))
        fail("variable '" + d.volume_var + "' for the volume of region '" + d.region_id +
             "' is not an equal-style variable");
    } else if (d.volume_given > box_volume() * (1.0 + 1e-12)) {
      fail("keyword 'volume': the volume " + number_text(d.volume_given) + " of region '" + d.region_id +
           "' is larger than the box's " + number_text(box_volume()) + (domain->dimension == 2 ? " (2D: area x 1 m)" : ""));
    } else if (d.volume_given <= 0.0 && (!d.known_shape || d.moves)) {
      fail("region '" + d.region_id + "' (style " + d.region->style + (d.region->interior ? "" : ", side out") +
           (d.region->dynamic_check() || d.region->varshape ? ", moving or varying" : "") +
           ") has no volume this fix can compute; give it with 'volume " + d.region_id + " value'");
    }
  }

  if (!use_pair_) pair_.reset();
  else if (!pair_ || !pair_->current())
    pair_ = soilbag::PairContactPass::create(lmp, soilbag::StyleArgs(lmp, "Fix", "stress/region", id), id);

  // Interaction sources (the package's walls and bonds).  They report the
  // interactions of their last force computation, so this fix, which reads
  // them in post_force(), must come after them.
  sources_.clear();
  const int me_index = modify->find_fix(id);
  std::string late;
  for (int i = 0; i < modify->nfix; ++i) {
    auto *src = dynamic_cast<soilbag::InteractionSource *>(modify->fix[i]);
    if (!src) continue;
    sources_.push_back(src);
    if (i > me_index) late += std::string(late.empty() ? "" : ", ") + modify->fix[i]->id + " (" + modify->fix[i]->style + ")";
  }
  if (!late.empty() && (use_walls_ || use_bonds_) && comm->me == 0) {
    const std::string text = std::string("Fix stress/region ") + id + ": fix(es) " + late +
                             " come after it, so it would read their interactions of the previous step; define "
                             "fix stress/region after the fixes that produce wall and bond forces";
    soilbag::warning(lmp, FLERR, text);
  }

  // A window in progress continues into the next run; a schedule that this
  // step no longer fits (a sample missed, or the step reset backwards) restarts.
  const bigint now = update->ntimestep;
  const bigint span = static_cast<bigint>(repeat_ - 1) * sample_every_;
  if (!scheduled_ || next_sample_ < now || next_output_ > now + span + period_) schedule(now);
}

// The output step O (a multiple of N) whose window of samples O - (Nrepeat-1) Nevery,
// ..., O starts at or after `from`, as fix ave/time does it.
void FixStressRegion::schedule(bigint from) {
  const bigint span = static_cast<bigint>(repeat_ - 1) * sample_every_;
  next_output_ = ((from + span + period_ - 1) / period_) * period_;
  next_sample_ = next_output_ - span;
  for (Domain &d : domains_) d.window.clear();
  scheduled_ = true;
}

// The box's volume (2D: its area times the unit thickness).
double FixStressRegion::box_volume() const {
  return domain->xprd * domain->yprd * (domain->dimension == 2 ? 1.0 : domain->zprd);
}

// Region geometry from the region's public data: its bounding box and, for a
// cylinder, one inside() probe that tells its axis.  Anything else (or a region
// that rotates, varies in shape or is 'side out') is tested point by point.
// The geometry is in the region's own frame: for a region that translates, a
// point p is at p - d.shift there (the box, for the clipping, at box - shift);
// classify() runs again on every sample with the current shift.
// V uses the extents clipped to the box (so INF and EDGE bounds work).  The
// shape for the particles' overlap is clipped the same way in non-periodic
// dimensions; in a periodic one a region spanning the whole period is
// unbounded (a disk reaching across the boundary re-enters on the other side).
void FixStressRegion::classify(Domain &d) {
  Region *r = d.region;
  const bool two_d = domain->dimension == 2;
  d.known_shape = false;
  // (a variable radius leaves the extents at the initial one: not a bound)
  d.moves = soilbag::region_translates_only(r);
  d.prefilter = r->bboxflag && r->interior && !r->varshape && (!r->dynamic_check() || d.moves);
  if (!d.moves) d.shift[0] = d.shift[1] = d.shift[2] = 0.0;
  if (!d.prefilter) return;
  d.bb_lo[0] = r->extent_xlo; d.bb_lo[1] = r->extent_ylo; d.bb_lo[2] = r->extent_zlo;
  d.bb_hi[0] = r->extent_xhi; d.bb_hi[1] = r->extent_yhi; d.bb_hi[2] = r->extent_zhi;
  const double blo[3] = {domain->boxlo[0] - d.shift[0], domain->boxlo[1] - d.shift[1], domain->boxlo[2] - d.shift[2]};
  const double bhi[3] = {domain->boxhi[0] - d.shift[0], domain->boxhi[1] - d.shift[1], domain->boxhi[2] - d.shift[2]};
  const double inf = std::numeric_limits<double>::infinity();
  double vlo[3], vhi[3], olo[3], ohi[3];
  for (int k = 0; k < 3; ++k) {
    vlo[k] = std::max(d.bb_lo[k], blo[k]);
    vhi[k] = std::min(d.bb_hi[k], bhi[k]);
    const bool spans = d.bb_lo[k] <= blo[k] && d.bb_hi[k] >= bhi[k];
    olo[k] = domain->periodicity[k] ? (spans ? -inf : d.bb_lo[k]) : vlo[k];
    ohi[k] = domain->periodicity[k] ? (spans ? inf : d.bb_hi[k]) : vhi[k];
  }
  const char *const axes = "xyz";
  for (int k = 0; k < (two_d ? 2 : 3); ++k)
    if (!(vhi[k] > vlo[k]))
      fail("region '" + d.region_id + "' lies outside the box along " + axes[k] + " (region " +
           number_text(d.bb_lo[k]) + ".." + number_text(d.bb_hi[k]) + ", box " + number_text(blo[k]) + ".." +
           number_text(bhi[k]) + "): it holds no particle and its volume would be " + (vhi[k] < vlo[k] ? "negative" : "zero"));
  // a round shape's volume is that of the whole shape: it must lie inside the
  // box in the non-periodic dimensions, unless the volume is given
  const bool volume_given = d.volume_given > 0.0 || !d.volume_var.empty();
  auto inside_box = [&](int k, double lo, double hi) {
    if (volume_given || domain->periodicity[k] || (lo >= blo[k] && hi <= bhi[k])) return;
    fail("region '" + d.region_id + "' (style " + r->style + ") reaches outside the box along " + axes[k] +
         " (region " + number_text(lo) + ".." + number_text(hi) + ", box " + number_text(blo[k]) + ".." +
         number_text(bhi[k]) + "): its volume would count space that no particle can fill; give 'volume " +
         d.region_id + " value' or move the region inside the box");
  };
  auto reaches_plane = [&](double zlo, double zhi) {
    if (!(zlo <= 0.0 && zhi >= 0.0))
      fail("region '" + d.region_id + "' does not reach the plane z = 0 of the 2D particles");
  };
  core::Shape &s = d.shape;
  const std::string style = r->style;
  if (style == "block") {
    s.kind = two_d ? core::Shape::kRectangle : core::Shape::kBox;
    if (two_d) reaches_plane(d.bb_lo[2], d.bb_hi[2]);
    for (int k = 0; k < 3; ++k) { s.lo[k] = olo[k]; s.hi[k] = ohi[k]; }
    d.shape_volume = (vhi[0] - vlo[0]) * (vhi[1] - vlo[1]) * (two_d ? 1.0 : vhi[2] - vlo[2]);
    d.known_shape = true;
  } else if (style == "sphere") {
    const double radius = 0.5 * (d.bb_hi[0] - d.bb_lo[0]);
    for (int k = 0; k < 3; ++k) s.centre[k] = 0.5 * (d.bb_lo[k] + d.bb_hi[k]);
    if (two_d) {
      const double zc = s.centre[2];
      if (radius * radius <= zc * zc)
        fail("region '" + d.region_id + "' does not reach the plane z = 0 of the 2D particles");
      s.kind = core::Shape::kCircle;
      s.radius = std::sqrt(radius * radius - zc * zc);
    } else {
      s.kind = core::Shape::kBall;
      s.radius = radius;
    }
    d.shape_volume = s.volume();
    d.known_shape = true;
  } else if (style == "cylinder") {
    // The axis is the direction whose bounding-box "corner" probe lies inside:
    // across the axis the section is a circle, whose box corners are outside.
    double ext[3], mid[3];
    for (int k = 0; k < 3; ++k) {
      ext[k] = d.bb_hi[k] - d.bb_lo[k];
      mid[k] = 0.5 * (d.bb_lo[k] + d.bb_hi[k]);
    }
    int axis = -1;
    for (int a = 0; a < 3 && axis < 0; ++a) {
      const int u = (a + 1) % 3, v = (a + 2) % 3;
      if (std::fabs(ext[u] - ext[v]) > 1e-9 * std::max(ext[u], ext[v])) continue;
      double p[3];
      p[a] = std::min(std::max(mid[a], vlo[a]), vhi[a]);
      p[u] = d.bb_lo[u] + 0.05 * ext[u];
      p[v] = d.bb_lo[v] + 0.05 * ext[v];
      if (!r->inside(p[0], p[1], p[2])) axis = a;
    }
    if (axis < 0) return;  // not recognised: point by point
    const double radius = 0.5 * ext[(axis + 1) % 3];
    const double length = vhi[axis] - vlo[axis];
    if (two_d && axis == 2) {
      reaches_plane(d.bb_lo[2], d.bb_hi[2]);
      s.kind = core::Shape::kCircle;
      s.centre[0] = mid[0];
      s.centre[1] = mid[1];
      s.radius = radius;
      d.shape_volume = s.volume();
    } else if (two_d) {
      // a cylinder lying in the plane: its section by z = 0 is a strip
      const double zc = mid[2];
      if (radius * radius <= zc * zc)
        fail("region '" + d.region_id + "' does not reach the plane z = 0 of the 2D particles");
      const double half = std::sqrt(radius * radius - zc * zc);
      const int across = axis == 0 ? 1 : 0;
      s.kind = core::Shape::kRectangle;
      s.lo[axis] = olo[axis];
      s.hi[axis] = ohi[axis];
      s.lo[across] = mid[across] - half;
      s.hi[across] = mid[across] + half;
      d.shape_volume = length * 2.0 * half;
    } else {
      s.kind = core::Shape::kCylinder;
      s.axis = axis;
      for (int k = 0; k < 3; ++k) s.centre[k] = mid[k];
      s.radius = radius;
      s.lo[axis] = olo[axis];
      s.hi[axis] = ohi[axis];
      d.shape_volume = M_PI * radius * radius * length;
    }
    d.known_shape = true;
  }
  if (!d.known_shape) return;
  switch (s.kind) {
    case core::Shape::kCircle:
    case core::Shape::kBall:
      for (int k = 0; k < (s.kind == core::Shape::kCircle ? 2 : 3); ++k)
        inside_box(k, s.centre[k] - s.radius, s.centre[k] + s.radius);
      break;
    case core::Shape::kCylinder:
      for (int k = 0; k < 3; ++k)
        if (k != s.axis) inside_box(k, s.centre[k] - s.radius, s.centre[k] + s.radius);
      break;
    case core::Shape::kRectangle:
      if (style == "cylinder")  // lying in the plane: the strip across its axis is not clipped
        for (int k = 0; k < 2; ++k) inside_box(k, s.lo[k], s.hi[k]);
      break;
    default:
      break;
  }
  if (!(d.shape_volume > 0.0))
    fail("region '" + d.region_id + "' has volume " + number_text(d.shape_volume) + " inside the box (must be > 0)");
}

/* ---------------------------------------------------------------------- */

void FixStressRegion::setup(int) {
  if (update->ntimestep == next_sample_) sample();
}

void FixStressRegion::post_force(int) {
  if (update->ntimestep == next_sample_) sample();
}

// The region's own test, after the bounding-box filter in the region's frame
// (p - shift: the same subtraction as the region's inverse transform, so the
// filter never rejects a point the region would hold).
bool FixStressRegion::point_in(const Domain &d, const double *p) const {
  if (d.prefilter && !reference_)
    for (int k = 0; k < 3; ++k) {
      const double q = p[k] - d.shift[k];
      if (q < d.bb_lo[k] || q > d.bb_hi[k]) return false;
    }
  return d.region->match(p[0], p[1], p[2]);
}

// Whether the point p (a centre) is within `margin` of domain d: of its
// bounding box, and of the circle or ball itself for a round domain (region
// frame).  Always true for a domain without a bounding box, and in the
// reference computation.
bool FixStressRegion::near_domain(const Domain &d, const double *p, double margin) const {
  if (!d.prefilter || reference_) return true;
  const int dim = domain->dimension;
  const double q[3] = {p[0] - d.shift[0], p[1] - d.shift[1], p[2] - d.shift[2]};
  for (int c = 0; c < dim; ++c)
    if (q[c] < d.bb_lo[c] - margin || q[c] > d.bb_hi[c] + margin) return false;
  if (d.known_shape && (d.shape.kind == core::Shape::kCircle || d.shape.kind == core::Shape::kBall)) {
    double r2 = 0.0;
    for (int c = 0; c < dim; ++c) r2 += (q[c] - d.shape.centre[c]) * (q[c] - d.shape.centre[c]);
    return r2 <= (d.shape.radius + margin) * (d.shape.radius + margin);
  }
  return true;
}

// A region that translates: its current displacement (one match() makes the
// region evaluate its move variables for this step, if nothing has yet, so
// every later test uses the same values) and its geometry there.
void FixStressRegion::follow(Domain &d) {
  Region *r = d.region;
  r->match(0.0, 0.0, 0.0);
  soilbag::region_displacement(r, d.shift);
  classify(d);
}

void FixStressRegion::sample() {
  const int nd = static_cast<int>(domains_.size());
  for (Domain &d : domains_) {
    // A translating region evaluates its move variables at its first test of a
    // step (LIGGGHTS 3.8), which follow() makes; prematch() would evaluate them
    // once more.  In a setup it runs anyway: a variable may have changed
    // between runs at the same step.  (LAMMPS evaluates them in prematch().)
    if (!d.moves || !soilbag::kRegionMatchEvaluatesMotion || d.region->varshape || update->setupflag || reference_)
      d.region->prematch();
    if (d.moves) follow(d);
    d.sums.clear();
    if (d.volume_var_index >= 0) {
      d.volume = input->variable->compute_equal(d.volume_var_index);
      if (!std::isfinite(d.volume))
        fail("variable '" + d.volume_var + "' for the volume of region '" + d.region_id + "' gives " +
             number_text(d.volume) + " at step " + soilbag::StyleArgs(lmp, "Fix", "stress/region", id).step_text() +
             " (must be a finite number > 0)");
      if (!(d.volume > 0.0))
        fail("variable '" + d.volume_var + "' for the volume of region '" + d.region_id + "' gives " +
             number_text(d.volume) + ", must be > 0");
    } else {
      d.volume = d.volume_given > 0.0 ? d.volume_given : d.shape_volume;
    }
  }

  // Membership of every centre this rank sees (owned and ghost), once per
  // sample, with the cheap geometric filter first: bit k of near_ says the
  // centre is within m = 2 r_max of domain k (region frame; all bits for a
  // domain without a filter).  Only such atoms can have a contact, a contact
  // point or a part of their disk in the domain: the passes below skip the
  // others, so their work grows with the atoms near the domains.
  const int nall = atom->nlocal + atom->nghost;
  if (static_cast<int>(inside_.size()) < nall) inside_.resize(nall);
  if (static_cast<int>(near_.size()) < nall) near_.resize(nall);
  double **x = atom->x;
  const double *radius = atom->radius;
  const int *mask = atom->mask;
  // Rule particles also counts contacts with particles outside the group: those
  // get the near bits (so the pair pass visits their neighbour lists; the margin
  // then covers their radii too) but never an inside bit (particle_pass skips them).
  const bool any_partner = rule_ == core::StraddleRule::kParticleHalves;
  double rmax = 0.0;
  for (int i = 0; i < nall; ++i)
    if (any_partner || (mask[i] & groupbit)) rmax = std::max(rmax, radius[i]);
  const double m = 2.0 * rmax * std::max(1.0, soilbag::contact_distance_factor(lmp));
  for (int i = 0; i < nall; ++i) {
    std::uint64_t bits = 0, close = 0;
    const bool member = mask[i] & groupbit;
    if (member || any_partner) {
      for (int k = 0; k < nd; ++k) {
        if (!near_domain(domains_[k], x[i], m)) continue;
        close |= std::uint64_t(1) << k;
        if (member && point_in(domains_[k], x[i])) bits |= std::uint64_t(1) << k;
      }
    }
    inside_[i] = bits;
    near_[i] = close;
  }

  particle_pass();
  if (use_pair_) pair_pass();
  source_pass();

  // One reduction for all domains.
  const int ns = core::StressSums::kSize;
  reduce_.resize(2 * nd * ns);
  double *local = reduce_.data(), *total = local + nd * ns;
  for (int k = 0; k < nd; ++k) std::copy(domains_[k].sums.v, domains_[k].sums.v + ns, local + k * ns);
  MPI_Allreduce(local, total, nd * ns, MPI_DOUBLE, MPI_SUM, world);
  for (int k = 0; k < nd; ++k) {
    Domain &d = domains_[k];
    std::copy(total + k * ns, total + (k + 1) * ns, d.sums.v);
    d.window.add(core::normalise(d.sums, d.volume, rule_));
  }

  if (update->ntimestep == next_output_) {
    for (int k = 0; k < nd; ++k) {
      core::derive(domains_[k].window.mean(), domain->dimension, &output_[k * ncols_]);
      domains_[k].window.clear();
    }
    schedule(update->ntimestep + 1);
  } else {
    next_sample_ += sample_every_;
  }
}

// One extra force loop of the pair style, without applying forces or
// touching the contact history (see the file header).  When every domain has
// a bounding box, the loop runs over the owned atoms within 2 r_max of one
// (of the circle itself for a round domain: near_): the others hold no
// contact with a centre or a contact point inside.  The subset keeps the
// list's order, so the contacts counted come in the same order as in the
// full loop (the sums are the same to the last bit).
void FixStressRegion::pair_pass() {
  NeighList *list = pair_->list();
  int *const all = list->ilist;
  const int inum = list->inum;
  bool subset = !reference_;
  for (const Domain &d : domains_) subset = subset && d.prefilter;
  if (subset) {
    subset_.clear();
    for (int ii = 0; ii < inum; ++ii)
      if (near_[all[ii]]) subset_.push_back(all[ii]);
    subset = static_cast<int>(subset_.size()) < inum;
  }
  if (subset) pair_->run(subset_.data(), static_cast<int>(subset_.size()), this);
  else pair_->run(all, inum, this);
}

void FixStressRegion::add_pair_contact(int i, int j, double fx, double fy, double fz) {
  const int nlocal = atom->nlocal;
  // With newton off a contact with a ghost is computed by both ranks: the one
  // owning the atom of lower tag counts it.
  if (j >= nlocal && !force->newton_pair && atom->tag[i] > atom->tag[j]) return;
  const int *mask = atom->mask;
  // rule particles: a contact of a group particle with any other (its inside bits
  // are zero: only the group particle's half-branch counts); else both in the group
  if (rule_ == core::StraddleRule::kParticleHalves) {
    if (!(mask[i] & groupbit) && !(mask[j] & groupbit)) return;
  } else if (!(mask[i] & groupbit) || !(mask[j] & groupbit)) {
    return;
  }
  // domains that may count it: a centre inside, or (contact point within r_i
  // of x_i) x_i near the domain
  const bool need_c = rule_ == core::StraddleRule::kContactPoint;
  const std::uint64_t bi = inside_[i], bj = inside_[j], cand = bi | bj | (need_c ? near_[i] : 0);
  if (!cand) return;
  const double *xi = atom->x[i], *xj = atom->x[j];
  const double ri = atom->radius[i], rj = atom->radius[j];
  const double d[3] = {xi[0] - xj[0], xi[1] - xj[1], xi[2] - xj[2]};
  const double dist = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  // Contact point in the middle of the overlap, where both engines apply the
  // tangential force (lever arm r_i - delta/2).
  const double arm = dist > 0.0 ? (ri - 0.5 * (ri + rj - dist)) / dist : 0.0;
  const double xc[3] = {xi[0] - arm * d[0], xi[1] - arm * d[1], xi[2] - arm * d[2]};
  const double f[3] = {fx, fy, fz};
  const std::uint64_t near_i = near_[i];
  for (size_t k = 0; k < domains_.size(); ++k) {
    if (!((cand >> k) & 1u)) continue;
    Domain &dom = domains_[k];
    core::Membership m;
    m.a = (bi >> k) & 1u;
    m.b = (bj >> k) & 1u;
    m.c = need_c && ((near_i >> k) & 1u) && point_in(dom, xc);
    if (!m.a && !m.b && !m.c) continue;
    core::add_interaction(dom.sums, rule_, core::InteractionType::kContact, m, xi, xj, xc, f);
  }
}

void FixStressRegion::source_pass() {
  const int nall = atom->nlocal + atom->nghost;
  const int *mask = atom->mask;
  for (soilbag::InteractionSource *src : sources_) {
    src->for_each_interaction([&](const soilbag::Interaction &it) {
      core::InteractionType type;
      switch (it.kind) {
        case soilbag::InteractionKind::kWallContact:
          if (!use_walls_) return;
          type = core::InteractionType::kWallContact;
          break;
        case soilbag::InteractionKind::kBond:
          if (!use_bonds_) return;
          type = core::InteractionType::kBond;
          break;
        default:
          if (!use_pair_) return;
          type = core::InteractionType::kContact;
          break;
      }
      const bool b_atom = it.b >= 0 && it.b < nall;
      if (rule_ == core::StraddleRule::kParticleHalves) {
        // any interaction of a group particle (the other end's inside bits are zero)
        if (!(mask[it.a] & groupbit) && !(b_atom && (mask[it.b] & groupbit))) return;
      } else {
        if (!(mask[it.a] & groupbit)) return;
        if (b_atom && !(mask[it.b] & groupbit)) return;
      }
      for (size_t k = 0; k < domains_.size(); ++k) {
        Domain &dom = domains_[k];
        core::Membership m;
        m.a = (inside_[it.a] >> k) & 1u;
        m.b = b_atom ? ((inside_[it.b] >> k) & 1u) : point_in(dom, it.xb);
        m.c = point_in(dom, it.xc);
        if (!m.a && !m.b && !m.c) continue;
        core::add_interaction(dom.sums, rule_, type, m, it.xa, it.xb, it.xc, it.f);
      }
    });
  }
}

// Per owned particle of the group: centre inside, full volume, part inside.
// Most (particle, domain) pairs are far apart: the bounding-box test first.
void FixStressRegion::particle_pass() {
  const int nlocal = atom->nlocal;
  const int dim = domain->dimension;
  double **x = atom->x;
  const double *radius = atom->radius;
  const int *mask = atom->mask;
  const std::uint64_t *inside = inside_.data(), *near = near_.data();
  for (size_t k = 0; k < domains_.size(); ++k) {
    Domain &d = domains_[k];
    const bool box = d.prefilter && !reference_, exact = d.known_shape && !reference_;
    const double lo0 = d.bb_lo[0], lo1 = d.bb_lo[1], lo2 = d.bb_lo[2];
    const double hi0 = d.bb_hi[0], hi1 = d.bb_hi[1], hi2 = d.bb_hi[2];
    const double s0 = d.shift[0], s1 = d.shift[1], s2 = d.shift[2];
    for (int i = 0; i < nlocal; ++i) {
      if (!((near[i] >> k) & 1u)) continue;  // (too far, or not in the group: below)
      if (!(mask[i] & groupbit)) continue;    // (rule particles: near bits of other atoms too)
      const double *p = x[i];
      const double xi[3] = {p[0] - s0, p[1] - s1, p[2] - s2};  // region frame
      const double r = radius[i];
      const bool centre = (inside[i] >> k) & 1u;
      if (!centre && box &&
          (xi[0] + r < lo0 || xi[0] - r > hi0 || xi[1] + r < lo1 || xi[1] - r > hi1 ||
           (dim == 3 && (xi[2] + r < lo2 || xi[2] - r > hi2))))
        continue;
      const double full = dim == 2 ? M_PI * r * r : 4.0 / 3.0 * M_PI * r * r * r;
      const double part =
          exact ? d.shape.particle_overlap(xi, r)
                : full * core::particle_fraction_inside(p, r, dim, [&](double px, double py, double pz) {
                    return d.region->match(px, py, pz) != 0;
                  });
      core::add_particle(d.sums, full, part, centre);
    }
  }
}

/* ---------------------------------------------------------------------- */

double FixStressRegion::compute_array(int i, int j) { return output_[i * ncols_ + j]; }

double FixStressRegion::memory_usage() {
  return static_cast<double>((inside_.capacity() + near_.capacity()) * sizeof(std::uint64_t) +
                             subset_.capacity() * sizeof(int) +
                             (output_.size() + reduce_.capacity()) * sizeof(double));
}

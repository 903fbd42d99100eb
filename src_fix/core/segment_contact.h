// Contact of a disk with the bond segments of a bag chain (2D), engine-free.
//
// The bag is a chain of disks joined by bonds.  With the segment contact each
// bond is also a surface: the convex hull of its two disks (a capsule, tapered
// if the radii differ), so a disk cannot pass between two bag particles however
// far the bond stretches.
//
// Contact law.  The capsule touches a disk P with the linear law of the pair
// contacts: LIGGGHTS 3.8's `pair_style gran model hooke/stiffness tangential
// history` (its defaults: tangential_damping on, absolute_damping off,
// limitForce off) or LAMMPS' `pair_style granular` with hooke, damping
// mass_velocity and tangential linear_history, each in its engine's arithmetic
// (Arithmetic below; the history's update differs in the details listed there):
//   F_n = k_n delta - gamma_n m_eff v_n  (may be negative, as in the pair style)
//   xi  = P(xi + v_t dt);  F_t = -k_t xi, capped at mu |F_n| (xi rescaled),
//         else minus the tangential dashpot gamma_t m_eff v_t
// evaluated against a virtual disk at the capsule's nearest axis point
// c(s) = (1-s) A + s B with radius r(s) = (1-s) r_A + s r_B, velocity and spin
// interpolated the same way, mass 1/m_c = (1-s)^2/m_A + s^2/m_B.  The force and
// torque on the virtual disk go to A and B by the lever rule, (1-s) and s: the
// transpose of the velocity interpolation, so the contact does no spurious work
// and conserves momentum and angular momentum.  With s clamped at an end the
// virtual disk is that bag particle itself (bit for bit).
//
// Rule at the nodes (nothing counted twice).  The pair style already gives P
// its contacts with the bag particles A, B (the capsule's end caps).  Each
// touching (P, segment AB) pair adds
//     w [ C(P, capsule AB) - C(P, A) - C(P, B) ]
// with C the contact law above (C(P, A) a replica of the pair style's contact,
// with its own tangential history).  Summed over the chain with the pair
// contacts this is inclusion-exclusion over the union of the capsules:
//     sum over segments C(P, capsule) - sum over shared nodes C(P, node),
// because two neighbouring capsules overlap in their common node's disk.  For a
// straight chain the total equals the contact with one infinite capsule, so the
// force on a disk sliding along the chain does not change at the nodes; at a
// convex corner only the node acts; everywhere the total is a sum of functions
// continuous in the positions (the normal part is the gradient of the C1
// potential sum 1/2 k_n delta^2 over the same terms), hence continuous.
// w = 1 for a particle that is not in a chain; w = 1/2 for a particle of
// another chain whose own segments touch this chain too (bag on bag: each
// chain's particles touch the other's membrane, half each, so two straight
// chains pressed together carry k_n delta per particle, as two aligned rows of
// particles do, whatever their offset).
#ifndef SOILBAG_CORE_SEGMENT_CONTACT_H
#define SOILBAG_CORE_SEGMENT_CONTACT_H

#include <cmath>

#include "timestep.h"

namespace soilbag {
namespace core {

/// Whose arithmetic a contact follows: the node terms replicate the pair
/// style's own contacts, so they follow its engine step by step.
///   kLiggghts  LIGGGHTS 3.8 pair_style gran model hooke/stiffness tangential
///              history: slip velocity with the contact radii r - delta/2, the
///              spring incremented, then projected onto the tangent plane
///   kLammps    LAMMPS (29 Sep 2021) pair_style granular, hooke + damping
///              mass_velocity + tangential linear_history: slip velocity with
///              the radii r, the spring turned onto the tangent plane at its old
///              magnitude (when its normal part is above 1e-10 of the Coulomb
///              limit), then incremented; the Coulomb limit on the spring plus
///              the dashpot, which keeps acting while it slides
enum class Arithmetic { kLiggghts, kLammps };

/// Linear contact law of one type pair (per metre of thickness in 2D).
struct GranularLaw {
  double kn = 0.0;      ///< normal stiffness (N/m)
  double kt = 0.0;      ///< tangential stiffness (N/m)
  double mu = 0.0;      ///< Coulomb friction coefficient
  double gamman = 0.0;  ///< normal damping per unit effective mass (1/s): c_n = gamman m_eff
  double gammat = 0.0;  ///< tangential damping per unit effective mass (1/s)
  Arithmetic arithmetic = Arithmetic::kLiggghts;
  /// kLammps: the tangential dashpot as LAMMPS holds it, a ratio of the normal
  /// one (gammat = x_gammat gamman; c_t = x_gammat (gamman m_eff), in that order)
  double x_gammat = 0.0;
  bool has_history() const { return kt > 0.0; }
};

/// A disk (2D: in-plane position and velocity, spin about z).
struct Disk2D {
  double x = 0, y = 0, vx = 0, vy = 0, w = 0, r = 0, m = 0;
};

/// One two-disk contact (i = P, j the other disk).
struct DiskContact2D {
  bool touching = false;
  double delta = 0.0;          ///< overlap r_i + r_j - |x_i - x_j|
  double nx = 0.0, ny = 0.0;   ///< unit normal from j to i
  double fn = 0.0;             ///< normal force (positive: repulsive)
  double fx = 0.0, fy = 0.0;   ///< total force on i (j gets minus it)
  double ti = 0.0, tj = 0.0;   ///< torques (z) on i and j
  double xc = 0.0, yc = 0.0;   ///< contact point (middle of the overlap)
  double energy = 0.0;         ///< elastic energy k_n delta^2/2 + k_t |xi|^2/2
  bool sliding = false;
};

/// The pair style's linear contact of two disks (law.arithmetic: LIGGGHTS'
/// hooke/stiffness + tangential history or LAMMPS' granular hooke +
/// linear_history), step by step as the pair style evaluates it.  `shear` (2 components) is the tangential
/// history; with `update_history` false (a setup) it is used, not advanced.
/// Not touching: zeroes the history and returns false.
bool disk_contact_2d(const GranularLaw &law, const Disk2D &i, const Disk2D &j, double dt, bool update_history,
                     double *shear, DiskContact2D &out);

/// Nearest point of the capsule axis (the tapered capsule: convex hull of the
/// disks (A, ra) and (B, rb)) to the point P: parameter s in [0, 1], axis
/// point c(s), radius r(s) there, distance from P to the hull's surface
/// `gap` = |P - c| - r(s) (negative inside).  Exact for ra != rb too.
struct CapsulePoint {
  double s = 0.0, cx = 0.0, cy = 0.0, rc = 0.0, gap = 0.0;
  double ex = 0.0, ey = 0.0, dist = 0.0;  ///< P - c and its length
  int end = -1;  ///< 0: clamped at A, 1: clamped at B, -1: interior
};
CapsulePoint capsule_nearest(double px, double py, double ax, double ay, double bx, double by, double ra, double rb);

/// Distance from point P to the segment AB (for the candidate search).
double segment_distance(double px, double py, double ax, double ay, double bx, double by);

/// History of one (particle, segment) contact: the capsule's, then the two
/// node replicas' tangential springs (2 components each).
constexpr int kSegmentHistory = 6;

/// What one (P, segment AB) pair adds (the weight w already applied to the net
/// forces, torques and energy; the three terms' own forces on P unweighted).
/// Compact: the fix keeps one per touching pair as its last result.
struct SegmentContact2D {
  bool touching;              ///< P overlaps the capsule (nothing below is set otherwise)
  bool touch_a, touch_b;      ///< P overlaps the disks A, B (the pair style's contacts)
  bool sliding;               ///< the capsule term slides (Coulomb limit)
  double s;                   ///< parameter of the nearest axis point
  double rc;                  ///< capsule radius there
  double overlap;             ///< of P with the capsule
  double xc[2];               ///< contact point (middle of the overlap)
  double fcap[2];             ///< capsule term: force on P
  double fna[2], fnb[2];      ///< node terms C(P, A), C(P, B): forces on P (the pair style's)
  double fp[2], fa[2], fb[2]; ///< net forces on P, A, B
  double tp, ta, tb;          ///< net torques
  double energy;              ///< w (E_cap - E_A - E_B)
};

/// Evaluates w [C(P, capsule AB) - C(P, A) - C(P, B)].  `hist` has
/// kSegmentHistory entries (null: a law without tangential spring); when P
/// does not touch the capsule it is zeroed.
bool segment_contact_2d(const GranularLaw &law, const Disk2D &p, const Disk2D &a, const Disk2D &b, double weight,
                        double dt, bool update_history, double *hist, SegmentContact2D &out);

/// segment_contact_2d for the common case, fast: a purely elastic normal law
/// (kt = gammat = gamman = 0, the paper's bag contacts: no history, no
/// velocities) and a capsule of equal end radii r, from raw coordinates, with
/// inv_l2 = 1 / |B - A|^2 (0 if A = B) computed once per bond.  The same
/// arithmetic in the same order, so the results equal segment_contact_2d's
/// (tested); the torques are zero.
inline double segment_inv_l2(double ax, double ay, double bx, double by) {
  const double dx = bx - ax, dy = by - ay, l2 = dx * dx + dy * dy;
  return l2 > 0.0 ? 1.0 / l2 : 0.0;
}

inline bool segment_contact_elastic_2d(double kn, double w, double px, double py, double rp, double ax, double ay,
                                       double bx, double by, double r, double inv_l2, SegmentContact2D &out) {
  const double dx = bx - ax, dy = by - ay;
  const double ux = px - ax, uy = py - ay;
  double s = (ux * dx + uy * dy) * inv_l2;
  double cx, cy;
  int end;
  if (s <= 0.0) {
    s = 0.0, end = 0, cx = ax, cy = ay;
  } else if (s >= 1.0) {
    s = 1.0, end = 1, cx = bx, cy = by;
  } else {
    end = -1, cx = ax + s * dx, cy = ay + s * dy;
  }
  (void)end;
  const double ex = px - cx, ey = py - cy;
  const double rsq = ex * ex + ey * ey;
  const double radsum = rp + r;
  out.touching = false;
  if (!(rsq < radsum * radsum)) return false;  // the pair style's test
  const double dist = std::sqrt(rsq);
  const double rinv = 1.0 / dist;
  const double enx = ex * rinv, eny = ey * rinv;
  const double delta = radsum - dist;
  const double fn = kn * delta - 0.0;
  const double cfx = fn * enx, cfy = fn * eny;
  double nax = 0.0, nay = 0.0, nbx = 0.0, nby = 0.0, ea = 0.0, eb = 0.0;
  {
    const double qx = px - ax, qy = py - ay, q2 = qx * qx + qy * qy;
    out.touch_a = q2 < radsum * radsum;
    if (out.touch_a) {
      const double qr = std::sqrt(q2), qinv = 1.0 / qr, d = radsum - qr, f = kn * d - 0.0;
      nax = f * (qx * qinv), nay = f * (qy * qinv), ea = 0.5 * kn * d * d;
    }
  }
  {
    const double qx = px - bx, qy = py - by, q2 = qx * qx + qy * qy;
    out.touch_b = q2 < radsum * radsum;
    if (out.touch_b) {
      const double qr = std::sqrt(q2), qinv = 1.0 / qr, d = radsum - qr, f = kn * d - 0.0;
      nbx = f * (qx * qinv), nby = f * (qy * qinv), eb = 0.5 * kn * d * d;
    }
  }
  const double s1 = 1.0 - s, cri = rp - 0.5 * delta;
  out.touching = true;
  out.sliding = false;
  out.s = s;
  out.rc = r;
  out.overlap = delta;
  out.xc[0] = px - cri * enx;
  out.xc[1] = py - cri * eny;
  out.fcap[0] = cfx, out.fcap[1] = cfy;
  out.fna[0] = nax, out.fna[1] = nay;
  out.fnb[0] = nbx, out.fnb[1] = nby;
  out.fp[0] = w * (cfx - nax - nbx);
  out.fp[1] = w * (cfy - nay - nby);
  out.fa[0] = w * (nax - s1 * cfx);
  out.fa[1] = w * (nay - s1 * cfy);
  out.fb[0] = w * (nbx - s * cfx);
  out.fb[1] = w * (nby - s * cfy);
  out.tp = out.ta = out.tb = 0.0;
  out.energy = w * (0.5 * kn * delta * delta - ea - eb);
  return true;
}

/// Critical time step: adds one capsule contact to the rows of body `which`
/// (0: the particle P, 1: A, 2: B).  `k` (and `c`, the dashpots, or null) are
/// the blocks of the two-body link between P (side A of link_blocks) and the
/// virtual disk at parameter s (side B); the virtual disk's displacement and
/// rotation are (1-s) times A's plus s times B's, so the link's blocks reach A
/// and B scaled by (1-s) and s (K = J^T K_link J).  mass[], inertia[]: of P,
/// A, B.  The node terms subtracted by the rule are negative springs: leaving
/// them out keeps the bound safe (K <= K_caps in the Loewner order).
void add_segment_rows(ParticleRows &rows, int which, const LinkBlocks &k, const LinkBlocks *c, double s,
                      const double mass[3], const double inertia[3], const SpringRef &ref);

}  // namespace core
}  // namespace soilbag

#endif

// Contact of a disk with the bond segments of a bag chain (2D), engine-free.
//
// The bag is a chain of disks joined by bonds.  With the segment contact each
// bond is also a surface: the convex hull of its two disks (a capsule, tapered
// if the radii differ), so a disk cannot pass between two bag particles however
// far the bond stretches.
//
// Contact law.  The capsule touches a disk P with the linear law of LIGGGHTS
// 3.8's `pair_style gran model hooke/stiffness tangential history` (its
// defaults: tangential_damping on, absolute_damping off, limitForce off), the
// law of the pair contacts:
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

#include "timestep.h"

namespace soilbag {
namespace core {

/// LIGGGHTS hooke/stiffness parameters of one type pair (per metre of thickness in 2D).
struct GranularLaw {
  double kn = 0.0;      ///< normal stiffness (N/m)
  double kt = 0.0;      ///< tangential stiffness (N/m)
  double mu = 0.0;      ///< Coulomb friction coefficient
  double gamman = 0.0;  ///< normal damping per unit effective mass (1/s): c_n = gamman m_eff
  double gammat = 0.0;  ///< tangential damping per unit effective mass (1/s)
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

/// LIGGGHTS' hooke/stiffness + tangential history for two disks, step by step
/// as the pair style evaluates it.  `shear` (2 components) is the tangential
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
  int end = -1;  ///< 0: clamped at A, 1: clamped at B, -1: interior
};
CapsulePoint capsule_nearest(double px, double py, double ax, double ay, double bx, double by, double ra, double rb);

/// Distance from point P to the segment AB (for the candidate search).
double segment_distance(double px, double py, double ax, double ay, double bx, double by);

/// History of one (particle, segment) contact: the capsule's, then the two
/// node replicas' tangential springs (2 components each).
constexpr int kSegmentHistory = 6;

/// What one (P, segment AB) pair adds (the weight w already applied).
struct SegmentContact2D {
  bool touching = false;      ///< P overlaps the capsule
  bool touch_a = false, touch_b = false;  ///< P overlaps the disks A, B (the pair style's contacts)
  CapsulePoint at;            ///< where on the capsule
  DiskContact2D cap, node_a, node_b;  ///< the three terms, unweighted (forces on P)
  double fp[2] = {0, 0}, fa[2] = {0, 0}, fb[2] = {0, 0};  ///< net forces on P, A, B
  double tp = 0.0, ta = 0.0, tb = 0.0;                    ///< net torques
  double energy = 0.0;        ///< w (E_cap - E_A - E_B)
};

/// Evaluates w [C(P, capsule AB) - C(P, A) - C(P, B)].  `hist` has
/// kSegmentHistory entries (ignored when the law has no tangential spring);
/// when P does not touch the capsule it is zeroed.
bool segment_contact_2d(const GranularLaw &law, const Disk2D &p, const Disk2D &a, const Disk2D &b, double weight,
                        double dt, bool update_history, double *hist, SegmentContact2D &out);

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

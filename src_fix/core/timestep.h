// Critical time step of velocity Verlet for linear springs, engine-free.
//
// One estimate shared by every style (contacts, walls, bonds in translation and
// rotation), so a scene has one time-step check.  For a linear system
// M x'' = -K x the scheme is stable while omega_max dt < 2 (with viscous
// damping ratio beta: omega dt < 2 (sqrt(1 + beta^2) - beta)).  omega_max^2 is
// the largest eigenvalue of M^-1/2 K M^-1/2; Gershgorin's theorem bounds it by
// the largest mass-scaled row sum, which each DOF can accumulate locally:
//     omega_max^2 <= max_i  sum_s k_s (1/m_i + 1/sqrt(m_i m_s))
// over the springs s acting on DOF i (m_s: the "mass" at the spring's other end,
// infinite for a fixed support such as a wall).  For rotations use moments of
// inertia and rotational stiffnesses.  The bound is never below the true
// omega_max, so the time step it gives is always safe; for one spring to a
// fixed support it is exact, for two equal masses it is exact, for a long
// uniform chain it is exact (2 sqrt(k/m)).
// Springs that couple several DOFs of one body (a bond's shear spring acts at
// the bond centre, so it couples translation and rotation) use the block form
// (Feingold-Varga): with one mass per block of DOFs,
//     omega_max^2 <= max_i  sum_j |K_ij| / sqrt(m_i m_j)
// with |K_ij| the spectral norm of the stiffness block between blocks i and j
// (the diagonal block included, j = i); DofRow::add_block adds one such term.
#ifndef SOILBAG_CORE_TIMESTEP_H
#define SOILBAG_CORE_TIMESTEP_H

#include <limits>
#include <string>
#include <vector>

namespace soilbag {
namespace core {

constexpr double kInfiniteMass = std::numeric_limits<double>::infinity();

/// Gershgorin row of one degree of freedom.
struct DofRow {
  double mass;        ///< mass (translation) or moment of inertia (rotation)
  double sum = 0.0;   ///< sum_s k_s (1/m + 1/sqrt(m m_s))

  explicit DofRow(double m) : mass(m) {}
  /// A spring of stiffness k to a DOF of mass `other` (kInfiniteMass: a fixed support).
  void add_spring(double k, double other);
  /// One block of this DOF's row of the stiffness matrix, by its norm |K_ij|,
  /// coupling to a DOF of mass `other` (this DOF's own mass for the diagonal block).
  void add_block(double norm, double other);
  /// Upper bound on omega^2 of every mode this DOF takes part in.
  double omega2_bound() const { return sum; }
};

/// Stiffness (or dashpot) blocks of a link between two bodies A and B, by
/// their spectral norms, in the degrees of freedom u (translation) and theta
/// (rotation) of A and B: a normal spring kn along the line of centres, a shear
/// spring ks acting at a point at lever arms la, lb from the two centres, a
/// bending spring kb and a twisting spring kw on the relative rotation:
///   |K_uAuA| = |K_uBuB| = |K_uAuB| = max(kn, ks)
///   |K_uA thA| = |K_uB thA| = ks lA,    |K_uA thB| = |K_uB thB| = ks lB
///   |K_thA thA| = max(ks lA^2 + kb, kw),  |K_thB thB| likewise with lB
///   |K_thA thB| = max(|ks lA lB - kb|, kw)
/// A parallel bond is (kn A, ks A, kn I, ks J) at the bond centre; a granular
/// contact is (kn, kt, 0, 0) at the contact point; a wall contact is a link to a
/// body of infinite mass.  The norms do not depend on the link's orientation,
/// so an estimate holds for every orientation a scene takes.
struct LinkBlocks {
  double uu = 0.0, u_tha = 0.0, u_thb = 0.0, tha_tha = 0.0, thb_thb = 0.0, tha_thb = 0.0;
};
LinkBlocks link_blocks(double kn, double ks, double la, double lb, double kb = 0.0, double kw = 0.0);

/// Adds one link to the rows of one of its bodies: A (side_b false) or B; the
/// other body has mass m_other and moment of inertia i_other (kInfiniteMass for
/// a wall).  Used per side so that a rank adds only its owned particles' rows.
void add_link_side(const LinkBlocks &b, bool side_b, DofRow &u, DofRow &th, double m_other, double i_other);

/// Adds one link to both bodies' rows: translation ua, ub and rotation tha, thb.
void add_link_rows(const LinkBlocks &b, DofRow &ua, DofRow &tha, DofRow &ub, DofRow &thb);

/// What a spring is, for the message that names what sets the limit.
enum class SpringKind { kNone = 0, kContact = 1, kWall = 2, kBond = 3 };

/// How many springs of each kind an estimate counted.
struct SpringCounts {
  long n[4] = {0, 0, 0, 0};
  void add(SpringKind k, long count = 1) { n[static_cast<int>(k)] += count; }
  long of(SpringKind k) const { return n[static_cast<int>(k)]; }
};

/// Which spring contributed most to a row: its kind, the style that reported it
/// (an index the caller maps to a name, -1: none), the partner atom ID (0: none).
struct SpringRef {
  SpringKind kind = SpringKind::kNone;
  int source = -1;
  long partner = 0;
};

/// All rows of one particle: stiffness and viscous damping (dashpots), in
/// translation and rotation, and the largest single contribution to each
/// stiffness row.  Every style that puts springs on the particle adds to the
/// same rows, so the bound covers the sum over all its springs.
struct ParticleRows {
  DofRow ku, kth;   ///< stiffness: translation (mass), rotation (moment of inertia)
  DofRow cu, cth;   ///< damping coefficients, same structure (Gershgorin of M^-1/2 C M^-1/2)
  double top_u = 0.0, top_th = 0.0;
  SpringRef ref_u, ref_th;

  ParticleRows(double mass, double inertia) : ku(mass), kth(inertia), cu(mass), cth(inertia) {}
  /// Adds a link (stiffness k, dashpots c or none) on side A or B of it.
  void add(const LinkBlocks &k, const LinkBlocks *c, bool side_b, double m_other, double i_other,
           const SpringRef &ref);
};

/// The largest row bounds over a set of particles (omega^2 of the stiffness,
/// gamma of the damping, both 1/s units squared and 1/s) and where they are.
struct RowsSummary {
  double omega2 = 0.0;   ///< max over rows of the stiffness bound
  int index = -1;        ///< particle of that row
  bool rotation = false; ///< the row is a rotation
  double gamma = 0.0;    ///< max over rows of the damping bound
};
RowsSummary summarize(const std::vector<ParticleRows> &rows);

/// Stability limit of velocity Verlet for a linear system whose stiffness and
/// damping bounds are omega2 and gamma (M^-1/2 K M^-1/2 <= omega2,
/// M^-1/2 C M^-1/2 <= gamma): every mode obeys omega^2 dt^2 + 2 gamma dt < 4,
/// so dt < 4 / (gamma + sqrt(gamma^2 + 4 omega2)).  With gamma = 2 beta omega
/// this equals verlet_limit(omega2, beta).  The modal argument is exact for
/// proportional damping; the scene's dashpots are not proportional, and taking
/// both bounds at their maxima is the conservative combination.
double damped_verlet_limit(double omega2, double gamma);

/// Stability limit of velocity Verlet at angular frequency omega (2/omega),
/// reduced by a viscous damping ratio beta >= 0: (2/omega)(sqrt(1+beta^2) - beta).
double verlet_limit(double omega2, double beta = 0.0);

/// Exact limit for one mass on one spring to a fixed support: 2 sqrt(m/k).
double spring_limit(double mass, double stiffness, double beta = 0.0);

/// Exact limit for two free masses joined by one spring: 2 sqrt(mu/k), mu the reduced mass.
double pair_limit(double m1, double m2, double stiffness, double beta = 0.0);

/// The running minimum over a scene's springs, remembering which one set it.
struct TimestepLimit {
  double dt = std::numeric_limits<double>::infinity();
  std::string what;   ///< e.g. "bond rotation of atoms 12-13"
  void consider(double limit, const std::string &label);
  void consider(const TimestepLimit &other) { consider(other.dt, other.what); }
};

enum class TimestepVerdict { kOk, kWarn, kUnstable };

/// dt against the limit: unstable at or above it, a warning above
/// `warn_fraction` of it (e.g. 0.5), fine below.
TimestepVerdict judge_timestep(double dt, double limit, double warn_fraction);

}  // namespace core
}  // namespace soilbag

#endif

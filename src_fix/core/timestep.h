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

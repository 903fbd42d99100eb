// Contact of a particle (disk or sphere) with a rigid plane wall, engine-free.
//
// Linear spring-dashpot normal force with no tension, tangential spring with
// Coulomb friction and a per-particle tangential history; the same law as
// LIGGGHTS' `hooke/stiffness` + `tangential history` (and PFC's linear model)
// in the limit of one body being a flat wall:
//
//   overlap    delta = r - d          (d: distance from the wall plane to the centre)
//   normal     F_n = max(0, k_n delta - c_n v_n),  c_n = 2 beta sqrt(m k_n)
//   tangential xi += v_t dt (then projected onto the wall plane),
//              F_t = -k_t xi, limited to |F_t| <= mu F_n (xi rescaled when sliding)
//   torque     T = (x_c - x) x F_t
//
// n is the unit normal from the wall into the particle's side, v_n = v_rel . n
// (negative while approaching), v_t the tangential part of the relative
// velocity of the particle's material at the contact point,
// v_rel + omega x (x_c - x).  The contact point x_c = x - l n lies at the lever
// arm l: mid-overlap (l = r - delta/2, LIGGGHTS' and PFC's rule for
// ball contacts) or on the wall plane (l = d = r - delta).
#ifndef SOILBAG_CORE_WALL_CONTACT_H
#define SOILBAG_CORE_WALL_CONTACT_H

#include <algorithm>
#include <cmath>

#include "timestep.h"

namespace soilbag {
namespace core {

/// Contact parameters of one particle type against the wall.
struct WallContactLaw {
  double kn = 0.0;    ///< normal stiffness (N/m; N/m per metre of thickness in 2D)
  double kt = 0.0;    ///< tangential stiffness (same unit)
  double mu = 0.0;    ///< Coulomb friction coefficient
  double beta = 0.0;  ///< normal viscous damping, ratio to the critical 2 sqrt(m kn)
};

enum class LeverArm { kMidOverlap = 0, kWallPlane = 1 };

/// The particle as the contact law sees it.
struct WallParticle {
  double gap_centre;     ///< distance from the wall plane to the centre, > 0 on the particle side
  double radius;
  double mass;
  const double *v_rel;   ///< particle velocity minus wall velocity (3 components)
  const double *omega;   ///< angular velocity (3 components)
};

/// What one contact gives.
struct WallContactForce {
  double overlap = 0.0;      ///< delta = r - d > 0
  double fn = 0.0;           ///< normal force magnitude (>= 0), pushes the particle along +n
  double ft[3] = {0, 0, 0};  ///< tangential force on the particle
  double torque[3] = {0, 0, 0};
  double lever = 0.0;        ///< distance from the centre to the contact point, along -n
  bool sliding = false;
};

inline double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

inline void cross3(const double *a, const double *b, double *c) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

/// Normal dashpot coefficient c_n = 2 beta sqrt(m k_n) of a particle of mass m.
inline double wall_dashpot(const WallContactLaw &law, double mass) {
  return law.beta > 0.0 ? 2.0 * law.beta * std::sqrt(mass * law.kn) : 0.0;
}

/// Lever arm from the centre to the contact point for overlap `delta`.
inline double wall_lever(double radius, double delta, LeverArm rule) {
  return rule == LeverArm::kMidOverlap ? radius - 0.5 * delta : radius - delta;
}

/// Evaluates one particle against the wall of unit normal `n`.  Returns false
/// (and zeroes the history `shear`) when the particle does not touch.  With
/// `update_history` false (a setup step) the history is used but not advanced,
/// so re-evaluating a state gives the force of the step that produced it.
inline bool wall_contact(const WallContactLaw &law, const double *n, const WallParticle &p, LeverArm rule,
                         double dt, bool update_history, double *shear, WallContactForce &out) {
  const double delta = p.radius - p.gap_centre;
  if (!(delta > 0.0)) {
    shear[0] = shear[1] = shear[2] = 0.0;
    return false;
  }
  out.overlap = delta;
  out.lever = wall_lever(p.radius, delta, rule);

  const double vn = dot3(p.v_rel, n);
  double fn = law.kn * delta;
  fn -= wall_dashpot(law, p.mass) * vn;
  out.fn = fn > 0.0 ? fn : 0.0;  // no tension: a separating dashpot does not pull

  out.sliding = false;
  out.ft[0] = out.ft[1] = out.ft[2] = 0.0;
  out.torque[0] = out.torque[1] = out.torque[2] = 0.0;
  if (!(law.kt > 0.0)) return true;

  if (update_history) {
    double wxn[3];
    cross3(p.omega, n, wxn);
    for (int k = 0; k < 3; ++k) shear[k] += (p.v_rel[k] - vn * n[k] - out.lever * wxn[k]) * dt;
    const double sn = dot3(shear, n);  // keep the history in the wall plane
    for (int k = 0; k < 3; ++k) shear[k] -= sn * n[k];
  }
  for (int k = 0; k < 3; ++k) out.ft[k] = -law.kt * shear[k];
  const double ft_mag = std::sqrt(dot3(out.ft, out.ft));
  const double limit = law.mu * out.fn;
  if (ft_mag > limit) {
    const double ratio = limit / ft_mag;
    for (int k = 0; k < 3; ++k) out.ft[k] *= ratio;
    if (update_history)
      for (int k = 0; k < 3; ++k) shear[k] = -out.ft[k] / law.kt;
    out.sliding = true;
  }
  double nxf[3];
  cross3(n, out.ft, nxf);
  for (int k = 0; k < 3; ++k) out.torque[k] = -out.lever * nxf[k];
  return true;
}

/// Velocity Verlet limit of one wall contact (a spring to a fixed support),
/// through the shared estimate of timestep.h: the normal spring on the mass m
/// (with its damping ratio) and the tangential spring on the effective mass of
/// a slip at the contact point, 1/m_eff = 1/m + r^2/I = (1 + 1/f)/m for the
/// moment of inertia I = f m r^2 (f = 1/2 disk, 2/5 sphere; lever arm <= r).
inline double wall_contact_timestep(const WallContactLaw &law, double mass, double inertia_factor) {
  const double normal = spring_limit(mass, law.kn, law.beta);
  const double tangential = spring_limit(mass / (1.0 + 1.0 / inertia_factor), law.kt);
  return std::min(normal, tangential);
}

}  // namespace core
}  // namespace soilbag

#endif

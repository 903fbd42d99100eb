// Energy bookkeeping of one linear granular contact, engine-free.
//
// The law is LIGGGHTS 3.8's `pair_style gran model hooke/stiffness tangential
// history` (limitForce off), step by step as the pair style evaluates it:
//
//   normal      F_n = k_n delta - c_n v_n                (v_n < 0 approaching)
//   tangential  xi = P(xi_old + v_t dt)                   P: projection onto the contact plane
//               F_t = -k_t xi, and if k_t |xi| > mu |F_n|: xi scaled to |xi| = mu |F_n| / k_t
//               (Coulomb sliding); else a tangential dashpot -c_t v_t
//
// with v_n and v_t the normal and tangential relative velocities at the contact
// (v_t includes the rotations, lever arms r - delta/2) at the half step where
// the forces are computed.  Elastic energy of the contact: k_n delta^2 / 2 +
// k_t |xi|^2 / 2.  Dissipated in one step of length dt:
//
//   viscous     c_n v_n^2 dt (+ c_t |v_t|^2 dt while sticking)
//   tangential  the work the tangential spring force takes from the relative
//               motion, by the trapezoidal rule of velocity Verlet
//               (k_t/2)(xi_old + xi_new) . v_t dt, minus the increase of its
//               stored energy (k_t/2)(|xi_new|^2 - |xi_old|^2).  Zero while the
//               contact sticks (and the contact plane does not turn); mu |F_n|
//               times the slip while it slides; it also books what the
//               projection P removes when the contact plane turns.
//
// Booked this way, E_kin + sum(E_elastic) + dissipated is conserved by the
// integrator to O(dt^2) per step for these forces: the trapezoidal work of a
// linear spring force equals its energy change exactly.
#ifndef SOILBAG_CORE_CONTACT_ENERGY_H
#define SOILBAG_CORE_CONTACT_ENERGY_H

#include <cmath>

namespace soilbag {
namespace core {

/// One type pair's linear contact law (per metre of thickness in 2D).
struct LinearContactLaw {
  double kn = 0.0;   ///< normal stiffness (N/m)
  double kt = 0.0;   ///< tangential stiffness (N/m); 0: no tangential force
  double cn = 0.0;   ///< normal dashpot coefficient (N s/m), already times m_eff if the law is per mass
  double ct = 0.0;   ///< tangential dashpot coefficient (N s/m)
  double mu = 0.0;   ///< Coulomb friction coefficient
};

/// What one force evaluation of a touching contact does, energy-wise.
struct ContactStepEnergy {
  double fn = 0.0;           ///< normal force k_n delta - c_n v_n (N)
  double xi[3] = {0, 0, 0};  ///< tangential spring after the step (m)
  double viscous = 0.0;      ///< energy taken by the dashpots in the step (J)
  double tangential = 0.0;   ///< energy taken by sliding and by the plane's turn (J)
  bool sliding = false;
};

inline double contact_elastic_energy(const LinearContactLaw &law, double delta, const double *xi) {
  return 0.5 * law.kn * delta * delta + 0.5 * law.kt * (xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
}

/// One step of a touching contact (delta > 0): `en` the unit normal, `vn` the
/// normal relative velocity, `vt` the tangential relative velocity at the
/// contact point, `xi_old` the tangential spring before the step.  With
/// `update_history` false (a setup evaluation) the spring is not advanced and
/// nothing is dissipated.
inline ContactStepEnergy linear_contact_step(const LinearContactLaw &law, double delta, double vn, const double *vt,
                                             const double *en, const double *xi_old, double dt,
                                             bool update_history) {
  ContactStepEnergy out;
  out.fn = law.kn * delta - law.cn * vn;
  for (int k = 0; k < 3; ++k) out.xi[k] = xi_old[k];
  if (!update_history) return out;
  out.viscous = law.cn * vn * vn * dt;
  if (!(law.kt > 0.0)) {
    // LIGGGHTS still advances the history (it carries no force without k_t)
    for (int k = 0; k < 3; ++k) out.xi[k] += vt[k] * dt;
    const double s = out.xi[0] * en[0] + out.xi[1] * en[1] + out.xi[2] * en[2];
    for (int k = 0; k < 3; ++k) out.xi[k] -= s * en[k];
    out.viscous += law.ct * (vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2]) * dt;
    return out;
  }
  double du[3];
  for (int k = 0; k < 3; ++k) {
    du[k] = vt[k] * dt;
    out.xi[k] += du[k];
  }
  const double s = out.xi[0] * en[0] + out.xi[1] * en[1] + out.xi[2] * en[2];
  for (int k = 0; k < 3; ++k) out.xi[k] -= s * en[k];
  const double mag = std::sqrt(out.xi[0] * out.xi[0] + out.xi[1] * out.xi[1] + out.xi[2] * out.xi[2]);
  const double limit = law.mu * std::fabs(out.fn);
  if (law.kt * mag > limit) {
    if (mag != 0.0) {
      const double ratio = limit / (law.kt * mag);
      for (int k = 0; k < 3; ++k) out.xi[k] *= ratio;
    }
    out.sliding = true;
  } else {
    out.viscous += law.ct * (vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2]) * dt;
  }
  double work = 0.0, e_new = 0.0, e_old = 0.0;
  for (int k = 0; k < 3; ++k) {
    work += (xi_old[k] + out.xi[k]) * du[k];
    e_new += out.xi[k] * out.xi[k];
    e_old += xi_old[k] * xi_old[k];
  }
  out.tangential = 0.5 * law.kt * (work - (e_new - e_old));
  return out;
}

}  // namespace core
}  // namespace soilbag

#endif

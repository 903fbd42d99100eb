// Local non-viscous damping (Cundall 1987; PFC's "local damping"), engine-free.
//
// Per degree of freedom k the damping force is
//     F_d,k = -alpha |F_k| sign(v_k),   sign(0) = 0,
// with F_k the total unbalanced force (or torque) on the DOF and v_k its velocity
// (or angular velocity).  For alpha in [0, 1) it never reverses the force and
// always removes energy (F_d,k v_k <= 0).  This is LAMMPS' `fix damping/cundall`
// rule, written there as -gamma F_k sign(F_k v_k), which is the same function.
#ifndef SOILBAG_CORE_CUNDALL_DAMPING_H
#define SOILBAG_CORE_CUNDALL_DAMPING_H

#include <cmath>

namespace soilbag {
namespace core {

/// sign(x) with sign(0) = 0.
inline double sign0(double x) { return static_cast<double>((x > 0.0) - (x < 0.0)); }

/// Damping force (or torque) on one DOF.
inline double cundall_damping_force(double force, double velocity, double alpha) {
  return -alpha * std::fabs(force) * sign0(velocity);
}

/// Valid damping coefficients: alpha in [0, 1).  alpha = 1 would zero the force
/// whenever it accelerates the DOF, freezing it in place against any load.
inline bool cundall_alpha_valid(double alpha) { return alpha >= 0.0 && alpha < 1.0; }

/// Running sums over the damped DOFs of one step, from which the removed energy
/// follows (damped_work): fv = sum(-F_d v), fk = sum(-F_d dv_kick), with dv_kick
/// = dt/(2m) * F_after the velocity change of one half kick.
struct DampingSums {
  double fv = 0.0;
  double fk = 0.0;
};

/// Damps one DOF in place.
inline void cundall_damp_dof(double &force, double velocity, double alpha) {
  force += cundall_damping_force(force, velocity, alpha);
}

/// Damps one DOF in place and adds its terms to `sums`.
/// `force`: total force before damping; `velocity`: the velocity when forces are
/// final (half-step velocity during a velocity Verlet step, synchronous in a
/// setup); `half_dt_over_mass`: dt/(2m), or dt/(2I) for a rotation.
inline void cundall_damp_dof(double &force, double velocity, double alpha, double half_dt_over_mass,
                             DampingSums &sums) {
  const double fd = cundall_damping_force(force, velocity, alpha);
  force += fd;
  sums.fv -= fd * velocity;
  sums.fk -= fd * half_dt_over_mass * force;
}

/// Energy the damping forces of one step remove, split by the two half kicks of
/// velocity Verlet that use them: `now` in the half kick that ends the current
/// step, `next` in the half kick that starts the following one.  Booking `next`
/// one step later makes E_kin(t_n) + E_pot(t_n) + dissipated(t_n) a conserved sum
/// to O(dt^2); booking both at once would run half a step ahead (an O(dt) lead).
struct DampedWork {
  double now = 0.0;
  double next = 0.0;
};

/// Each half kick (length dt/2) changes the velocity linearly by dv_kick, so the
/// damping force's work in it is exactly F_d * dt/2 * (mean of start and end
/// velocity).  During a step the velocity runs v -> v + dv (ending this step) and
/// v + dv -> v + 2 dv (starting the next); in a setup (`synchronous`) no half kick
/// ends, and the next one runs v -> v + dv.
inline DampedWork damped_work(const DampingSums &s, double dt, bool synchronous) {
  DampedWork w;
  if (synchronous) {
    w.next = 0.25 * dt * (2.0 * s.fv + s.fk);
  } else {
    w.now = 0.25 * dt * (2.0 * s.fv + s.fk);
    w.next = 0.25 * dt * (2.0 * s.fv + 3.0 * s.fk);
  }
  return w;
}

}  // namespace core
}  // namespace soilbag

#endif

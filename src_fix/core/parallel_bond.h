// Parallel bond between two particles (Potyondy & Cundall 2004), engine-free.
//
// A parallel bond is a bundle of elastic springs glued over a cross-section
// between two particles A and B: it carries a normal force, a shear force and a
// moment (in 3D also a twisting moment).  Cross-section (radius multiplier lambda):
//     R = lambda min(RA, RB)
//     2D, per thickness t:  A = 2 R t,  I = (2/3) R^3 t
//     3D:                   A = pi R^2, I = pi R^4 / 4, J = pi R^4 / 2
// kn, ks are stiffnesses per area (Pa/m).  Each step, with the contact-point
// relative velocity V of B with respect to A (half-step velocities, so V dt is
// the displacement increment of velocity Verlet) split into V_n n + V_s:
//     F_n = kn A (r - r0)               (tension positive; the sum of the
//                                       increments kn A dr, exact and drift-free)
//     F_s <- rotate(F_s) + ks A V_s dt  (the old shear force rotated with the bond first)
//     M   <- rotate(M)   + kn I dtheta_s + ks J dtheta_n,  dtheta = (wB - wA) dt
// F_s and M are the force and moment on A from B; B receives the opposite ones.
// Their point of action is the bond centre, the middle of the gap:
//     xc = xA + lA n,  lA = RA + g/2,  lB = RB + g/2,  g = r - RA - RB  (lA + lB = r)
// so the torques are  tau_A = lA n x F_s + M,  tau_B = lB n x F_s - M.
// Failure (maximum stresses on the bond periphery; P&C write -F_n with their
// compression-positive F_n, here F_n is tension positive):
//     sigma = F_n/A + |M_s| R / I >= sigma_c,   tau = |F_s|/A + |M_n| R / J >= tau_c
// Tension-only option: while r < r0 the bond carries nothing and forgets its
// shear force and moment (a slack fabric has no stiffness).
// Optional dashpots (ratio beta of critical for the reduced mass / inertia of
// the pair) act in parallel with each spring and are not part of the state.
//
// Potyondy, D. O., Cundall, P. A. (2004). A bonded-particle model for rock.
// Int. J. Rock Mech. Min. Sci. 41(8), 1329-1364.
#ifndef SOILBAG_CORE_PARALLEL_BOND_H
#define SOILBAG_CORE_PARALLEL_BOND_H

#include <cmath>
#include <limits>

#include "timestep.h"

namespace soilbag {
namespace core {

/// Cross-section of a bond: R, A, I and J (J = 0 in 2D, where there is no twist).
struct BondSection {
  double radius = 0.0, area = 0.0, inertia = 0.0, polar = 0.0;
};

inline BondSection bond_section_2d(double ra, double rb, double lambda, double thickness) {
  BondSection s;
  s.radius = lambda * (ra < rb ? ra : rb);
  s.area = 2.0 * s.radius * thickness;
  s.inertia = (2.0 / 3.0) * s.radius * s.radius * s.radius * thickness;
  return s;
}

BondSection bond_section_3d(double ra, double rb, double lambda);

/// Material of a bond.
struct BondLaw {
  double kn = 0.0;                                            ///< normal stiffness per area (Pa/m)
  double ks = 0.0;                                            ///< shear stiffness per area (Pa/m)
  bool tension_only = false;                                  ///< carries nothing while r < r0
  double sigma_c = std::numeric_limits<double>::infinity();  ///< tensile strength (Pa)
  double tau_c = std::numeric_limits<double>::infinity();    ///< shear strength (Pa)
  double beta = 0.0;                                          ///< dashpot ratio of critical
  bool breakable() const { return std::isfinite(sigma_c) || std::isfinite(tau_c); }
};

/// Dashpot coefficients of one bond: normal and shear (N s/m), bending and twist (N m s/rad).
struct BondDashpots {
  double normal = 0.0, shear = 0.0, bend = 0.0, twist = 0.0;
};

/// 2 beta sqrt(mu k) per spring, mu the reduced mass (or inertia) of the pair.
BondDashpots bond_dashpots(const BondLaw &law, const BondSection &s, double ma, double mb, double ia,
                           double ib);

/// Lever arms from the centres of A and B to the bond centre (middle of the gap).
inline void bond_lever_arms(double r, double ra, double rb, double &la, double &lb) {
  const double half_gap = 0.5 * (r - ra - rb);
  la = ra + half_gap;
  lb = rb + half_gap;
}

/// What one bond evaluation gives besides the forces.
struct BondReport {
  double tension = 0.0;  ///< elastic normal force F_n, tension positive (N)
  double shear = 0.0;    ///< elastic shear force on A (2D: along t = z x n; 3D: |F_s|) (N)
  double moment = 0.0;   ///< elastic moment on A (2D: about +z; 3D: |M|) (N m)
  double twist = 0.0;    ///< 3D: twisting part M.n of the moment (N m); 0 in 2D
  double length = 0.0;   ///< centre distance r (m)
  bool slack = false;    ///< tension-only bond with r < r0: carries nothing
  bool broke = false;    ///< the strength was reached now: the bond is gone
  double sigma = 0.0;    ///< when it broke: the tensile stress sigma of the failure criterion (Pa)
  double tau = 0.0;      ///< when it broke: the shear stress tau of the failure criterion (Pa)
};

/// Elastic energy stored in a bond's springs (J; J/m in 2D), from its report:
///   (F_n^2 / kn A + F_s^2 / ks A + M_s^2 / kn I + M_n^2 / ks J) / 2.
/// Kept out of the step so that the force loop does no work for an output
/// nobody reads.
inline double bond_energy(const BondLaw &law, const BondSection &s, const BondReport &rep) {
  const double kna = law.kn * s.area, ksa = law.ks * s.area, kni = law.kn * s.inertia,
               ksj = law.ks * s.polar;
  double e = rep.tension * rep.tension / kna + (rep.moment * rep.moment - rep.twist * rep.twist) / kni;
  if (ksa > 0.0) e += rep.shear * rep.shear / ksa;
  if (ksj > 0.0) e += rep.twist * rep.twist / ksj;
  return 0.5 * e;
}

// ---------------------------------------------------------------------------
// 2D: particles move in the xy plane, rotate about z.

/// State carried from step to step: shear force along t = z x n, moment about z (on A).
struct BondState2D {
  double fs = 0.0, m = 0.0;
};

/// Relative motion of B with respect to A.
struct BondMotion2D {
  double dx = 0.0, dy = 0.0;  ///< xB - xA
  double vx = 0.0, vy = 0.0;  ///< vB - vA
  double wa = 0.0, wb = 0.0;  ///< angular velocities about z
  double ra = 0.0, rb = 0.0;  ///< particle radii
};

/// Forces of a 2D bond: force on A (B feels the opposite), torques on A and B.
struct BondForce2D {
  double fx = 0.0, fy = 0.0, ta = 0.0, tb = 0.0;
  BondReport report;
};

/// Elastic update of a 2D bond over one step of length `dt` (dt = 0: forces
/// from the current state, no increment, as in a setup).  The shear force is
/// stored along the current tangent, so carrying it to the new contact plane is
/// an exact rotation.  Returns the elastic forces in `out` (no dashpots yet).
/// `Strength` false skips the failure test: for a law that is not breakable
/// (a loop over many bonds decides it once).
template <bool Strength = true>
inline void bond_elastic_2d(const BondLaw &law, const BondSection &s, double r0, const BondMotion2D &q,
                            double dt, BondState2D &st, BondForce2D &out) {
  BondReport &rep = out.report;
  const double r = std::sqrt(q.dx * q.dx + q.dy * q.dy);
  rep.length = r;
  if (!(r > 0.0)) return;  // coincident centres: no direction, no force
  const double inv = 1.0 / r;
  const double nx = q.dx * inv, ny = q.dy * inv;
  double la, lb;
  bond_lever_arms(r, q.ra, q.rb, la, lb);
  if (law.tension_only && r < r0) {
    st.fs = st.m = 0.0;
    rep.slack = true;
    return;
  }
  const double kna = law.kn * s.area, ksa = law.ks * s.area, kni = law.kn * s.inertia;
  // contact-point velocity of B relative to A along t = (-ny, nx)
  const double vs = -q.vx * ny + q.vy * nx - q.wa * la - q.wb * lb;
  st.fs += ksa * vs * dt;
  st.m += kni * (q.wb - q.wa) * dt;
  const double fn = kna * (r - r0);
  if (Strength && law.breakable()) {
    const double sigma = fn / s.area + std::fabs(st.m) * s.radius / s.inertia;
    const double tau = std::fabs(st.fs) / s.area;
    if (sigma >= law.sigma_c || tau >= law.tau_c) {
      st.fs = st.m = 0.0;
      rep.broke = true;
      rep.sigma = sigma;
      rep.tau = tau;
      return;
    }
  }
  rep.tension = fn;
  rep.shear = st.fs;
  rep.moment = st.m;
  const double tx = -ny, ty = nx;
  out.fx = fn * nx + st.fs * tx;
  out.fy = fn * ny + st.fs * ty;
  out.ta = la * st.fs + st.m;
  out.tb = lb * st.fs - st.m;
}

/// Adds the dashpot forces of a 2D bond to `out` (after bond_elastic_2d; nothing
/// for a slack or broken bond).  A tension-only bond never pushes.
inline void bond_damping_2d(const BondLaw &law, const BondDashpots &c, const BondMotion2D &q, BondForce2D &out) {
  const BondReport &rep = out.report;
  if (rep.slack || rep.broke || !(rep.length > 0.0)) return;
  const double inv = 1.0 / rep.length;
  const double nx = q.dx * inv, ny = q.dy * inv;
  double la, lb;
  bond_lever_arms(rep.length, q.ra, q.rb, la, lb);
  const double vn = q.vx * nx + q.vy * ny;
  const double vs = -q.vx * ny + q.vy * nx - q.wa * la - q.wb * lb;
  double fn = c.normal * vn;
  if (law.tension_only && rep.tension + fn < 0.0) fn = -rep.tension;
  const double fs = c.shear * vs, m = c.bend * (q.wb - q.wa);
  out.fx += fn * nx - fs * ny;
  out.fy += fn * ny + fs * nx;
  out.ta += la * fs + m;
  out.tb += lb * fs - m;
}

/// One step of a 2D bond: elastic update, then dashpots if `c` is given.
inline BondForce2D bond_step_2d(const BondLaw &law, const BondSection &s, double r0, const BondMotion2D &q,
                                double dt, const BondDashpots *c, BondState2D &st) {
  BondForce2D out;
  bond_elastic_2d(law, s, r0, q, dt, st, out);
  if (c) bond_damping_2d(law, *c, q, out);
  return out;
}

// ---------------------------------------------------------------------------
// 3D (also valid for planar motion with a 2D section).

/// State: shear force and moment on A (vectors) and the bond direction at the
/// last update, from which both are rotated into the new contact plane.
struct BondState3D {
  double fs[3] = {0.0, 0.0, 0.0};
  double m[3] = {0.0, 0.0, 0.0};
  double n[3] = {1.0, 0.0, 0.0};
};

struct BondMotion3D {
  double d[3] = {0.0, 0.0, 0.0};   ///< xB - xA
  double v[3] = {0.0, 0.0, 0.0};   ///< vB - vA
  double wa[3] = {0.0, 0.0, 0.0};  ///< angular velocity of A
  double wb[3] = {0.0, 0.0, 0.0};  ///< angular velocity of B
  double ra = 0.0, rb = 0.0;
};

struct BondForce3D {
  double f[3] = {0.0, 0.0, 0.0};   ///< force on A (B feels -f)
  double ta[3] = {0.0, 0.0, 0.0};  ///< torque on A
  double tb[3] = {0.0, 0.0, 0.0};  ///< torque on B
  BondReport report;
};

/// Elastic update of a 3D bond.  The state is first rotated with the bond: by
/// the smallest rotation taking the stored direction to the new one, then about
/// the new direction by the pair's mean spin along it ((wA + wB)/2 . n dt), so a
/// rigid motion of the pair leaves the bond's forces unchanged in its own frame.
void bond_elastic_3d(const BondLaw &law, const BondSection &s, double r0, const BondMotion3D &q, double dt,
                     BondState3D &st, BondForce3D &out);
void bond_damping_3d(const BondLaw &law, const BondDashpots &c, const BondMotion3D &q, BondForce3D &out);
BondForce3D bond_step_3d(const BondLaw &law, const BondSection &s, double r0, const BondMotion3D &q, double dt,
                         const BondDashpots *c, BondState3D &st);

// ---------------------------------------------------------------------------
// Stiffness seen by the critical-time-step estimate (timestep.h).

/// Blocks of one bond's stiffness matrix (timestep.h, LinkBlocks): the normal
/// spring kn A, the shear spring ks A at the bond centre (lever arms lA, lB,
/// which couples translation and rotation), bending kn I and twisting ks J.
using BondBlocks = LinkBlocks;
BondBlocks bond_blocks(const BondLaw &law, const BondSection &s, double la, double lb);

/// Blocks of one bond's dashpots (bond_dashpots), same structure.
BondBlocks bond_dashpot_blocks(const BondDashpots &c, double la, double lb);

/// Adds one bond to the Gershgorin rows of its two particles: translation rows
/// ua, ub (masses) and rotation rows tha, thb (moments of inertia).  Other
/// springs on the same particles (contacts, walls) may be added to the same rows.
inline void add_bond_rows(const BondBlocks &b, DofRow &ua, DofRow &tha, DofRow &ub, DofRow &thb) {
  add_link_rows(b, ua, tha, ub, thb);
}

}  // namespace core
}  // namespace soilbag

#endif

#include "parallel_bond.h"

#include <algorithm>
#include <cmath>

namespace soilbag {
namespace core {

namespace {

inline double dot(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

inline void cross(const double *a, const double *b, double *c) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

// v <- R v for the rotation taking unit vector `from` to unit vector `to` by the
// smallest angle (Rodrigues with the unnormalised axis k = from x to:
// R v = c v + k x v + k (k.v) / (1 + c), c = from.to).  Antiparallel
// directions (c = -1) have no unique smallest rotation: they cannot arise from
// one time step of a bond and are left unrotated.
void rotate_between(const double *from, const double *to, double *v) {
  const double c = dot(from, to);
  if (!(c > -1.0 + 1e-12)) return;
  double k[3], kv[3];
  cross(from, to, k);
  cross(k, v, kv);
  const double s = dot(k, v) / (1.0 + c);
  for (int i = 0; i < 3; ++i) v[i] = c * v[i] + kv[i] + s * k[i];
}

// v <- rotation of v about unit axis n by angle phi.
void rotate_about(const double *n, double phi, double *v) {
  if (phi == 0.0) return;
  const double c = std::cos(phi), s = std::sin(phi), nv = dot(n, v);
  double w[3];
  cross(n, v, w);
  for (int i = 0; i < 3; ++i) v[i] = c * v[i] + s * w[i] + (1.0 - c) * nv * n[i];
}

}  // namespace

BondSection bond_section_3d(double ra, double rb, double lambda) {
  BondSection s;
  s.radius = lambda * std::min(ra, rb);
  const double r2 = s.radius * s.radius;
  s.area = M_PI * r2;
  s.inertia = 0.25 * M_PI * r2 * r2;
  s.polar = 0.5 * M_PI * r2 * r2;
  return s;
}

BondDashpots bond_dashpots(const BondLaw &law, const BondSection &s, double ma, double mb, double ia,
                           double ib) {
  BondDashpots c;
  if (!(law.beta > 0.0)) return c;
  const double mu = ma * mb / (ma + mb), iu = ia * ib / (ia + ib);
  const double b2 = 2.0 * law.beta;
  c.normal = b2 * std::sqrt(mu * law.kn * s.area);
  c.shear = b2 * std::sqrt(mu * law.ks * s.area);
  c.bend = b2 * std::sqrt(iu * law.kn * s.inertia);
  c.twist = b2 * std::sqrt(iu * law.ks * s.polar);
  return c;
}

void bond_elastic_3d(const BondLaw &law, const BondSection &s, double r0, const BondMotion3D &q, double dt,
                     BondState3D &st, BondForce3D &out) {
  BondReport &rep = out.report;
  const double r = std::sqrt(dot(q.d, q.d));
  rep.length = r;
  if (!(r > 0.0)) return;
  const double n[3] = {q.d[0] / r, q.d[1] / r, q.d[2] / r};
  double la, lb;
  bond_lever_arms(r, q.ra, q.rb, la, lb);
  if (law.tension_only && r < r0) {
    for (int i = 0; i < 3; ++i) {
      st.fs[i] = st.m[i] = 0.0;
      st.n[i] = n[i];
    }
    rep.slack = true;
    return;
  }
  // carry the old shear force and moment into the new contact plane
  rotate_between(st.n, n, st.fs);
  rotate_between(st.n, n, st.m);
  const double spin = 0.5 * (dot(q.wa, n) + dot(q.wb, n)) * dt;
  rotate_about(n, spin, st.fs);
  rotate_about(n, spin, st.m);
  const double fsn = dot(st.fs, n);  // round-off drift out of the plane
  for (int i = 0; i < 3; ++i) st.fs[i] -= fsn * n[i], st.n[i] = n[i];

  // increments: contact-point velocity of B relative to A, relative rotation
  double wan[3], wbn[3];
  cross(q.wa, n, wan);
  cross(q.wb, n, wbn);
  double vc[3];
  for (int i = 0; i < 3; ++i) vc[i] = q.v[i] - lb * wbn[i] - la * wan[i];
  const double vn = dot(vc, n);
  const double dw[3] = {q.wb[0] - q.wa[0], q.wb[1] - q.wa[1], q.wb[2] - q.wa[2]};
  const double dwn = dot(dw, n);
  const double kna = law.kn * s.area, ksa = law.ks * s.area, kni = law.kn * s.inertia,
               ksj = law.ks * s.polar;
  for (int i = 0; i < 3; ++i) {
    st.fs[i] += ksa * (vc[i] - vn * n[i]) * dt;
    st.m[i] += (kni * (dw[i] - dwn * n[i]) + ksj * dwn * n[i]) * dt;
  }
  const double fn = kna * (r - r0);
  const double mn = dot(st.m, n);
  double ms[3];
  for (int i = 0; i < 3; ++i) ms[i] = st.m[i] - mn * n[i];
  const double fs_abs = std::sqrt(dot(st.fs, st.fs)), ms_abs = std::sqrt(dot(ms, ms));
  if (law.breakable()) {
    const double sigma = fn / s.area + ms_abs * s.radius / s.inertia;
    const double tau = fs_abs / s.area + (s.polar > 0.0 ? std::fabs(mn) * s.radius / s.polar : 0.0);
    if (sigma >= law.sigma_c || tau >= law.tau_c) {
      for (int i = 0; i < 3; ++i) st.fs[i] = st.m[i] = 0.0;
      rep.broke = true;
      rep.sigma = sigma;
      rep.tau = tau;
      return;
    }
  }
  rep.tension = fn;
  rep.shear = fs_abs;
  rep.moment = std::sqrt(dot(st.m, st.m));
  rep.twist = mn;
  double nfs[3];
  cross(n, st.fs, nfs);
  for (int i = 0; i < 3; ++i) {
    out.f[i] = fn * n[i] + st.fs[i];
    out.ta[i] = la * nfs[i] + st.m[i];
    out.tb[i] = lb * nfs[i] - st.m[i];
  }
}

void bond_damping_3d(const BondLaw &law, const BondDashpots &c, const BondMotion3D &q, BondForce3D &out) {
  const BondReport &rep = out.report;
  if (rep.slack || rep.broke || !(rep.length > 0.0)) return;
  const double r = rep.length;
  const double n[3] = {q.d[0] / r, q.d[1] / r, q.d[2] / r};
  double la, lb;
  bond_lever_arms(r, q.ra, q.rb, la, lb);
  double wan[3], wbn[3], vc[3];
  cross(q.wa, n, wan);
  cross(q.wb, n, wbn);
  for (int i = 0; i < 3; ++i) vc[i] = q.v[i] - lb * wbn[i] - la * wan[i];
  const double vn = dot(vc, n);
  double fn = c.normal * vn;
  if (law.tension_only && rep.tension + fn < 0.0) fn = -rep.tension;
  const double dw[3] = {q.wb[0] - q.wa[0], q.wb[1] - q.wa[1], q.wb[2] - q.wa[2]};
  const double dwn = dot(dw, n);
  double fs[3], m[3], nfs[3];
  for (int i = 0; i < 3; ++i) {
    fs[i] = c.shear * (vc[i] - vn * n[i]);
    m[i] = c.bend * (dw[i] - dwn * n[i]) + c.twist * dwn * n[i];
  }
  cross(n, fs, nfs);
  for (int i = 0; i < 3; ++i) {
    out.f[i] += fn * n[i] + fs[i];
    out.ta[i] += la * nfs[i] + m[i];
    out.tb[i] += lb * nfs[i] - m[i];
  }
}

BondForce3D bond_step_3d(const BondLaw &law, const BondSection &s, double r0, const BondMotion3D &q, double dt,
                         const BondDashpots *c, BondState3D &st) {
  BondForce3D out;
  bond_elastic_3d(law, s, r0, q, dt, st, out);
  if (c) bond_damping_3d(law, *c, q, out);
  return out;
}

BondBlocks bond_blocks(const BondLaw &law, const BondSection &s, double la, double lb) {
  return link_blocks(law.kn * s.area, law.ks * s.area, la, lb, law.kn * s.inertia, law.ks * s.polar);
}

BondBlocks bond_dashpot_blocks(const BondDashpots &c, double la, double lb) {
  return link_blocks(c.normal, c.shear, la, lb, c.bend, c.twist);
}

}  // namespace core
}  // namespace soilbag

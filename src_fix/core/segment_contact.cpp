#include "segment_contact.h"

#include <cmath>

namespace soilbag {
namespace core {

namespace {

// One touching contact's result, small enough to stay in registers when inlined.
struct Term {
  double delta, enx, eny, cri, fn, fx, fy, ti, tj, energy;
  bool sliding;
};

// The touching contact from the offset d = x_i - x_j and r = |d| (computed by the
// caller as the pair style does: rsq = dx^2 + dy^2, r = sqrt(rsq)), in the pair
// style's arithmetic and order (pair_gran, surface_model_default,
// normal_model_hooke_stiffness, tangential_model_history of LIGGGHTS 3.8).  j.m is
// read only when the law has dashpots, `shear` only with a tangential spring.
inline Term touching_contact(const GranularLaw &law, const Disk2D &i, const Disk2D &j, double dx, double dy, double r,
                             double dt, bool update_history, double *shear) {
  Term t;
  const double radsum = i.r + j.r;
  const double rinv = 1.0 / r;
  const double enx = dx * rinv, eny = dy * rinv;
  const double vr1 = i.vx - j.vx, vr2 = i.vy - j.vy;
  const double vn = vr1 * enx + vr2 * eny;
  const double deltan = radsum - r;
  const double cri = i.r - 0.5 * deltan;
  const bool damped = law.gamman > 0.0 || law.gammat > 0.0;
  const double meff = damped ? i.m * j.m / (i.m + j.m) : 0.0;
  const double fn = law.kn * deltan - (damped ? law.gamman * meff * vn : 0.0);
  t.delta = deltan, t.enx = enx, t.eny = eny, t.cri = cri, t.fn = fn, t.sliding = false;
  if (!(law.kt > 0.0) && !(law.gammat > 0.0)) {  // no tangential force (the paper's bag contacts)
    if (shear) shear[0] = shear[1] = 0.0;
    t.fx = fn * enx;
    t.fy = fn * eny;
    t.ti = t.tj = 0.0;
    t.energy = 0.5 * law.kn * deltan * deltan;
    return t;
  }
  double zero[2] = {0.0, 0.0};
  double *sh = shear ? shear : zero;
  const double vt1 = vr1 - vn * enx, vt2 = vr2 - vn * eny;
  const double crj = j.r - 0.5 * deltan;
  const double wr3 = (cri * i.w + crj * j.w) * rinv;
  const double vtr1 = vt1 + dy * wr3;  // vt - (delta x wr), delta_z = 0
  const double vtr2 = vt2 - dx * wr3;
  if (update_history) {
    sh[0] += vtr1 * dt;
    sh[1] += vtr2 * dt;
    const double rsht = sh[0] * enx + sh[1] * eny;
    sh[0] -= rsht * enx;
    sh[1] -= rsht * eny;
  }
  const double shrmag = std::sqrt(sh[0] * sh[0] + sh[1] * sh[1]);
  double ft1 = -(law.kt * sh[0]), ft2 = -(law.kt * sh[1]);
  const double ft_shear = law.kt * shrmag;
  const double ft_friction = law.mu * std::fabs(fn);
  if (ft_shear > ft_friction) {
    if (shrmag != 0.0) {
      const double ratio = ft_friction / ft_shear;
      ft1 *= ratio;
      ft2 *= ratio;
      if (update_history) {
        sh[0] = -ft1 / law.kt;
        sh[1] = -ft2 / law.kt;
      }
    } else {
      ft1 = ft2 = 0.0;
    }
    t.sliding = true;
  } else {
    const double gammat = damped ? law.gammat * meff : 0.0;
    ft1 -= gammat * vtr1;
    ft2 -= gammat * vtr2;
  }
  const double tor3 = enx * ft2 - eny * ft1;
  t.fx = fn * enx + ft1;
  t.fy = fn * eny + ft2;
  t.ti = -cri * tor3;
  t.tj = -crj * tor3;
  t.energy = 0.5 * law.kn * deltan * deltan + 0.5 * law.kt * (sh[0] * sh[0] + sh[1] * sh[1]);
  return t;
}

// The same contact in the arithmetic of LAMMPS 29 Sep 2021's pair_style granular
// (hooke, damping mass_velocity, tangential linear_history; PairGranular::compute
// in 2D: every z component is an exact zero, so the 3D sums are the 2D ones).
inline Term touching_contact_lammps(const GranularLaw &law, const Disk2D &i, const Disk2D &j, double dx, double dy,
                                    double r, double dt, bool update_history, double *shear) {
  Term t;
  const double radsum = i.r + j.r;
  const double rinv = 1.0 / r;
  const double nx = dx * rinv, ny = dy * rinv;
  const double vr1 = i.vx - j.vx, vr2 = i.vy - j.vy;
  const double vnnr = vr1 * nx + vr2 * ny;
  const bool damped = law.gamman > 0.0 || law.gammat > 0.0;
  const double meff = damped ? i.m * j.m / (i.m + j.m) : 0.0;
  const double delta = radsum - r;
  const double fne = law.kn * delta;
  const double damp_normal_prefactor = damped ? law.gamman * meff : 0.0;
  const double fntot = fne + -damp_normal_prefactor * vnnr;
  t.delta = delta, t.enx = nx, t.eny = ny, t.cri = i.r - 0.5 * delta, t.fn = fntot, t.sliding = false;
  if (!(law.kt > 0.0) && !(law.gammat > 0.0)) {  // no tangential force (the paper's bag contacts)
    if (shear) shear[0] = shear[1] = 0.0;
    t.fx = nx * fntot;
    t.fy = ny * fntot;
    t.ti = t.tj = 0.0;
    t.energy = 0.5 * law.kn * delta * delta;
    return t;
  }
  double zero[2] = {0.0, 0.0};
  double *h = shear ? shear : zero;
  const double vt1 = vr1 - nx * vnnr, vt2 = vr2 - ny * vnnr;
  const double wr3 = i.r * i.w + j.r * j.w;
  const double vtr1 = vt1 + ny * wr3;  // vt - (n x wr), n_z = 0
  const double vtr2 = vt2 - nx * wr3;
  const double fscrit = law.mu * std::fabs(fntot);
  const double kt = law.kt;
  const double damp_tangential = law.x_gammat * damp_normal_prefactor;
  if (update_history) {
    const double rsht = h[0] * nx + h[1] * ny;
    if (std::fabs(rsht) * kt > 1e-10 * fscrit) {  // turn the spring onto the tangent plane, keep its length
      const double shrmag = std::sqrt(h[0] * h[0] + h[1] * h[1]);
      h[0] -= rsht * nx;
      h[1] -= rsht * ny;
      const double prjmag = std::sqrt(h[0] * h[0] + h[1] * h[1]);
      const double scalefac = prjmag > 0 ? shrmag / prjmag : 0;
      h[0] *= scalefac;
      h[1] *= scalefac;
    }
    h[0] += vtr1 * dt;
    h[1] += vtr2 * dt;
  }
  double fs1 = -damp_tangential * vtr1, fs2 = -damp_tangential * vtr2;
  fs1 -= kt * h[0];
  fs2 -= kt * h[1];
  const double fs = std::sqrt(fs1 * fs1 + fs2 * fs2);
  if (fs > fscrit) {
    const double shrmag = std::sqrt(h[0] * h[0] + h[1] * h[1]);
    if (shrmag != 0.0) {
      if (update_history) {
        h[0] = -1.0 / kt * (fscrit * fs1 / fs + damp_tangential * vtr1);
        h[1] = -1.0 / kt * (fscrit * fs2 / fs + damp_tangential * vtr2);
      }
      fs1 *= fscrit / fs;
      fs2 *= fscrit / fs;
    } else {
      fs1 = fs2 = 0.0;
    }
    t.sliding = true;
  }
  const double tor3 = nx * fs2 - ny * fs1;
  t.fx = nx * fntot + fs1;
  t.fy = ny * fntot + fs2;
  t.ti = -(t.cri * tor3);
  t.tj = -((j.r - 0.5 * delta) * tor3);
  t.energy = 0.5 * law.kn * delta * delta + 0.5 * kt * (h[0] * h[0] + h[1] * h[1]);
  return t;
}

inline Term contact_term(const GranularLaw &law, const Disk2D &i, const Disk2D &j, double dx, double dy, double r,
                         double dt, bool update_history, double *shear) {
  return law.arithmetic == Arithmetic::kLammps
             ? touching_contact_lammps(law, i, j, dx, dy, r, dt, update_history, shear)
             : touching_contact(law, i, j, dx, dy, r, dt, update_history, shear);
}

// The pair style's contact of i and j, if they touch (the node terms).
inline bool node_contact(const GranularLaw &law, const Disk2D &i, const Disk2D &j, double dt, bool update_history,
                         double *shear, Term &t) {
  const double dx = i.x - j.x, dy = i.y - j.y;
  const double rsq = dx * dx + dy * dy;
  const double radsum = i.r + j.r;
  if (rsq >= radsum * radsum) {
    if (shear) shear[0] = shear[1] = 0.0;
    return false;
  }
  t = contact_term(law, i, j, dx, dy, std::sqrt(rsq), dt, update_history, shear);
  return true;
}

inline CapsulePoint nearest(double px, double py, double ax, double ay, double bx, double by, double ra, double rb) {
  CapsulePoint c;
  const double dx = bx - ax, dy = by - ay;
  const double ux = px - ax, uy = py - ay;
  const double l2 = dx * dx + dy * dy;
  double s;
  if (ra == rb) {
    s = (ux * dx + uy * dy) * segment_inv_l2(ax, ay, bx, by);  // as the fast kernel
  } else {
    const double l = std::sqrt(l2);
    const double g = l > 0.0 ? (rb - ra) / l : (rb > ra ? 1.0 : -1.0);
    if (!(std::fabs(g) < 1.0)) {
      s = rb > ra ? 1.0 : 0.0;  // one disk holds the other: the hull is the larger disk
    } else {
      const double along = (ux * dx + uy * dy) / l;
      const double across = std::fabs(ux * dy - uy * dx) / l;
      const double q = -g * across / std::sqrt(1.0 - g * g);
      s = (along - q) / l;
    }
  }
  if (s <= 0.0) {
    c.s = 0.0, c.end = 0, c.cx = ax, c.cy = ay, c.rc = ra;
  } else if (s >= 1.0) {
    c.s = 1.0, c.end = 1, c.cx = bx, c.cy = by, c.rc = rb;
  } else {
    c.s = s, c.end = -1, c.cx = ax + s * dx, c.cy = ay + s * dy, c.rc = ra + s * (rb - ra);
  }
  c.ex = px - c.cx;
  c.ey = py - c.cy;
  c.dist = std::sqrt(c.ex * c.ex + c.ey * c.ey);
  c.gap = c.dist - c.rc;
  return c;
}

}  // namespace

bool disk_contact_2d(const GranularLaw &law, const Disk2D &i, const Disk2D &j, double dt, bool update_history,
                     double *shear, DiskContact2D &out) {
  Term t;
  if (!node_contact(law, i, j, dt, update_history, shear, t)) {
    out.touching = out.sliding = false;
    out.delta = out.fn = out.fx = out.fy = out.ti = out.tj = out.energy = 0.0;
    return false;
  }
  out.touching = true;
  out.sliding = t.sliding;
  out.delta = t.delta;
  out.nx = t.enx;
  out.ny = t.eny;
  out.fn = t.fn;
  out.fx = t.fx;
  out.fy = t.fy;
  out.ti = t.ti;
  out.tj = t.tj;
  out.xc = i.x - t.cri * t.enx;
  out.yc = i.y - t.cri * t.eny;
  out.energy = t.energy;
  return true;
}

CapsulePoint capsule_nearest(double px, double py, double ax, double ay, double bx, double by, double ra, double rb) {
  return nearest(px, py, ax, ay, bx, by, ra, rb);
}

double segment_distance(double px, double py, double ax, double ay, double bx, double by) {
  const double dx = bx - ax, dy = by - ay;
  const double l2 = dx * dx + dy * dy;
  double s = l2 > 0.0 ? ((px - ax) * dx + (py - ay) * dy) / l2 : 0.0;
  s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
  const double ex = px - ax - s * dx, ey = py - ay - s * dy;
  return std::sqrt(ex * ex + ey * ey);
}

bool segment_contact_2d(const GranularLaw &law, const Disk2D &p, const Disk2D &a, const Disk2D &b, double weight,
                        double dt, bool update_history, double *hist, SegmentContact2D &out) {
  const CapsulePoint at = nearest(p.x, p.y, a.x, a.y, b.x, b.y, a.r, b.r);
  out.touching = false;
  // touching: the pair style's test rsq < (r_p + r_c)^2 where the radius is
  // constant (at an end, or equal end radii), else the hull's gap
  const double rsq = at.ex * at.ex + at.ey * at.ey, radsum = p.r + at.rc;
  const bool touching = at.end >= 0 || a.r == b.r ? rsq < radsum * radsum : at.gap < p.r;
  if (!touching) {
    if (hist)
      for (int k = 0; k < kSegmentHistory; ++k) hist[k] = 0.0;
    return false;
  }
  const double s = at.s, s1 = 1.0 - s;
  Term cap;
  // the virtual disk at the nearest axis point; at an end it is that bag particle,
  // and the offset and distance are bit for bit those of the pair contact with it
  if (at.end >= 0) {
    cap = contact_term(law, p, at.end == 0 ? a : b, at.ex, at.ey, at.dist, dt, update_history, hist);
  } else {
    Disk2D v;
    v.x = at.cx;
    v.y = at.cy;
    v.vx = s1 * a.vx + s * b.vx;
    v.vy = s1 * a.vy + s * b.vy;
    v.w = s1 * a.w + s * b.w;
    v.r = at.rc;
    v.m = law.gamman > 0.0 || law.gammat > 0.0 ? 1.0 / (s1 * s1 / a.m + s * s / b.m) : 0.0;
    cap = contact_term(law, p, v, at.ex, at.ey, at.dist, dt, update_history, hist);
  }
  Term na, nb;
  out.touch_a = node_contact(law, p, a, dt, update_history, hist ? hist + 2 : nullptr, na);
  out.touch_b = node_contact(law, p, b, dt, update_history, hist ? hist + 4 : nullptr, nb);
  if (!out.touch_a) na.fx = na.fy = na.ti = na.tj = na.energy = 0.0;
  if (!out.touch_b) nb.fx = nb.fy = nb.ti = nb.tj = nb.energy = 0.0;
  const double w = weight;
  out.touching = true;
  out.sliding = cap.sliding;
  out.s = s;
  out.rc = at.rc;
  out.overlap = cap.delta;
  out.xc[0] = p.x - cap.cri * cap.enx;
  out.xc[1] = p.y - cap.cri * cap.eny;
  out.fcap[0] = cap.fx, out.fcap[1] = cap.fy;
  out.fna[0] = na.fx, out.fna[1] = na.fy;
  out.fnb[0] = nb.fx, out.fnb[1] = nb.fy;
  out.fp[0] = w * (cap.fx - na.fx - nb.fx);
  out.fp[1] = w * (cap.fy - na.fy - nb.fy);
  out.fa[0] = w * (na.fx - s1 * cap.fx);
  out.fa[1] = w * (na.fy - s1 * cap.fy);
  out.fb[0] = w * (nb.fx - s * cap.fx);
  out.fb[1] = w * (nb.fy - s * cap.fy);
  out.tp = w * (cap.ti - na.ti - nb.ti);
  out.ta = w * (s1 * cap.tj - na.tj);
  out.tb = w * (s * cap.tj - nb.tj);
  out.energy = w * (cap.energy - na.energy - nb.energy);
  return true;
}

namespace {

// One body's translation and rotation rows of a capsule link (see add_segment_rows).
void segment_block_rows(const LinkBlocks &b, int which, double s, const double *m, const double *in, DofRow &u,
                        DofRow &th) {
  const double share[3] = {1.0, 1.0 - s, s};
  if (which == 0) {
    u.add_block(b.uu, m[0]);
    u.add_block(b.u_tha, in[0]);
    th.add_block(b.tha_tha, in[0]);
    th.add_block(b.u_tha, m[0]);
    for (int x = 1; x <= 2; ++x) {
      if (share[x] == 0.0) continue;
      u.add_block(share[x] * b.uu, m[x]);
      u.add_block(share[x] * b.u_thb, in[x]);
      th.add_block(share[x] * b.u_tha, m[x]);
      th.add_block(share[x] * b.tha_thb, in[x]);
    }
    return;
  }
  const double cx = share[which];
  if (cx == 0.0) return;
  for (int y = 1; y <= 2; ++y) {
    const double cxy = cx * share[y];
    if (cxy == 0.0) continue;
    u.add_block(cxy * b.uu, m[y]);
    u.add_block(cxy * b.u_thb, in[y]);
    th.add_block(cxy * b.thb_thb, in[y]);
    th.add_block(cxy * b.u_thb, m[y]);
  }
  u.add_block(cx * b.uu, m[0]);
  u.add_block(cx * b.u_tha, in[0]);
  th.add_block(cx * b.tha_thb, in[0]);
  th.add_block(cx * b.u_thb, m[0]);
}

}  // namespace

void add_segment_rows(ParticleRows &rows, int which, const LinkBlocks &k, const LinkBlocks *c, double s,
                      const double mass[3], const double inertia[3], const SpringRef &ref) {
  const double u0 = rows.ku.sum, th0 = rows.kth.sum;
  segment_block_rows(k, which, s, mass, inertia, rows.ku, rows.kth);
  if (c) segment_block_rows(*c, which, s, mass, inertia, rows.cu, rows.cth);
  if (rows.ku.sum - u0 > rows.top_u) {
    rows.top_u = rows.ku.sum - u0;
    rows.ref_u = ref;
  }
  if (rows.kth.sum - th0 > rows.top_th) {
    rows.top_th = rows.kth.sum - th0;
    rows.ref_th = ref;
  }
}

}  // namespace core
}  // namespace soilbag

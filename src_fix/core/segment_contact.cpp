#include "segment_contact.h"

#include <cmath>

namespace soilbag {
namespace core {

bool disk_contact_2d(const GranularLaw &law, const Disk2D &i, const Disk2D &j, double dt, bool update_history,
                     double *shear, DiskContact2D &out) {
  out = DiskContact2D();
  // the pair style's arithmetic, in its order (pair_gran, surface_model_default,
  // normal_model_hooke_stiffness, tangential_model_history of LIGGGHTS 3.8)
  const double dx = i.x - j.x, dy = i.y - j.y;
  const double rsq = dx * dx + dy * dy;
  const double radsum = i.r + j.r;
  if (rsq >= radsum * radsum) {
    shear[0] = shear[1] = 0.0;
    return false;
  }
  const double r = std::sqrt(rsq);
  const double rinv = 1.0 / r;
  const double enx = dx * rinv, eny = dy * rinv;
  const double vr1 = i.vx - j.vx, vr2 = i.vy - j.vy;
  const double vn = vr1 * enx + vr2 * eny;
  const double vt1 = vr1 - vn * enx, vt2 = vr2 - vn * eny;
  const double deltan = radsum - r;
  const double cri = i.r - 0.5 * deltan, crj = j.r - 0.5 * deltan;
  const double wr3 = (cri * i.w + crj * j.w) * rinv;
  const double vtr1 = vt1 + dy * wr3;  // vt - (delta x wr), delta_z = 0
  const double vtr2 = vt2 - dx * wr3;
  const double meff = i.m * j.m / (i.m + j.m);

  const double fn = law.kn * deltan - law.gamman * meff * vn;
  if (update_history) {
    shear[0] += vtr1 * dt;
    shear[1] += vtr2 * dt;
    const double rsht = shear[0] * enx + shear[1] * eny;
    shear[0] -= rsht * enx;
    shear[1] -= rsht * eny;
  }
  const double shrmag = std::sqrt(shear[0] * shear[0] + shear[1] * shear[1]);
  double ft1 = -(law.kt * shear[0]), ft2 = -(law.kt * shear[1]);
  const double ft_shear = law.kt * shrmag;
  const double ft_friction = law.mu * std::fabs(fn);
  if (ft_shear > ft_friction) {
    if (shrmag != 0.0) {
      const double ratio = ft_friction / ft_shear;
      ft1 *= ratio;
      ft2 *= ratio;
      if (update_history) {
        shear[0] = -ft1 / law.kt;
        shear[1] = -ft2 / law.kt;
      }
    } else {
      ft1 = ft2 = 0.0;
    }
    out.sliding = true;
  } else {
    const double gammat = law.gammat * meff;
    ft1 -= gammat * vtr1;
    ft2 -= gammat * vtr2;
  }
  const double tor3 = enx * ft2 - eny * ft1;
  out.touching = true;
  out.delta = deltan;
  out.nx = enx;
  out.ny = eny;
  out.fn = fn;
  out.fx = fn * enx + ft1;
  out.fy = fn * eny + ft2;
  out.ti = -cri * tor3;
  out.tj = -crj * tor3;
  out.xc = i.x - cri * enx;
  out.yc = i.y - cri * eny;
  out.energy = 0.5 * law.kn * deltan * deltan + 0.5 * law.kt * (shear[0] * shear[0] + shear[1] * shear[1]);
  return true;
}

CapsulePoint capsule_nearest(double px, double py, double ax, double ay, double bx, double by, double ra, double rb) {
  CapsulePoint c;
  const double dx = bx - ax, dy = by - ay;
  const double ux = px - ax, uy = py - ay;
  const double l2 = dx * dx + dy * dy;
  double s;
  if (ra == rb) {
    s = l2 > 0.0 ? (ux * dx + uy * dy) / l2 : 0.0;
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
  c.gap = std::hypot(px - c.cx, py - c.cy) - c.rc;
  return c;
}

double segment_distance(double px, double py, double ax, double ay, double bx, double by) {
  const double dx = bx - ax, dy = by - ay;
  const double l2 = dx * dx + dy * dy;
  double s = l2 > 0.0 ? ((px - ax) * dx + (py - ay) * dy) / l2 : 0.0;
  s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
  return std::hypot(px - ax - s * dx, py - ay - s * dy);
}

bool segment_contact_2d(const GranularLaw &law, const Disk2D &p, const Disk2D &a, const Disk2D &b, double weight,
                        double dt, bool update_history, double *hist, SegmentContact2D &out) {
  out = SegmentContact2D();
  double scratch[kSegmentHistory] = {0, 0, 0, 0, 0, 0};
  double *h = hist ? hist : scratch;
  out.at = capsule_nearest(p.x, p.y, a.x, a.y, b.x, b.y, a.r, b.r);
  if (!(out.at.gap < p.r)) {
    for (int k = 0; k < kSegmentHistory; ++k) h[k] = 0.0;
    return false;
  }
  const double s = out.at.s, s1 = 1.0 - s;
  Disk2D v;  // the virtual disk at the nearest axis point (a bag particle itself at an end)
  if (out.at.end == 0) {
    v = a;
  } else if (out.at.end == 1) {
    v = b;
  } else {
    v.x = out.at.cx;
    v.y = out.at.cy;
    v.vx = s1 * a.vx + s * b.vx;
    v.vy = s1 * a.vy + s * b.vy;
    v.w = s1 * a.w + s * b.w;
    v.r = out.at.rc;
    v.m = 1.0 / (s1 * s1 / a.m + s * s / b.m);
  }
  if (!disk_contact_2d(law, p, v, dt, update_history, h, out.cap)) {  // round-off at first touch
    for (int k = 0; k < kSegmentHistory; ++k) h[k] = 0.0;
    return false;
  }
  out.touching = true;
  out.touch_a = disk_contact_2d(law, p, a, dt, update_history, h + 2, out.node_a);
  out.touch_b = disk_contact_2d(law, p, b, dt, update_history, h + 4, out.node_b);
  const double w = weight;
  out.fp[0] = w * (out.cap.fx - out.node_a.fx - out.node_b.fx);
  out.fp[1] = w * (out.cap.fy - out.node_a.fy - out.node_b.fy);
  out.fa[0] = w * (out.node_a.fx - s1 * out.cap.fx);
  out.fa[1] = w * (out.node_a.fy - s1 * out.cap.fy);
  out.fb[0] = w * (out.node_b.fx - s * out.cap.fx);
  out.fb[1] = w * (out.node_b.fy - s * out.cap.fy);
  out.tp = w * (out.cap.ti - out.node_a.ti - out.node_b.ti);
  out.ta = w * (s1 * out.cap.tj - out.node_a.tj);
  out.tb = w * (s * out.cap.tj - out.node_b.tj);
  out.energy = w * (out.cap.energy - out.node_a.energy - out.node_b.energy);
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

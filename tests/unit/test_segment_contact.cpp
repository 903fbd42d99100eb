// Segment (capsule) contact of fix bag/chain (src_fix/core/segment_contact.h,
// segment_grid.h) against independent answers: hand-computed forces of the
// linear law, the nearest hull point by brute-force minimisation, the lever
// rule and momentum balance, the contact of an infinite capsule for a straight
// chain, forces as the gradient of the potential, continuity over the nodes of
// a bent chain, and the critical-time-step bound against the exact eigenvalue;
// the LAMMPS arithmetic of the node replicas against hand values of pair
// granular's linear_history rules (slip at the full radius, the spring turned at
// its length, the Coulomb limit on spring plus dashpot).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>
#include <vector>

#include "eigen_helpers.h"
#include "segment_contact.h"
#include "segment_grid.h"

using namespace soilbag::core;

namespace {

Disk2D disk(double x, double y, double r, double m, double vx = 0, double vy = 0, double w = 0) {
  Disk2D d;
  d.x = x, d.y = y, d.r = r, d.m = m, d.vx = vx, d.vy = vy, d.w = w;
  return d;
}

// A chain of disks and a particle: the total force and torque on every body
// from the segment terms (weight 1) plus the pair contacts of P with the nodes
// (what the pair style adds), and the total potential energy (kt = 0 laws).
struct ChainSum {
  double fp[2] = {0, 0}, tp = 0.0, energy = 0.0;
  std::vector<double> fn;  // x, y, torque per node
};

ChainSum chain_sum(const GranularLaw &law, const Disk2D &p, const std::vector<Disk2D> &nodes, bool closed) {
  ChainSum out;
  out.fn.assign(3 * nodes.size(), 0.0);
  const size_t nseg = closed ? nodes.size() : nodes.size() - 1;
  for (size_t k = 0; k < nseg; ++k) {
    const size_t a = k, b = (k + 1) % nodes.size();
    SegmentContact2D c;
    double hist[kSegmentHistory] = {0, 0, 0, 0, 0, 0};
    if (!segment_contact_2d(law, p, nodes[a], nodes[b], 1.0, 0.0, false, hist, c)) continue;
    out.fp[0] += c.fp[0], out.fp[1] += c.fp[1], out.tp += c.tp, out.energy += c.energy;
    out.fn[3 * a] += c.fa[0], out.fn[3 * a + 1] += c.fa[1], out.fn[3 * a + 2] += c.ta;
    out.fn[3 * b] += c.fb[0], out.fn[3 * b + 1] += c.fb[1], out.fn[3 * b + 2] += c.tb;
  }
  for (size_t m = 0; m < nodes.size(); ++m) {  // the pair style's contacts
    DiskContact2D c;
    double sh[2] = {0, 0};
    if (!disk_contact_2d(law, p, nodes[m], 0.0, false, sh, c)) continue;
    out.fp[0] += c.fx, out.fp[1] += c.fy, out.tp += c.ti, out.energy += c.energy;
    out.fn[3 * m] -= c.fx, out.fn[3 * m + 1] -= c.fy, out.fn[3 * m + 2] += c.tj;
  }
  return out;
}

std::vector<Disk2D> straight_chain(int n, double spacing, double r, double m) {
  std::vector<Disk2D> nodes;
  for (int k = 0; k < n; ++k) nodes.push_back(disk(k * spacing, 0.0, r, m));
  return nodes;
}

const double kRb = 0.0025, kMb = 8.6e-3;  // the paper's bag particle (5 mm, 440 kg/m^3, per metre)

}  // namespace

TEST(DiskContact, NormalSpringDashpotAndNoContact) {
  GranularLaw law;
  law.kn = 1e7;
  law.gamman = 50.0;
  const double delta = 1e-5, m1 = 0.03, m2 = 0.01, meff = m1 * m2 / (m1 + m2);
  double sh[2] = {0, 0};
  DiskContact2D c;
  // j below i, i approaching at 0.02 m/s
  ASSERT_TRUE(disk_contact_2d(law, disk(0, 0.004 + 0.0025 - delta, 0.004, m1, 0, -0.02), disk(0, 0, 0.0025, m2), 1e-6,
                              true, sh, c));
  EXPECT_NEAR(c.delta, delta, 1e-16);
  EXPECT_NEAR(c.fn, law.kn * delta + law.gamman * meff * 0.02, 1e-9);
  EXPECT_NEAR(c.fx, 0.0, 1e-12);
  EXPECT_NEAR(c.fy, c.fn, 1e-12);
  EXPECT_NEAR(c.yc, 0.0025 - 0.5 * delta, 1e-15);  // middle of the overlap
  EXPECT_FALSE(disk_contact_2d(law, disk(0, 0.0066, 0.004, m1), disk(0, 0, 0.0025, m2), 1e-6, true, sh, c));
}

TEST(DiskContact, StickingTangentialSpringThenCoulombSliding) {
  GranularLaw law;
  law.kn = 1e7, law.kt = 2e6, law.mu = 0.3;
  const double delta = 2e-6, dt = 1e-6, r1 = 0.004, r2 = 0.0025;
  double sh[2] = {0, 0};
  DiskContact2D c;
  // i slides along +x over j at 0.01 m/s, no spin: xi grows by v dt per step
  const Disk2D i = disk(0, r1 + r2 - delta, r1, 0.03, 0.01, 0.0), j = disk(0, 0, r2, 0.01);
  ASSERT_TRUE(disk_contact_2d(law, i, j, dt, true, sh, c));
  EXPECT_NEAR(sh[0], 0.01 * dt, 1e-20);
  EXPECT_NEAR(c.fx, -law.kt * 0.01 * dt, 1e-12);
  EXPECT_FALSE(c.sliding);
  // torques: the force on i acts at lever arm r - delta/2 below its centre: (0, -l) x (fx, 0) = l fx
  EXPECT_NEAR(c.ti, (r1 - 0.5 * delta) * c.fx, 1e-15);
  EXPECT_NEAR(c.tj, c.ti * (r2 - 0.5 * delta) / (r1 - 0.5 * delta), 1e-15);
  for (int k = 0; k < 400; ++k) disk_contact_2d(law, i, j, dt, true, sh, c);  // mu kn delta / (kt v dt) = 300 steps
  EXPECT_TRUE(c.sliding);
  EXPECT_NEAR(std::fabs(c.fx), law.mu * law.kn * delta, 1e-12);
  EXPECT_NEAR(sh[0], law.mu * law.kn * delta / law.kt, 1e-18);
}

TEST(CapsuleNearest, EqualAndTaperedRadiiAgainstBruteForce) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.02, 0.02), rad(0.001, 0.004);
  for (int trial = 0; trial < 400; ++trial) {
    const double ax = u(rng), ay = u(rng), bx = u(rng), by = u(rng), px = u(rng), py = u(rng);
    const double ra = rad(rng), rb = trial % 2 ? ra : rad(rng);
    const CapsulePoint c = capsule_nearest(px, py, ax, ay, bx, by, ra, rb);
    // brute force: min over s of |P - c(s)| - r(s) on a fine grid, refined
    double best = INFINITY, sbest = 0.0;
    for (int k = 0; k <= 20000; ++k) {
      const double s = k / 20000.0;
      const double g = std::hypot(px - ax - s * (bx - ax), py - ay - s * (by - ay)) - (ra + s * (rb - ra));
      if (g < best) best = g, sbest = s;
    }
    double lo = std::max(0.0, sbest - 1e-4), hi = std::min(1.0, sbest + 1e-4);  // refine: the gap is convex in s
    auto gap = [&](double s) {
      return std::hypot(px - ax - s * (bx - ax), py - ay - s * (by - ay)) - (ra + s * (rb - ra));
    };
    for (int k = 0; k < 200; ++k) {
      const double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
      if (gap(m1) < gap(m2)) {
        hi = m2;
      } else {
        lo = m1;
      }
    }
    best = std::min(best, gap(0.5 * (lo + hi)));
    EXPECT_NEAR(c.gap, best, 1e-12) << trial;
    if (std::hypot(bx - ax, by - ay) > std::fabs(rb - ra) + 1e-3) {
      EXPECT_NEAR(c.s, 0.5 * (lo + hi), 1e-5) << trial;
    }
  }
}

TEST(SegmentContact, LeverRuleOverlapAndBalanceAtParameterT) {
  GranularLaw law;
  law.kn = 9.9e6;
  const double L = 0.010, rp = 0.003, delta = 3e-6;
  const Disk2D a = disk(0, 0, kRb, kMb), b = disk(L, 0, kRb, kMb);
  for (double t : {0.25, 0.5, 0.7}) {
    const Disk2D p = disk(t * L, kRb + rp - delta, rp, 0.02);
    SegmentContact2D c;
    ASSERT_TRUE(segment_contact_2d(law, p, a, b, 1.0, 0.0, false, nullptr, c));
    EXPECT_FALSE(c.touch_a || c.touch_b);
    EXPECT_NEAR(c.s, t, 1e-14);
    EXPECT_NEAR(c.fp[1], law.kn * delta, 1e-9);  // overlap = F / k
    EXPECT_NEAR(c.fa[1], -(1 - t) * c.fp[1], 1e-12);
    EXPECT_NEAR(c.fb[1], -t * c.fp[1], 1e-12);
    EXPECT_NEAR(c.fp[0] + c.fa[0] + c.fb[0], 0.0, 1e-12);
  }
}

namespace {

// 300 random (P, segment) configurations with friction, dashpots, spins and a
// stored spring: forces sum to zero, and so do moments plus torques; returns how
// many touched.
int check_balance(const GranularLaw &law, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  int touched = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Disk2D a = disk(0, 0, kRb, kMb, 0.01 * u(rng), 0.01 * u(rng), 5 * u(rng));
    const Disk2D b = disk(0.007 + 0.002 * u(rng), 0.002 * u(rng), kRb * (1 + 0.2 * u(rng)), kMb, 0.01 * u(rng),
                          0.01 * u(rng), 5 * u(rng));
    const Disk2D p = disk(0.0035 + 0.006 * u(rng), 0.0055 + 0.0005 * u(rng), 0.003, 0.02, 0.05 * u(rng),
                          0.05 * u(rng), 10 * u(rng));
    double hist[kSegmentHistory] = {1e-7 * u(rng), 1e-7 * u(rng), 0, 0, 0, 0};
    SegmentContact2D c;
    if (!segment_contact_2d(law, p, a, b, trial % 3 ? 1.0 : 0.5, 1e-6, true, hist, c)) continue;
    ++touched;
    const double f = std::hypot(c.fcap[0], c.fcap[1]) + std::hypot(c.fna[0], c.fna[1]) +
                     std::hypot(c.fnb[0], c.fnb[1]);
    EXPECT_NEAR(c.fp[0] + c.fa[0] + c.fb[0], 0.0, 1e-14 * f);
    EXPECT_NEAR(c.fp[1] + c.fa[1] + c.fb[1], 0.0, 1e-14 * f);
    // sum of x cross F + torque over the three bodies
    const double lz = p.x * c.fp[1] - p.y * c.fp[0] + a.x * c.fa[1] - a.y * c.fa[0] + b.x * c.fb[1] - b.y * c.fb[0] +
                      c.tp + c.ta + c.tb;
    const double scale = f * 0.02 + std::fabs(c.tp) + std::fabs(c.ta) + std::fabs(c.tb);  // |x| < 0.02 m
    EXPECT_NEAR(lz, 0.0, 1e-13 * scale) << trial;
  }
  return touched;
}

}  // namespace

TEST(SegmentContact, MomentumAndAngularMomentumBalanceWithFriction) {
  GranularLaw law;
  law.kn = 1e7, law.kt = 1e6, law.mu = 0.4, law.gamman = 30, law.gammat = 10;
  EXPECT_GT(check_balance(law, 5), 100);
}

TEST(SegmentContact, StraightChainActsAsOneInfiniteCapsuleOverTheNodes) {
  // the disk at constant height h above a straight chain: segment terms plus
  // the pair contacts give k_n (r_p + r_b - h) normal to the chain, wherever it is
  GranularLaw law;
  law.kn = 9.9e6;
  for (double spacing : {0.00508, 0.0084}) {
    const std::vector<Disk2D> nodes = straight_chain(8, spacing, kRb, kMb);
    for (double rp : {0.002, 0.0068}) {
      const double delta = 4e-6, h = rp + kRb - delta;
      for (int k = 0; k <= 400; ++k) {
        const double x = 2 * spacing + k * 3 * spacing / 400;  // across nodes 2, 3, 4, 5
        const ChainSum s = chain_sum(law, disk(x, h, rp, 0.02), nodes, false);
        EXPECT_NEAR(s.fp[1], law.kn * delta, 1e-9 * law.kn * delta) << x;
        EXPECT_NEAR(s.fp[0], 0.0, 1e-9 * law.kn * delta) << x;
        EXPECT_NEAR(s.energy, 0.5 * law.kn * delta * delta, 1e-8 * 0.5 * law.kn * delta * delta) << x;
      }
    }
  }
}

TEST(SegmentContact, ConvexCornerOnlyTheNodeActs) {
  // chain bent at node 1 (exterior angle 30 deg); the disk outside, beyond both segments' ends
  GranularLaw law;
  law.kn = 9.9e6;
  const double s = 0.006, ang = 30.0 * M_PI / 180;
  std::vector<Disk2D> nodes = {disk(-s, 0, kRb, kMb), disk(0, 0, kRb, kMb),
                               disk(s * std::cos(ang), -s * std::sin(ang), kRb, kMb)};
  const double rp = 0.003, delta = 5e-6;
  const double dir = -ang / 2 + M_PI / 2;  // bisector of the outer normals
  const Disk2D p = disk((rp + kRb - delta) * std::cos(dir), (rp + kRb - delta) * std::sin(dir), rp, 0.02);
  const ChainSum sum = chain_sum(law, p, nodes, false);
  EXPECT_NEAR(std::hypot(sum.fp[0], sum.fp[1]), law.kn * delta, 1e-9);
  EXPECT_NEAR(sum.fp[0] / law.kn / delta, std::cos(dir), 1e-9);
}

TEST(SegmentContact, ForcesAreTheGradientOfThePotential) {
  // kt = 0, no damping: F = -dE/dx for the particle and for every node
  GranularLaw law;
  law.kn = 1e7;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 60; ++trial) {
    std::vector<Disk2D> nodes;
    for (int k = 0; k < 5; ++k) {
      const double th = 0.4 * k + 0.15 * u(rng);
      nodes.push_back(disk(0.05 * std::cos(th), 0.05 * std::sin(th), kRb * (1 + 0.1 * u(rng)), kMb));
    }
    const double th = 0.8 + 0.3 * u(rng), rr = 0.05 + (trial % 2 ? 1 : -1) * (0.0045 + 0.0008 * u(rng));
    Disk2D p = disk(rr * std::cos(th), rr * std::sin(th), 0.002, 0.02);
    const ChainSum s0 = chain_sum(law, p, nodes, false);
    if (s0.energy == 0.0) continue;
    const double e = 1e-9;
    for (int d = 0; d < 2; ++d) {
      Disk2D pp = p, pm = p;
      (d ? pp.y : pp.x) += e;
      (d ? pm.y : pm.x) -= e;
      const double g = (chain_sum(law, pp, nodes, false).energy - chain_sum(law, pm, nodes, false).energy) / (2 * e);
      EXPECT_NEAR(s0.fp[d], -g, 1e-5 * law.kn * 1e-5 + 1e-4 * std::fabs(g)) << trial;
    }
    for (size_t m = 0; m < nodes.size(); ++m)
      for (int d = 0; d < 2; ++d) {
        std::vector<Disk2D> np = nodes, nm = nodes;
        (d ? np[m].y : np[m].x) += e;
        (d ? nm[m].y : nm[m].x) -= e;
        const double g = (chain_sum(law, p, np, false).energy - chain_sum(law, p, nm, false).energy) / (2 * e);
        EXPECT_NEAR(s0.fn[3 * m + d], -g, 1e-5 * law.kn * 1e-5 + 1e-4 * std::fabs(g)) << trial << " node " << m;
      }
  }
}

TEST(SegmentContact, ForceIsContinuousAsADiskSlidesOverTheNodesOfABentChain) {
  // the paper's semicircle (r0 = 0.05 m, spacing 5.08 mm), disks inside and
  // outside on circles through the overlap; successive positions 1e-6 m apart
  GranularLaw law;
  law.kn = 9.9e6;
  const double r0 = 0.05, dth = 0.00508 / r0;
  std::vector<Disk2D> nodes;
  for (int k = 0; k < 7; ++k) nodes.push_back(disk(r0 * std::cos(k * dth), r0 * std::sin(k * dth), kRb, kMb));
  for (double rp : {0.002, 0.0068})
    for (int side : {-1, 1}) {
      // outside, deeper than the chords' sagitta r0 dth^2 / 8 = 6.5e-5 m, so the disk touches all along
      const double rr = r0 + side * (rp + kRb - (side > 0 ? 8e-5 : 5e-6));
      const int n = 20000;
      double prev[2] = {0, 0}, jump = 0;
      int touching = 0;
      for (int k = 0; k <= n; ++k) {
        const double th = 2 * dth + 2 * dth * k / n;  // over nodes 2, 3, 4
        const ChainSum s = chain_sum(law, disk(rr * std::cos(th), rr * std::sin(th), rp, 0.02), nodes, false);
        const double fr = s.fp[0] * std::cos(th) + s.fp[1] * std::sin(th);  // radial: away from the centre
        if (s.fp[0] != 0.0 || s.fp[1] != 0.0) {
          ++touching;
          EXPECT_GT(side * fr, 0.0) << rp << " " << side << " " << k;  // pushes the disk off the chain
        }
        if (k > 0) jump = std::max(jump, std::hypot(s.fp[0] - prev[0], s.fp[1] - prev[1]));
        prev[0] = s.fp[0], prev[1] = s.fp[1];
      }
      // a step of rr dth / n = 1e-6 m changes the overlap by at most 1e-6 m: |dF| <= kn 1e-6 (here <= 0.1 of it)
      EXPECT_LT(jump, 0.1 * law.kn * 1e-6) << rp << " " << side;
      EXPECT_EQ(touching, n + 1) << rp << " " << side;
    }
}

TEST(SegmentContact, FrictionIsMuTimesTheNormalForceWhenSlidingAlongAStraightChain) {
  GranularLaw law;
  law.kn = 9.9e6, law.kt = 9.9e5, law.mu = 0.3;
  const std::vector<Disk2D> nodes = straight_chain(8, 0.00508, kRb, kMb);
  const int nseg = 7;
  std::vector<std::vector<double>> hist(nseg, std::vector<double>(kSegmentHistory, 0.0));
  std::vector<std::vector<double>> pair(8, std::vector<double>(2, 0.0));
  const double rp = 0.004, delta = 3e-6, v = 0.05, dt = 1e-6;
  for (int step = 0; step < 12000; ++step) {
    const Disk2D p = disk(0.006 + v * dt * step, rp + kRb - delta, rp, 0.03, v, 0.0, 0.0);
    double fx = 0, fy = 0;
    for (int k = 0; k < nseg; ++k) {
      SegmentContact2D c;
      if (segment_contact_2d(law, p, nodes[k], nodes[k + 1], 1.0, dt, true, hist[k].data(), c))
        fx += c.fp[0], fy += c.fp[1];
    }
    for (int m = 0; m < 8; ++m) {
      DiskContact2D c;
      if (disk_contact_2d(law, p, nodes[m], dt, true, pair[m].data(), c)) fx += c.fx, fy += c.fy;
    }
    if (step > 200) {  // the spring has reached mu N (kt v dt per step)
      EXPECT_NEAR(fy, law.kn * delta, 1e-9 * law.kn * delta) << step;
      EXPECT_NEAR(fx, -law.mu * fy, 1e-9 * law.kn * delta) << step;
    }
  }
}

TEST(SegmentContact, ElasticKernelEqualsTheGeneralOne) {
  // the fast kernel of the paper's contacts against segment_contact_2d: same results
  GranularLaw law;
  law.kn = 9.9e6;
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(-1, 1);
  int touching = 0, nodes = 0, ends = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Disk2D a = disk(0.001 * u(rng), 0.001 * u(rng), kRb, kMb, u(rng), u(rng), u(rng));
    const Disk2D b = disk(0.0065 + 0.002 * u(rng), 0.002 * u(rng), kRb, kMb, u(rng), u(rng), u(rng));
    const Disk2D p = disk(0.0035 + 0.008 * u(rng), 0.0055 + 0.0015 * u(rng), 0.002 + 0.001 * u(rng), 0.02, u(rng));
    const double w = trial % 2 ? 1.0 : 0.5;
    SegmentContact2D g, e;
    const bool tg = segment_contact_2d(law, p, a, b, w, 1e-6, true, nullptr, g);
    const bool te = segment_contact_elastic_2d(law.kn, w, p.x, p.y, p.r, a.x, a.y, b.x, b.y, kRb,
                                               segment_inv_l2(a.x, a.y, b.x, b.y), e);
    ASSERT_EQ(tg, te) << trial;
    if (!tg) continue;
    ++touching;
    nodes += g.touch_a || g.touch_b;
    ends += g.s == 0.0 || g.s == 1.0;
    EXPECT_EQ(g.touch_a, e.touch_a);
    EXPECT_EQ(g.touch_b, e.touch_b);
    const double *gv[] = {g.fp, g.fa, g.fb, g.fcap, g.fna, g.fnb, g.xc}, *ev[] = {e.fp, e.fa, e.fb, e.fcap, e.fna, e.fnb, e.xc};
    for (int k = 0; k < 7; ++k)
      for (int d = 0; d < 2; ++d) EXPECT_DOUBLE_EQ(gv[k][d], ev[k][d]) << trial << " " << k;
    EXPECT_DOUBLE_EQ(g.energy, e.energy);
    EXPECT_DOUBLE_EQ(g.overlap, e.overlap);
    EXPECT_DOUBLE_EQ(g.s, e.s);
    EXPECT_EQ(e.tp, 0.0);
  }
  EXPECT_GT(touching, 500);
  EXPECT_GT(nodes, 100);
  EXPECT_GT(ends, 20);
}

TEST(SegmentContact, WeightScalesEveryTerm) {
  GranularLaw law;
  law.kn = 1e7;
  const Disk2D a = disk(0, 0, kRb, kMb), b = disk(0.006, 0, kRb, kMb), p = disk(0.001, 0.005, 0.003, 0.02);
  SegmentContact2D one, half;
  ASSERT_TRUE(segment_contact_2d(law, p, a, b, 1.0, 0, false, nullptr, one));
  ASSERT_TRUE(segment_contact_2d(law, p, a, b, 0.5, 0, false, nullptr, half));
  ASSERT_TRUE(one.touch_a);
  EXPECT_DOUBLE_EQ(half.fp[1], 0.5 * one.fp[1]);
  EXPECT_DOUBLE_EQ(half.fa[1], 0.5 * one.fa[1]);
  EXPECT_DOUBLE_EQ(half.energy, 0.5 * one.energy);
}

TEST(SegmentContact, NoTouchClearsTheHistory) {
  GranularLaw law;
  law.kn = 1e7, law.kt = 1e6, law.mu = 0.5;
  double hist[kSegmentHistory] = {1, 2, 3, 4, 5, 6};
  SegmentContact2D c;
  EXPECT_FALSE(segment_contact_2d(law, disk(0.003, 0.01, 0.003, 0.02), disk(0, 0, kRb, kMb), disk(0.006, 0, kRb, kMb),
                                  1.0, 1e-6, true, hist, c));
  for (double h : hist) EXPECT_EQ(h, 0.0);
}

TEST(SegmentTimestep, RowsBoundTheExactHighestFrequency) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 200; ++trial) {
    const double kn = 1e7, kt = trial % 2 ? 0.0 : 3e6 * u(rng), s = u(rng);
    const double m[3] = {0.001 + 0.05 * u(rng), 0.001 + 0.02 * u(rng), 0.001 + 0.02 * u(rng)};
    const double r[3] = {0.002 + 0.005 * u(rng), 0.0025, 0.0025};
    const double in[3] = {0.5 * m[0] * r[0] * r[0], 0.5 * m[1] * r[1] * r[1], 0.5 * m[2] * r[2] * r[2]};
    const double lp = r[0], lv = r[1];
    const double th = 6.28 * u(rng), nx = std::cos(th), ny = std::sin(th), tx = -ny, ty = nx;
    // exact: K = J^T (kn gn gn^T + kt gt gt^T) J on (uPx uPy thP uAx uAy thA uBx uBy thB)
    double gn[9] = {nx, ny, 0, -(1 - s) * nx, -(1 - s) * ny, 0, -s * nx, -s * ny, 0};
    double gt[9] = {tx, ty, -lp, -(1 - s) * tx, -(1 - s) * ty, -(1 - s) * lv, -s * tx, -s * ty, -s * lv};
    const double mass[9] = {m[0], m[0], in[0], m[1], m[1], in[1], m[2], m[2], in[2]};
    std::vector<double> a(81);
    for (int i = 0; i < 9; ++i)
      for (int j = 0; j < 9; ++j)
        a[9 * i + j] = (kn * gn[i] * gn[j] + kt * gt[i] * gt[j]) / std::sqrt(mass[i] * mass[j]);
    const double exact = soilbag_test::largest_eigenvalue(a, 9);
    const LinkBlocks k = link_blocks(kn, kt, lp, lv);
    double bound = 0.0;
    for (int which = 0; which < 3; ++which) {
      ParticleRows rows(m[which], in[which]);
      add_segment_rows(rows, which, k, nullptr, s, m, in, SpringRef{});
      bound = std::max({bound, rows.ku.sum, rows.kth.sum});
    }
    EXPECT_GE(bound, exact * (1 - 1e-9)) << trial;
    EXPECT_LT(bound, 6 * exact) << trial;
  }
  // a light disk on a heavy segment: the bound is the disk's own spring, 2 sqrt(m/k) exactly
  const double m[3] = {0.01, 1e16, 1e16}, in[3] = {1e-7, 1e16, 1e16};
  ParticleRows rows(m[0], in[0]);
  add_segment_rows(rows, 0, link_blocks(1e7, 0.0, 0.003, 0.0025), nullptr, 0.4, m, in, SpringRef{});
  EXPECT_NEAR(verlet_limit(rows.ku.sum), spring_limit(0.01, 1e7), 1e-6 * spring_limit(0.01, 1e7));
}

TEST(PointGrid, VisitsEveryPointNearASegment) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  std::vector<double> xy;
  for (int k = 0; k < 3000; ++k) xy.insert(xy.end(), {u(rng), 0.3 * u(rng), 0.0});
  PointGrid grid;
  grid.build(xy.data(), 3, 3000, 0.012);
  for (int trial = 0; trial < 300; ++trial) {
    const double ax = u(rng), ay = 0.3 * u(rng), bx = ax + 0.05 * u(rng), by = ay + 0.05 * u(rng), reach = 0.012;
    std::set<int> seen, expect;
    grid.visit_near_segment(ax, ay, bx, by, reach, [&](int k) {
      if (segment_distance(xy[3 * k], xy[3 * k + 1], ax, ay, bx, by) < reach) seen.insert(k);
    });
    for (int k = 0; k < 3000; ++k)
      if (segment_distance(xy[3 * k], xy[3 * k + 1], ax, ay, bx, by) < reach) expect.insert(k);
    EXPECT_EQ(seen, expect) << trial;
  }
  PointGrid empty;
  empty.build(xy.data(), 3, 0, 0.01);
  int calls = 0;
  empty.visit_near_segment(0, 0, 1, 1, 1, [&](int) { ++calls; });
  EXPECT_EQ(calls, 0);
}

// LAMMPS' arithmetic (law.arithmetic = kLammps: the node terms replicate pair
// granular's contacts), against hand values of LAMMPS' linear_history rules.
namespace {
GranularLaw lammps_law(double kn, double kt, double mu, double gamman = 0.0, double x_gammat = 0.0) {
  GranularLaw law;
  law.kn = kn, law.kt = kt, law.mu = mu, law.gamman = gamman;
  law.x_gammat = x_gammat, law.gammat = x_gammat * gamman;
  law.arithmetic = Arithmetic::kLammps;
  return law;
}
}  // namespace

TEST(DiskContactLammps, RollingSlipAtTheFullRadiusTorqueAtTheContactPoint) {
  // i spins at w on j below it (n = +y): the spring grows by (v + r_i w) dt in
  // LAMMPS, by (v + (r_i - delta/2) w) dt in LIGGGHTS; both apply the torque
  // at r - delta/2
  const double delta = 2e-6, dt = 1e-6, r1 = 0.004, r2 = 0.0025, v = 0.01, w = 3.0;
  const Disk2D i = disk(0, r1 + r2 - delta, r1, 0.03, v, 0.0, w), j = disk(0, 0, r2, 0.01);
  GranularLaw lmp = lammps_law(1e7, 2e6, 0.3), lig = lmp;
  lig.arithmetic = Arithmetic::kLiggghts;
  double sl[2] = {0, 0}, sg[2] = {0, 0};
  DiskContact2D cl, cg;
  ASSERT_TRUE(disk_contact_2d(lmp, i, j, dt, true, sl, cl));
  ASSERT_TRUE(disk_contact_2d(lig, i, j, dt, true, sg, cg));
  EXPECT_NEAR(sl[0], (v + r1 * w) * dt, 1e-22);
  EXPECT_NEAR(sg[0], (v + (r1 - 0.5 * delta) * w) * dt, 1e-22);
  EXPECT_NEAR(cl.fx, -lmp.kt * (v + r1 * w) * dt, 1e-13);
  EXPECT_NEAR(cl.ti, (r1 - 0.5 * delta) * cl.fx, 1e-16);
  EXPECT_NEAR(cl.tj, (r2 - 0.5 * delta) * cl.fx, 1e-16);
  EXPECT_NEAR(cl.fy, lmp.kn * delta, 1e-9);
}

TEST(DiskContactLammps, SpringTurnedAtItsLengthThenIncremented) {
  // a spring with a normal part (the pair rotated): LAMMPS turns it onto the
  // tangent plane at its old length, then adds v dt; LIGGGHTS adds, then
  // projects (shortens)
  const double delta = 2e-6, dt = 1e-6, r1 = 0.004, r2 = 0.0025;
  const Disk2D i = disk(0, r1 + r2 - delta, r1, 0.03), j = disk(0, 0, r2, 0.01);  // at rest, n = +y
  GranularLaw lmp = lammps_law(1e7, 2e6, 0.3), lig = lmp;
  lig.arithmetic = Arithmetic::kLiggghts;
  const double h0[2] = {3e-7, 4e-7};  // length 5e-7, normal part 4e-7
  double sl[2] = {h0[0], h0[1]}, sg[2] = {h0[0], h0[1]};
  DiskContact2D c;
  ASSERT_TRUE(disk_contact_2d(lmp, i, j, dt, true, sl, c));
  EXPECT_NEAR(sl[0], 5e-7, 1e-21);
  EXPECT_NEAR(sl[1], 0.0, 1e-21);
  ASSERT_TRUE(disk_contact_2d(lig, i, j, dt, true, sg, c));
  EXPECT_NEAR(sg[0], 3e-7, 1e-21);
  EXPECT_NEAR(sg[1], 0.0, 1e-21);
  // a normal part below 1e-10 of the Coulomb limit over kt: LAMMPS leaves it
  const double tiny = 1e-11 * lmp.mu * lmp.kn * delta / lmp.kt;
  double st[2] = {3e-7, tiny};
  ASSERT_TRUE(disk_contact_2d(lmp, i, j, dt, true, st, c));
  EXPECT_EQ(st[0], 3e-7);
  EXPECT_EQ(st[1], tiny);
}

TEST(DiskContactLammps, CoulombLimitOnSpringPlusDashpot) {
  // sliding: |F_t| = mu |F_n| with the dashpot inside the limit, and the spring
  // reset to -(F_crit t + c_t v_t) / k_t (LAMMPS); without sliding the dashpot adds
  const double delta = 2e-6, dt = 1e-6, r1 = 0.004, r2 = 0.0025, m1 = 0.03, m2 = 0.01, meff = m1 * m2 / (m1 + m2);
  const double v = 0.05;
  GranularLaw law = lammps_law(1e7, 2e6, 0.3, 40.0, 0.5);
  const Disk2D i = disk(0, r1 + r2 - delta, r1, m1, v, 0.0), j = disk(0, 0, r2, m2);
  const double fn = law.kn * delta, ct = 0.5 * 40.0 * meff;
  double sh[2] = {0, 0};
  DiskContact2D c;
  ASSERT_TRUE(disk_contact_2d(law, i, j, dt, true, sh, c));
  EXPECT_FALSE(c.sliding);
  EXPECT_NEAR(c.fx, -law.kt * v * dt - ct * v, 1e-12);
  for (int k = 0; k < 400; ++k) disk_contact_2d(law, i, j, dt, true, sh, c);
  EXPECT_TRUE(c.sliding);
  EXPECT_NEAR(c.fx, -law.mu * fn, 1e-12);
  EXPECT_NEAR(sh[0], (law.mu * fn - ct * v) / law.kt, 1e-18);
}

TEST(SegmentContactLammps, MomentumBalanceAndStraightChainOverTheNodes) {
  EXPECT_GT(check_balance(lammps_law(1e7, 1e6, 0.4, 30, 1.0 / 3.0), 7), 100);
  // the normal law is the engines' common one: a straight chain acts as one capsule
  GranularLaw elastic = lammps_law(9.9e6, 0.0, 0.0);
  const std::vector<Disk2D> nodes = straight_chain(8, 0.0084, kRb, kMb);
  const double rp = 0.002, delta = 4e-6, h = rp + kRb - delta;
  for (int k = 0; k <= 200; ++k) {
    const ChainSum s = chain_sum(elastic, disk(2 * 0.0084 + k * 3 * 0.0084 / 200, h, rp, 0.02), nodes, false);
    EXPECT_NEAR(s.fp[1], elastic.kn * delta, 1e-9 * elastic.kn * delta);
    EXPECT_NEAR(s.fp[0], 0.0, 1e-9 * elastic.kn * delta);
  }
}

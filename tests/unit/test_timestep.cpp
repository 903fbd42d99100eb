// Critical time step estimates (src_fix/core/timestep.h) against exact
// eigenfrequencies and against velocity Verlet itself.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "eigen_helpers.h"
#include "timestep.h"

using namespace soilbag::core;

// Largest amplitude reached by velocity Verlet on m x'' = -k x - c x'.
static double verlet_growth(double m, double k, double c, double dt, int steps) {
  double x = 1.0, v = 0.0, f = -k * x;
  double biggest = 0.0;
  for (int s = 0; s < steps; ++s) {
    v += 0.5 * dt * f / m;
    x += dt * v;
    f = -k * x - c * v;  // damping on the half-step velocity, as LIGGGHTS' pair styles do
    v += 0.5 * dt * f / m;
    biggest = std::max(biggest, std::fabs(x));
  }
  return biggest;
}

TEST(Timestep, SpringLimitSeparatesStableFromUnstableVerlet) {
  const double m = 0.3, k = 5e5;
  const double limit = spring_limit(m, k);
  EXPECT_DOUBLE_EQ(limit, 2.0 * std::sqrt(m / k));
  EXPECT_LT(verlet_growth(m, k, 0.0, 0.99 * limit, 20000), 10.0);
  EXPECT_GT(verlet_growth(m, k, 0.0, 1.01 * limit, 20000), 1e6);
}

TEST(Timestep, DampedLimitSeparatesStableFromUnstable) {
  const double m = 0.3, k = 5e5, beta = 0.2;
  const double c = 2.0 * beta * std::sqrt(k * m);
  const double limit = spring_limit(m, k, beta);
  EXPECT_NEAR(limit / spring_limit(m, k), std::sqrt(1.04) - 0.2, 1e-15);
  EXPECT_LT(verlet_growth(m, k, c, 0.99 * limit, 20000), 10.0);
  EXPECT_GT(verlet_growth(m, k, c, 1.01 * limit, 20000), 1e6);
}

TEST(Timestep, PairLimitUsesReducedMass) {
  EXPECT_DOUBLE_EQ(pair_limit(2.0, 2.0, 8.0), 2.0 * std::sqrt(1.0 / 8.0));
  EXPECT_DOUBLE_EQ(pair_limit(1.0, kInfiniteMass, 4.0), spring_limit(1.0, 4.0));
}

TEST(Timestep, NoStiffnessNoLimit) {
  EXPECT_TRUE(std::isinf(spring_limit(1.0, 0.0)));
  EXPECT_TRUE(std::isinf(verlet_limit(0.0)));
  DofRow r(1.0);
  r.add_spring(0.0, 1.0);
  EXPECT_EQ(r.omega2_bound(), 0.0);
}

TEST(Timestep, GershgorinIsExactForEqualPairAndGroundSpring) {
  DofRow a(2.0), b(2.0), c(3.0);
  a.add_spring(10.0, 2.0);
  b.add_spring(10.0, 2.0);
  c.add_spring(6.0, kInfiniteMass);
  EXPECT_DOUBLE_EQ(a.omega2_bound(), 10.0 * (1.0 / 2.0 + 1.0 / 2.0));  // exact: k (1/m1 + 1/m2)
  EXPECT_DOUBLE_EQ(c.omega2_bound(), 2.0);                              // exact: k/m
}

// Free-free chain of n equal masses: omega_max^2 = (2k/m)(1 + cos(pi/n)).
TEST(Timestep, GershgorinBoundsAChainFromAboveAndTightly) {
  const double m = 0.01, k = 5e5;
  for (int n : {3, 10, 180}) {
    double worst = 0.0;
    for (int i = 0; i < n; ++i) {
      DofRow r(m);
      if (i > 0) r.add_spring(k, m);
      if (i < n - 1) r.add_spring(k, m);
      worst = std::max(worst, r.omega2_bound());
    }
    const double exact = 2.0 * k / m * (1.0 + std::cos(M_PI / n));
    EXPECT_GE(worst, exact * (1 - 1e-12)) << n;
    EXPECT_LE(worst, exact * 1.34) << n;  // n = 3: 4 / 3 = 1.333
  }
}

// Unequal masses: the bound must stay above the exact frequency of every
// random 3-body chain (eigenvalues of the 3x3 matrix by the characteristic cubic).
TEST(Timestep, GershgorinIsSafeForUnequalMasses) {
  const double masses[][3] = {{1, 10, 100}, {5, 0.1, 5}, {0.3, 0.3, 7}};
  for (const auto &mm : masses) {
    const double k1 = 3.0, k2 = 11.0;  // springs 0-1 and 1-2
    // A = M^-1/2 K M^-1/2
    const double a00 = k1 / mm[0], a11 = (k1 + k2) / mm[1], a22 = k2 / mm[2];
    const double a01 = -k1 / std::sqrt(mm[0] * mm[1]), a12 = -k2 / std::sqrt(mm[1] * mm[2]);
    // largest root of det(A - l I) by bisection
    auto det = [&](double l) {
      return (a00 - l) * ((a11 - l) * (a22 - l) - a12 * a12) - a01 * a01 * (a22 - l);
    };
    double lo = 0.0, hi = 10.0 * (a00 + a11 + a22);
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (lo + hi);
      (det(mid) > 0) == (det(hi) > 0) ? hi = mid : lo = mid;
    }
    DofRow r0(mm[0]), r1(mm[1]), r2(mm[2]);
    r0.add_spring(k1, mm[1]);
    r1.add_spring(k1, mm[0]);
    r1.add_spring(k2, mm[2]);
    r2.add_spring(k2, mm[1]);
    const double bound = std::max({r0.omega2_bound(), r1.omega2_bound(), r2.omega2_bound()});
    EXPECT_GE(bound, lo * (1 - 1e-9));
  }
}

TEST(Timestep, LimitRemembersTheSmallestAndItsLabel) {
  TimestepLimit lim;
  lim.consider(3e-5, "soil contact");
  lim.consider(1e-5, "bond rotation");
  lim.consider(2e-5, "wall");
  EXPECT_DOUBLE_EQ(lim.dt, 1e-5);
  EXPECT_EQ(lim.what, "bond rotation");
}

TEST(Timestep, Verdicts) {
  EXPECT_EQ(judge_timestep(1e-6, 1e-5, 0.5), TimestepVerdict::kOk);
  EXPECT_EQ(judge_timestep(6e-6, 1e-5, 0.5), TimestepVerdict::kWarn);
  EXPECT_EQ(judge_timestep(1e-5, 1e-5, 0.5), TimestepVerdict::kUnstable);
  EXPECT_EQ(judge_timestep(2e-5, 1e-5, 0.5), TimestepVerdict::kUnstable);
}


TEST(Timestep, DampedLimitFromBoundsMatchesTheDampingRatioForm) {
  const double omega2 = 4e10;
  for (double beta : {0.0, 0.05, 0.2, 1.0}) {
    const double gamma = 2.0 * beta * std::sqrt(omega2);
    EXPECT_NEAR(damped_verlet_limit(omega2, gamma) / verlet_limit(omega2, beta), 1.0, 1e-14) << beta;
  }
  EXPECT_TRUE(std::isinf(damped_verlet_limit(0.0, 5.0)));
}

TEST(Timestep, LinkSidesAddUpToBothRows) {
  const LinkBlocks b = link_blocks(5e8, 5e7, 0.003, 0.004, 0.7, 0.1);
  DofRow ua(0.02), tha(1e-7), ub(0.03), thb(2e-7);
  add_link_rows(b, ua, tha, ub, thb);
  DofRow ua2(0.02), tha2(1e-7), ub2(0.03), thb2(2e-7);
  add_link_side(b, false, ua2, tha2, 0.03, 2e-7);
  add_link_side(b, true, ub2, thb2, 0.02, 1e-7);
  EXPECT_DOUBLE_EQ(ua.sum, ua2.sum);
  EXPECT_DOUBLE_EQ(tha.sum, tha2.sum);
  EXPECT_DOUBLE_EQ(ub.sum, ub2.sum);
  EXPECT_DOUBLE_EQ(thb.sum, thb2.sum);
  // a wall is a body of infinite mass: only the diagonal blocks remain
  DofRow u(0.02), th(1e-7);
  add_link_side(link_blocks(1e6, 2e5, 0.003, 0.0), false, u, th, kInfiniteMass, kInfiniteMass);
  EXPECT_DOUBLE_EQ(u.sum, 1e6 / 0.02 + 2e5 * 0.003 / std::sqrt(0.02 * 1e-7));
  EXPECT_DOUBLE_EQ(th.sum, 2e5 * 0.003 * 0.003 / 1e-7 + 2e5 * 0.003 / std::sqrt(0.02 * 1e-7));
}

TEST(Timestep, ParticleRowsRememberTheLargestSpring) {
  ParticleRows r(0.02, 1e-7);
  SpringRef soft{SpringKind::kContact, 0, 7}, stiff{SpringKind::kBond, 2, 9};
  r.add(link_blocks(1e6, 0, 0.003, 0.003), nullptr, false, 0.02, 1e-7, soft);
  r.add(link_blocks(5e8, 0, 0.003, 0.003), nullptr, true, 0.02, 1e-7, stiff);
  EXPECT_EQ(r.ref_u.kind, SpringKind::kBond);
  EXPECT_EQ(r.ref_u.partner, 9);
  EXPECT_DOUBLE_EQ(r.ku.sum, (1e6 + 5e8) * 2.0 / 0.02);
  EXPECT_EQ(r.cu.sum, 0.0);
  const RowsSummary s = summarize({ParticleRows(1.0, 1.0), r});
  EXPECT_EQ(s.index, 1);
  EXPECT_FALSE(s.rotation);
  EXPECT_DOUBLE_EQ(s.omega2, r.ku.sum);
}

namespace {

// A random 2D cluster of disks with linear contacts (normal kn along the line
// of centres, tangential kt at the contact point, which couples translation and
// rotation) and normal dashpots: the exact linear system, DOFs x, y, theta per disk.
struct Cluster {
  int n = 0;
  std::vector<double> x, y, r, m, inertia;
  std::vector<double> k, c;  // 3n x 3n stiffness and damping matrices
  std::vector<ParticleRows> rows;
  int contacts = 0;
};

Cluster make_cluster(int n, double kn, double kt, double beta, unsigned seed) {
  Cluster cl;
  cl.n = n;
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> size(0.0017, 0.0067), u(0.0, 1.0);
  // disks placed one by one touching two disks of the cluster (a dense packing, coordination ~4)
  auto clear_of_all = [&](double xi, double yi, double ri, int skip1, int skip2) {
    for (size_t q = 0; q < cl.x.size(); ++q)
      if (static_cast<int>(q) != skip1 && static_cast<int>(q) != skip2 &&
          std::hypot(xi - cl.x[q], yi - cl.y[q]) < 0.99 * (ri + cl.r[q]))
        return false;
    return true;
  };
  while (static_cast<int>(cl.x.size()) < n) {
    const int i = static_cast<int>(cl.x.size());
    const double ri = size(gen);
    double xi = 0.0, yi = 0.0;
    bool placed = i == 0;
    if (i == 1) xi = cl.r[0] + ri, placed = true;
    for (int attempt = 0; attempt < 2000 && !placed; ++attempt) {
      const int j = static_cast<int>(u(gen) * i), k = static_cast<int>(u(gen) * i);
      if (j == k) continue;
      // circle intersection: |p - xj| = rj + ri, |p - xk| = rk + ri
      const double dx = cl.x[k] - cl.x[j], dy = cl.y[k] - cl.y[j], d = std::hypot(dx, dy);
      const double a1 = cl.r[j] + ri, a2 = cl.r[k] + ri;
      if (d >= a1 + a2 || d <= std::fabs(a1 - a2)) continue;
      const double along = (a1 * a1 - a2 * a2 + d * d) / (2 * d), h = std::sqrt(a1 * a1 - along * along);
      const double side = u(gen) < 0.5 ? 1.0 : -1.0;
      xi = cl.x[j] + along * dx / d - side * h * dy / d;
      yi = cl.y[j] + along * dy / d + side * h * dx / d;
      placed = clear_of_all(xi, yi, ri, j, k);
    }
    if (!placed) continue;
    cl.x.push_back(xi);
    cl.y.push_back(yi);
    cl.r.push_back(ri);
    cl.m.push_back(M_PI * ri * ri * 2650.0);
    cl.inertia.push_back(0.5 * cl.m.back() * ri * ri);
  }
  const int dof = 3 * n;
  cl.k.assign(dof * dof, 0.0);
  cl.c.assign(dof * dof, 0.0);
  for (int i = 0; i < n; ++i) cl.rows.emplace_back(cl.m[i], cl.inertia[i]);
  auto add_outer = [&](std::vector<double> &mat, const std::vector<double> &g, double s) {
    for (int p = 0; p < dof; ++p)
      for (int q = 0; q < dof; ++q) mat[p * dof + q] += s * g[p] * g[q];
  };
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const double dx = cl.x[j] - cl.x[i], dy = cl.y[j] - cl.y[i], d = std::hypot(dx, dy);
      if (d >= 1.0001 * (cl.r[i] + cl.r[j])) continue;
      ++cl.contacts;
      const double nx = dx / d, ny = dy / d, tx = -ny, ty = nx;
      const double li = cl.r[i], lj = cl.r[j];
      std::vector<double> gn(dof, 0.0), gt(dof, 0.0);
      gn[3 * i] = -nx, gn[3 * i + 1] = -ny, gn[3 * j] = nx, gn[3 * j + 1] = ny;
      gt[3 * i] = -tx, gt[3 * i + 1] = -ty, gt[3 * i + 2] = -li;
      gt[3 * j] = tx, gt[3 * j + 1] = ty, gt[3 * j + 2] = -lj;
      add_outer(cl.k, gn, kn);
      add_outer(cl.k, gt, kt);
      const double meff = cl.m[i] * cl.m[j] / (cl.m[i] + cl.m[j]);
      const double cn = 2.0 * beta * std::sqrt(meff * kn);
      add_outer(cl.c, gn, cn);
      const LinkBlocks kb = link_blocks(kn, kt, li, lj), cb = link_blocks(cn, 0.0, li, lj);
      const SpringRef ref{SpringKind::kContact, 0, j};
      cl.rows[i].add(kb, &cb, false, cl.m[j], cl.inertia[j], ref);
      cl.rows[j].add(kb, &cb, true, cl.m[i], cl.inertia[i], ref);
    }
  return cl;
}

// Largest amplitude of velocity Verlet on M x'' = -K x - C v, the dashpot force
// on the half-step velocity (as the engine's pair styles compute it).
double cluster_growth(const Cluster &cl, double dt, int steps) {
  const int dof = 3 * cl.n;
  std::vector<double> x(dof), v(dof, 0.0), f(dof), mass(dof);
  std::mt19937 gen(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int p = 0; p < dof; ++p) {
    mass[p] = p % 3 == 2 ? cl.inertia[p / 3] : cl.m[p / 3];
    x[p] = 1e-6 * u(gen) * (p % 3 == 2 ? 1.0 / cl.r[p / 3] : 1.0);
  }
  auto force = [&]() {
    for (int p = 0; p < dof; ++p) {
      double s = 0.0;
      for (int q = 0; q < dof; ++q) s -= cl.k[p * dof + q] * x[q] + cl.c[p * dof + q] * v[q];
      f[p] = s;
    }
  };
  force();
  double biggest = 0.0;
  for (int s = 0; s < steps; ++s) {
    for (int p = 0; p < dof; ++p) v[p] += 0.5 * dt * f[p] / mass[p], x[p] += dt * v[p];
    force();
    for (int p = 0; p < dof; ++p) v[p] += 0.5 * dt * f[p] / mass[p];
    for (int p = 0; p < dof; ++p) biggest = std::max(biggest, std::fabs(p % 3 == 2 ? x[p] * cl.r[p / 3] : x[p]));
  }
  return biggest;
}

double exact_undamped_limit(const Cluster &cl) {
  const int dof = 3 * cl.n;
  std::vector<double> a(cl.k);
  for (int p = 0; p < dof; ++p)
    for (int q = 0; q < dof; ++q) {
      const double mp = p % 3 == 2 ? cl.inertia[p / 3] : cl.m[p / 3];
      const double mq = q % 3 == 2 ? cl.inertia[q / 3] : cl.m[q / 3];
      a[p * dof + q] /= std::sqrt(mp * mq);
    }
  return verlet_limit(soilbag_test::largest_eigenvalue(a, dof));
}

double estimate(const Cluster &cl) {
  const RowsSummary s = summarize(cl.rows);
  return damped_verlet_limit(s.omega2, s.gamma);
}

}  // namespace

// The paper's soil (kn 5e8, kt 5e7, diameters 3.4-13.4 mm, rho 2650): the
// block Gershgorin bound over all contacts of each disk, with the tangential
// spring's rotational coupling, is never above the exact limit and is within
// a factor ~2 of it; velocity Verlet on the same linear system confirms the
// exact limit (an independent check of the eigenvalue).
TEST(Timestep, ContactClusterEstimateIsSafeAndTight) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const Cluster cl = make_cluster(24, 5e8, 5e7, 0.0, seed);
    const double exact = exact_undamped_limit(cl), est = estimate(cl);
    std::printf("seed %u: %d contacts, exact limit %.4g s, estimate %.4g s (ratio %.3f)\n", seed, cl.contacts, exact,
                est, est / exact);
    EXPECT_LE(est, exact * (1 + 1e-12));
    EXPECT_GE(est, 0.4 * exact);
    EXPECT_LT(cluster_growth(cl, 0.98 * exact, 20000), 1e-5);
    EXPECT_GT(cluster_growth(cl, 1.02 * exact, 20000), 1e-3);
  }
}

// With normal dashpots (beta 0.2 of the pair's reduced mass, not proportional
// to the stiffness) the damped estimate stays below the threshold found by
// bisection on velocity Verlet itself.
TEST(Timestep, DampedContactClusterEstimateIsBelowTheObservedThreshold) {
  const Cluster cl = make_cluster(16, 5e8, 5e7, 0.2, 4);
  const double est = estimate(cl);
  double lo = 0.5 * est, hi = 4.0 * est;
  ASSERT_LT(cluster_growth(cl, lo, 20000), 1e-5);
  ASSERT_GT(cluster_growth(cl, hi, 20000), 1e-3);
  for (int it = 0; it < 12; ++it) {
    const double mid = 0.5 * (lo + hi);
    (cluster_growth(cl, mid, 10000) < 1e-5 ? lo : hi) = mid;
  }
  std::printf("damped cluster: estimate %.4g s, observed threshold %.4g s (ratio %.3f), undamped exact %.4g s\n", est,
              lo, est / lo, exact_undamped_limit(cl));
  EXPECT_LT(est, lo);
  EXPECT_GT(est, 0.3 * lo);
}

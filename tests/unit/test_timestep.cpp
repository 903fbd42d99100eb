// Critical time step estimates (src_fix/core/timestep.h) against exact
// eigenfrequencies and against velocity Verlet itself.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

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

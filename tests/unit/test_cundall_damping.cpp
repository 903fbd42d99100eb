// Unit tests of the engine-free Cundall damping rule (src_fix/core/cundall_damping.h).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "cundall_damping.h"

using namespace soilbag::core;

TEST(CundallDamping, OpposesVelocityWithFractionOfForceMagnitude) {
  EXPECT_DOUBLE_EQ(cundall_damping_force(10.0, 2.0, 0.3), -3.0);
  EXPECT_DOUBLE_EQ(cundall_damping_force(-10.0, 2.0, 0.3), -3.0);
  EXPECT_DOUBLE_EQ(cundall_damping_force(10.0, -2.0, 0.3), 3.0);
  EXPECT_DOUBLE_EQ(cundall_damping_force(-10.0, -1e-300, 0.3), 3.0);
}

TEST(CundallDamping, NothingAtRestOrWithoutForceOrAtZeroAlpha) {
  EXPECT_EQ(cundall_damping_force(10.0, 0.0, 0.3), 0.0);
  EXPECT_EQ(cundall_damping_force(0.0, 5.0, 0.3), 0.0);
  EXPECT_EQ(cundall_damping_force(10.0, 5.0, 0.0), 0.0);
}

TEST(CundallDamping, AlphaRangeIsHalfOpenUnitInterval) {
  EXPECT_TRUE(cundall_alpha_valid(0.0));
  EXPECT_TRUE(cundall_alpha_valid(0.999));
  EXPECT_FALSE(cundall_alpha_valid(1.0));
  EXPECT_FALSE(cundall_alpha_valid(-1e-12));
  EXPECT_FALSE(cundall_alpha_valid(std::nan("")));
}

TEST(CundallDamping, NeverReversesForceAndNeverAddsEnergy) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0), a(0.0, 0.999);
  for (int n = 0; n < 10000; ++n) {
    const double f = 100.0 * u(rng), v = u(rng), alpha = a(rng);
    const double fd = cundall_damping_force(f, v, alpha);
    EXPECT_LE(fd * v, 0.0);
    EXPECT_GE((f + fd) * f, 0.0);  // same sign as f or zero
    EXPECT_LE(std::fabs(fd), alpha * std::fabs(f) * (1 + 1e-15));
  }
}

TEST(CundallDamping, DampDofUpdatesForceAndSplitsWorkByHalfKick) {
  double f = 8.0;
  const double v = 0.5, alpha = 0.25, dt = 1e-3, h = 0.1;  // h = dt/(2m)
  DampingSums sums;
  cundall_damp_dof(f, v, alpha, h, sums);
  EXPECT_DOUBLE_EQ(f, 6.0);  // 8 - 0.25*8
  // half kicks 0.5 -> 1.1 (ends this step) and 1.1 -> 1.7 (starts the next);
  // work of F_d = -2 over each: F_d * dt/2 * mean velocity
  const DampedWork w = damped_work(sums, dt, false);
  EXPECT_DOUBLE_EQ(w.now, 2.0 * 0.5 * dt * 0.8);
  EXPECT_DOUBLE_EQ(w.next, 2.0 * 0.5 * dt * 1.4);
  const DampedWork s = damped_work(sums, dt, /*synchronous=*/true);
  EXPECT_EQ(s.now, 0.0);                           // a setup ends no half kick
  EXPECT_DOUBLE_EQ(s.next, 2.0 * 0.5 * dt * 0.8);  // 0.5 -> 1.1
}

TEST(CundallDamping, SumsAddUpOverDofs) {
  double f1 = 8.0, f2 = -3.0;
  DampingSums both, one, two;
  double g1 = f1, g2 = f2;
  cundall_damp_dof(f1, 0.5, 0.25, 0.1, both);
  cundall_damp_dof(f2, 0.2, 0.25, 0.3, both);
  cundall_damp_dof(g1, 0.5, 0.25, 0.1, one);
  cundall_damp_dof(g2, 0.2, 0.25, 0.3, two);
  EXPECT_DOUBLE_EQ(both.fv, one.fv + two.fv);
  EXPECT_DOUBLE_EQ(both.fk, one.fk + two.fk);
}

// A mass on a linear spring, integrated by velocity Verlet exactly as LIGGGHTS
// does (half kick, drift, force, damping, half kick).  Independent answer: on the
// way out the damping adds to the restoring force (stiffness k(1+a)), on the way
// in it subtracts (k(1-a)), so energy arguments per quarter cycle give
//   A_{n+1} / A_n = sqrt((1-a)/(1+a))   per half cycle (extremum to extremum).
struct Oscillator {
  double m, k, alpha, dt, x, v, f, dissipated = 0.0, pending = 0.0;
  void setup() {
    f = -k * x;
    DampingSums s;
    cundall_damp_dof(f, v, alpha, 0.5 * dt / m, s);
    pending = damped_work(s, dt, true).next;
  }
  void step() {
    v += 0.5 * dt * f / m;
    x += dt * v;
    f = -k * x;
    DampingSums s;
    cundall_damp_dof(f, v, alpha, 0.5 * dt / m, s);
    const DampedWork w = damped_work(s, dt, false);
    dissipated += pending + w.now;
    pending = w.next;
    v += 0.5 * dt * f / m;
  }
};

static std::vector<double> extrema(Oscillator &o, int steps) {
  std::vector<double> peaks;
  double prev2 = o.x, prev1 = o.x;
  for (int s = 0; s < steps; ++s) {
    o.step();
    if (s > 1 && std::fabs(prev1) >= std::fabs(prev2) && std::fabs(prev1) > std::fabs(o.x))
      peaks.push_back(std::fabs(prev1));
    prev2 = prev1;
    prev1 = o.x;
  }
  return peaks;
}

TEST(CundallDamping, OscillatorDecaysByAnalyticAmplitudeLaw) {
  for (double alpha : {0.05, 0.3, 0.7}) {
    const double m = 2.0, k = 800.0, period = 2 * M_PI * std::sqrt(m / k);
    Oscillator o{m, k, alpha, period / 4000, 0.0, 1.0, 0.0};
    o.setup();
    const std::vector<double> peaks = extrema(o, 4000 * 6);
    ASSERT_GE(peaks.size(), 6u) << "alpha " << alpha;
    // First extremum from v0 at x = 0: (1/2) m v0^2 = (1/2) k (1+a) A1^2.
    EXPECT_NEAR(peaks[0], 1.0 * std::sqrt(m / (k * (1 + alpha))), 2e-3 * peaks[0]);
    const double ratio = std::sqrt((1 - alpha) / (1 + alpha));
    for (size_t n = 1; n < 6; ++n)
      EXPECT_NEAR(peaks[n] / peaks[n - 1], ratio, 2e-3 * ratio) << "alpha " << alpha << " n " << n;
  }
}

// E_kin + E_spring + dissipated is conserved to O(dt^2): halving dt cuts the
// worst imbalance about four-fold.
static double worst_imbalance(int steps_per_period) {
  const double m = 1.0, k = 100.0, period = 2 * M_PI * std::sqrt(m / k);
  Oscillator o{m, k, 0.3, period / steps_per_period, 0.0, 1.0, 0.0};
  o.setup();
  const double e0 = 0.5 * m * o.v * o.v;
  double worst = 0.0;
  for (int s = 0; s < 5 * steps_per_period; ++s) {
    o.step();
    const double e = 0.5 * m * o.v * o.v + 0.5 * k * o.x * o.x + o.dissipated;
    worst = std::max(worst, std::fabs(e / e0 - 1));
  }
  EXPECT_GT(o.dissipated, 0.9 * e0);  // five periods at alpha 0.3 remove nearly all of it
  return worst;
}

TEST(CundallDamping, DissipatedEnergyClosesTheEnergyBalanceToSecondOrder) {
  const double coarse = worst_imbalance(500), fine = worst_imbalance(1000);
  EXPECT_LT(coarse, 1e-4);
  EXPECT_GT(coarse / fine, 3.0);
  EXPECT_LT(coarse / fine, 5.0);
}

// Plane-wall contact law (src_fix/core/wall_contact.h) against hand-computed
// forces, kinematics of rolling, and velocity Verlet's stability limit.
#include <gtest/gtest.h>

#include <cmath>

#include "wall_contact.h"

using namespace soilbag::core;

namespace {

const double kUp[3] = {0.0, 1.0, 0.0};  // wall below the particle, normal +y

WallParticle particle(double gap, const double *v, const double *w, double r = 0.005, double m = 0.01) {
  return WallParticle{gap, r, m, v, w};
}

}  // namespace

TEST(WallContact, NoContactNoForceAndHistoryCleared) {
  const double v[3] = {0.1, 0, 0}, w[3] = {0, 0, 0};
  WallContactLaw law{1e6, 1e5, 0.5, 0.0};
  double shear[3] = {1e-6, 0, 0};
  WallContactForce f;
  EXPECT_FALSE(wall_contact(law, kUp, particle(0.005, v, w), LeverArm::kMidOverlap, 1e-5, true, shear, f));
  EXPECT_EQ(shear[0], 0.0);
  EXPECT_FALSE(wall_contact(law, kUp, particle(0.0051, v, w), LeverArm::kMidOverlap, 1e-5, true, shear, f));
}

TEST(WallContact, NormalSpringAndDashpotWithoutTension) {
  const double w[3] = {0, 0, 0};
  const double m = 0.02, kn = 4e6, beta = 0.3, delta = 2e-5;
  WallContactLaw law{kn, 0.0, 0.0, beta};
  double shear[3] = {0, 0, 0};
  WallContactForce f;
  const double approaching[3] = {0, -0.01, 0};
  ASSERT_TRUE(wall_contact(law, kUp, particle(0.005 - delta, approaching, w, 0.005, m), LeverArm::kMidOverlap, 1e-5,
                           true, shear, f));
  const double c = 2 * beta * std::sqrt(m * kn);
  EXPECT_NEAR(f.overlap, delta, 1e-18);
  EXPECT_NEAR(f.fn, kn * delta + c * 0.01, 1e-12);
  // separating fast: the dashpot would pull; the force is clamped at zero
  const double leaving[3] = {0, 1.0, 0};
  ASSERT_TRUE(wall_contact(law, kUp, particle(0.005 - delta, leaving, w, 0.005, m), LeverArm::kMidOverlap, 1e-5,
                           true, shear, f));
  EXPECT_EQ(f.fn, 0.0);
}

TEST(WallContact, StickingSpringThenCoulombSliding) {
  const double w[3] = {0, 0, 0};
  const double kn = 1e6, kt = 2e5, mu = 0.4, delta = 1e-4, dt = 1e-5;
  WallContactLaw law{kn, kt, mu, 0.0};
  double shear[3] = {0, 0, 0};
  WallContactForce f;
  const double v[3] = {0.02, 0, 0};
  // stick: xi = v dt per step, F_t = -kt xi, opposing the slip
  for (int n = 1; n <= 10; ++n) {
    ASSERT_TRUE(wall_contact(law, kUp, particle(0.005 - delta, v, w), LeverArm::kMidOverlap, dt, true, shear, f));
    EXPECT_NEAR(f.ft[0], -kt * 0.02 * dt * n, 1e-12);
    EXPECT_FALSE(f.sliding);
  }
  // keep sliding: |F_t| = mu F_n exactly, history held at the limit
  for (int n = 0; n < 1500; ++n)
    wall_contact(law, kUp, particle(0.005 - delta, v, w), LeverArm::kMidOverlap, dt, true, shear, f);
  EXPECT_TRUE(f.sliding);
  const double limit = mu * kn * (0.005 - (0.005 - delta));  // the overlap as the law computes it
  EXPECT_DOUBLE_EQ(f.ft[0], -limit);
  EXPECT_DOUBLE_EQ(shear[0], limit / kt);
  EXPECT_EQ(f.ft[1], 0.0);
  // reversal: the spring unloads from the limit first (elastic), no jump
  const double back[3] = {-0.02, 0, 0};
  wall_contact(law, kUp, particle(0.005 - delta, back, w), LeverArm::kMidOverlap, dt, true, shear, f);
  EXPECT_FALSE(f.sliding);
  EXPECT_NEAR(f.ft[0], -limit + kt * 0.02 * dt, 1e-12);
}

TEST(WallContact, RollingWithoutSlipLeavesTheSpringUnloaded) {
  // Disk moving at +vx over a wall below it: the contact point is at rest when
  // omega_z = -vx / l (clockwise rolling), for either lever-arm rule.
  const double r = 0.005, delta = 1e-4, vx = 0.3, dt = 1e-5;
  WallContactLaw law{1e6, 1e6, 0.5, 0.0};
  for (LeverArm rule : {LeverArm::kMidOverlap, LeverArm::kWallPlane}) {
    const double l = wall_lever(r, delta, rule);
    const double v[3] = {vx, 0, 0}, w[3] = {0, 0, -vx / l};
    double shear[3] = {0, 0, 0};
    WallContactForce f;
    for (int n = 0; n < 100; ++n)
      wall_contact(law, kUp, particle(r - delta, v, w, r), rule, dt, true, shear, f);
    EXPECT_NEAR(shear[0], 0.0, 1e-18);
    EXPECT_NEAR(f.ft[0], 0.0, 1e-12);
    EXPECT_DOUBLE_EQ(f.lever, rule == LeverArm::kMidOverlap ? r - 0.5 * delta : r - delta);
  }
}

TEST(WallContact, TorqueOfFrictionAboutTheCentre) {
  // A disk sliding to +x: friction -F e_x acts at x_c - x = -l e_y, so the
  // torque (-l e_y) x (-F e_x) = -l F e_z spins it clockwise, towards rolling.
  const double r = 0.005, delta = 2e-4, dt = 1e-5;
  WallContactLaw law{1e6, 1e6, 0.3, 0.0};
  const double v[3] = {1.0, 0, 0}, w[3] = {0, 0, 0};
  double shear[3] = {0, 0, 0};
  WallContactForce f;
  for (int n = 0; n < 100; ++n)
    wall_contact(law, kUp, particle(r - delta, v, w, r), LeverArm::kMidOverlap, dt, true, shear, f);
  ASSERT_TRUE(f.sliding);
  const double F = 0.3 * 1e6 * delta;
  EXPECT_NEAR(f.ft[0], -F, 1e-12);
  EXPECT_NEAR(f.torque[2], -(r - 0.5 * delta) * F, 1e-14);
  EXPECT_EQ(f.torque[0], 0.0);
  EXPECT_EQ(f.torque[1], 0.0);
}

TEST(WallContact, SetupEvaluationUsesButDoesNotAdvanceTheHistory) {
  WallContactLaw law{1e6, 1e5, 0.5, 0.0};
  const double v[3] = {0.05, 0, 0}, w[3] = {0, 0, 0};
  double shear[3] = {0, 0, 0};
  WallContactForce a, b;
  for (int n = 0; n < 5; ++n)
    wall_contact(law, kUp, particle(0.0049, v, w), LeverArm::kMidOverlap, 1e-5, true, shear, a);
  const double kept = shear[0];
  wall_contact(law, kUp, particle(0.0049, v, w), LeverArm::kMidOverlap, 1e-5, false, shear, b);
  EXPECT_EQ(shear[0], kept);
  EXPECT_EQ(a.ft[0], b.ft[0]);
}

TEST(WallContact, WallAboveTheParticleMirrorsTheWallBelow) {
  const double down[3] = {0.0, -1.0, 0.0};
  WallContactLaw law{1e6, 1e5, 0.5, 0.1};
  const double v_up[3] = {0.05, 0.01, 0}, v_down[3] = {0.05, -0.01, 0}, w[3] = {0, 0, 2.0}, w_m[3] = {0, 0, -2.0};
  double s1[3] = {0, 0, 0}, s2[3] = {0, 0, 0};
  WallContactForce a, b;
  for (int n = 0; n < 50; ++n) {
    wall_contact(law, kUp, particle(0.0049, v_down, w), LeverArm::kMidOverlap, 1e-5, true, s1, a);
    wall_contact(law, down, particle(0.0049, v_up, w_m), LeverArm::kMidOverlap, 1e-5, true, s2, b);
  }
  EXPECT_DOUBLE_EQ(a.fn, b.fn);
  EXPECT_DOUBLE_EQ(a.ft[0], b.ft[0]);
  EXPECT_DOUBLE_EQ(a.torque[2], -b.torque[2]);
}

namespace {

// Velocity Verlet on a disk (mass m, inertia f m r^2) held by one wall contact:
// normal spring kn on y, tangential spring kt on the slip s = x + l theta.
double coupled_growth(double m, double f, double r, double kn, double kt, double dt, int steps) {
  const double inertia = f * m * r * r;
  double x = 1e-6, y = 1e-6, th = 0.0, vx = 0, vy = 0, wz = 0;
  auto forces = [&](double &fx, double &fy, double &tz) {
    const double s = x + r * th;
    fx = -kt * s;
    tz = -kt * s * r;
    fy = -kn * y;
  };
  double fx, fy, tz, biggest = 0.0;
  forces(fx, fy, tz);
  for (int n = 0; n < steps; ++n) {
    vx += 0.5 * dt * fx / m;
    vy += 0.5 * dt * fy / m;
    wz += 0.5 * dt * tz / inertia;
    x += dt * vx;
    y += dt * vy;
    th += dt * wz;
    forces(fx, fy, tz);
    vx += 0.5 * dt * fx / m;
    vy += 0.5 * dt * fy / m;
    wz += 0.5 * dt * tz / inertia;
    biggest = std::max(biggest, std::fabs(x) + std::fabs(y));
  }
  return biggest / 2e-6;
}

}  // namespace

TEST(WallContactTimestep, NormalAndTangentialLimitsSeparateStableFromUnstable) {
  const double m = 8.64e-3, r = 0.0025;
  // normal spring decides
  WallContactLaw law{9.9e6, 0.0, 0.0, 0.0};
  double limit = wall_contact_timestep(law, m, 0.5);
  EXPECT_DOUBLE_EQ(limit, 2.0 * std::sqrt(m / 9.9e6));
  EXPECT_LT(coupled_growth(m, 0.5, r, law.kn, law.kt, 0.99 * limit, 20000), 10.0);
  EXPECT_GT(coupled_growth(m, 0.5, r, law.kn, law.kt, 1.01 * limit, 20000), 1e6);
  // a stiff tangential spring decides: omega^2 = kt (1/m + r^2/I) = 3 kt / m for a disk
  law = WallContactLaw{1e6, 9.9e5, 0.2, 0.0};
  limit = wall_contact_timestep(law, m, 0.5);
  EXPECT_DOUBLE_EQ(limit, 2.0 * std::sqrt(m / (3.0 * 9.9e5)));
  EXPECT_LT(coupled_growth(m, 0.5, r, law.kn, law.kt, 0.99 * limit, 20000), 10.0);
  EXPECT_GT(coupled_growth(m, 0.5, r, law.kn, law.kt, 1.01 * limit, 20000), 1e6);
  // damping lowers the limit as in timestep.h
  law = WallContactLaw{9.9e6, 0.0, 0.0, 0.2};
  EXPECT_NEAR(wall_contact_timestep(law, m, 0.5) / (2.0 * std::sqrt(m / 9.9e6)), std::sqrt(1.04) - 0.2, 1e-14);
}

// Unit tests of the contact energy bookkeeping (src_fix/core/contact_energy.h)
// against hand-derived answers: a sticking spring dissipates nothing and stores
// exactly the work done on it; steady sliding dissipates mu |F_n| per unit slip;
// the dashpot takes c v^2 dt; a setup evaluation changes nothing.
#include <gtest/gtest.h>

#include <cmath>

#include "contact_energy.h"

using namespace soilbag::core;

namespace {
const double kEn[3] = {1.0, 0.0, 0.0};  // contact normal along x: tangential plane y, z

LinearContactLaw law(double mu) {
  LinearContactLaw l;
  l.kn = 1e6;
  l.kt = 2e5;
  l.mu = mu;
  return l;
}
}  // namespace

TEST(ContactEnergy, ElasticEnergyOfBothSprings) {
  const double xi[3] = {0.0, 3e-4, -4e-4};  // |xi| = 5e-4
  EXPECT_DOUBLE_EQ(contact_elastic_energy(law(0.5), 2e-3, xi), 0.5 * 1e6 * 4e-6 + 0.5 * 2e5 * 25e-8);
}

TEST(ContactEnergy, StickingSpringStoresTheWorkAndDissipatesNothing) {
  // a tangential motion within the Coulomb limit, step by step: the stored energy
  // equals the trapezoidal work of the spring force along the path
  const LinearContactLaw l = law(0.5);  // limit mu kn delta = 0.5 * 1e6 * 1e-3 = 500 N; kt xi stays below
  double xi[3] = {0.0, 0.0, 0.0};
  double work = 0.0, dissipated = 0.0;
  const double dt = 1e-4;
  for (int n = 0; n < 200; ++n) {
    const double vt[3] = {0.0, 0.05 * std::cos(0.03 * n), 0.02};
    const ContactStepEnergy e = linear_contact_step(l, 1e-3, 0.0, vt, kEn, xi, dt, true);
    for (int k = 0; k < 3; ++k) work += 0.5 * l.kt * (xi[k] + e.xi[k]) * vt[k] * dt;
    EXPECT_FALSE(e.sliding);
    dissipated += e.tangential;
    for (int k = 0; k < 3; ++k) xi[k] = e.xi[k];
  }
  EXPECT_NEAR(dissipated, 0.0, 1e-15);
  EXPECT_NEAR(0.5 * l.kt * (xi[1] * xi[1] + xi[2] * xi[2]), work, 1e-12 * work);
}

TEST(ContactEnergy, SteadySlidingDissipatesCoulombForceTimesSlip) {
  const LinearContactLaw l = law(0.2);
  const double delta = 1e-3, fn = 1e6 * delta;  // 1000 N
  const double xi[3] = {0.0, 0.2 * fn / l.kt, 0.0};  // at the limit, stretched by earlier +y slip
  const double vt[3] = {0.0, 0.3, 0.0};
  const double dt = 1e-5;
  const ContactStepEnergy e = linear_contact_step(l, delta, 0.0, vt, kEn, xi, dt, true);
  EXPECT_TRUE(e.sliding);
  EXPECT_NEAR(e.xi[1], xi[1], 1e-18);  // back at the limit
  EXPECT_NEAR(e.tangential, 0.2 * fn * 0.3 * dt, 1e-12);
  EXPECT_NEAR(e.fn, fn, 1e-9);
}

TEST(ContactEnergy, FrictionUsesTheMagnitudeOfTheDampedNormalForce) {
  LinearContactLaw l = law(0.5);
  l.cn = 1e3;
  const double delta = 1e-4, vn = 0.3;  // separating: F_n = 100 - 300 = -200 N, limit 100 N
  const double xi[3] = {0.0, 0.0, 0.0};
  const double vt[3] = {0.0, 10.0, 0.0};  // kt |xi| = 2e5 * 10 * 1e-4 = 200 N > 100 N
  const ContactStepEnergy e = linear_contact_step(l, delta, vn, vt, kEn, xi, 1e-4, true);
  EXPECT_DOUBLE_EQ(e.fn, -200.0);
  EXPECT_TRUE(e.sliding);
  EXPECT_NEAR(l.kt * std::fabs(e.xi[1]), 100.0, 1e-9);
  EXPECT_DOUBLE_EQ(e.viscous, 1e3 * 0.09 * 1e-4);
  // work 1/2 kt (0 + xi_new) du, minus the stored 1/2 kt xi_new^2
  const double xin = 100.0 / l.kt;
  EXPECT_NEAR(e.tangential, 0.5 * l.kt * (xin * 1e-3 - xin * xin), 1e-12);
}

TEST(ContactEnergy, TurningPlaneProjectsTheSpringAndBooksWhatItRemoves) {
  const LinearContactLaw l = law(0.5);
  const double xi[3] = {1e-4, 1e-3, 0.0};  // partly along the (new) normal x: the plane turned
  const double vt[3] = {0.0, 0.0, 0.0};
  const ContactStepEnergy e = linear_contact_step(l, 1e-3, 0.0, vt, kEn, xi, 1e-5, true);
  EXPECT_EQ(e.xi[0], 0.0);
  EXPECT_DOUBLE_EQ(e.xi[1], 1e-3);
  // no work (no slip): the whole loss of stored energy is booked
  EXPECT_NEAR(e.tangential, 0.5 * l.kt * 1e-8, 1e-12 * 0.5 * l.kt * 1e-8);
}

TEST(ContactEnergy, TangentialDashpotOnlyWhileSticking) {
  LinearContactLaw l = law(0.5);
  l.ct = 50.0;
  const double xi[3] = {0.0, 0.0, 0.0};
  const double slow[3] = {0.0, 0.01, 0.0}, fast[3] = {0.0, 1e3, 0.0};
  EXPECT_DOUBLE_EQ(linear_contact_step(l, 1e-3, 0.0, slow, kEn, xi, 1e-5, true).viscous, 50.0 * 1e-4 * 1e-5);
  EXPECT_EQ(linear_contact_step(l, 1e-3, 0.0, fast, kEn, xi, 1e-5, true).viscous, 0.0);
}

TEST(ContactEnergy, SetupEvaluationChangesNothing) {
  LinearContactLaw l = law(0.5);
  l.cn = 1e3;
  const double xi[3] = {0.0, 2e-4, 0.0};
  const double vt[3] = {0.0, 5.0, 0.0};
  const ContactStepEnergy e = linear_contact_step(l, 1e-3, -0.1, vt, kEn, xi, 1e-5, false);
  EXPECT_EQ(e.viscous, 0.0);
  EXPECT_EQ(e.tangential, 0.0);
  EXPECT_EQ(e.xi[1], 2e-4);
  EXPECT_DOUBLE_EQ(e.fn, 1e3 + 100.0);
}

// Parallel bond law (src_fix/core/parallel_bond.h) against analytic answers,
// balance laws, energy conservation, and the exact stability limit of velocity
// Verlet for a bonded chain.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "eigen_helpers.h"
#include "parallel_bond.h"
#include "timestep.h"

using namespace soilbag::core;

namespace {

// The paper's bag (physics.md section 4): d = 5 mm, rho = 440, spacing 5.08 mm.
constexpr double kR = 0.0025, kSpacing = 0.00508, kKn = 1e8, kKs = 1e7;

BondLaw paper_law() {
  BondLaw law;
  law.kn = kKn;
  law.ks = kKs;
  return law;
}

BondMotion2D at_rest(double dx, double dy) {
  BondMotion2D q;
  q.dx = dx;
  q.dy = dy;
  q.ra = q.rb = kR;
  return q;
}

}  // namespace

TEST(ParallelBond, SectionOfThePaperBag) {
  const BondSection s = bond_section_2d(kR, kR, 1.0, 1.0);
  EXPECT_DOUBLE_EQ(s.radius, 0.0025);
  EXPECT_DOUBLE_EQ(s.area, 0.005);                       // 2 R t
  EXPECT_NEAR(kKn * s.area, 5e5, 1e-9);                  // physics.md: kn A = 5e5 N/m
  EXPECT_NEAR(kKs * s.area, 5e4, 1e-10);                 // ks A = 5e4 N/m
  EXPECT_NEAR(kKn * s.inertia, 1.0416666666666667, 1e-12);  // kn I ~ 1.04 N m/rad
  EXPECT_DOUBLE_EQ(bond_section_2d(0.003, 0.002, 0.5, 2.0).radius, 0.001);  // lambda min(RA, RB)
  const BondSection s3 = bond_section_3d(kR, 0.004, 1.0);
  EXPECT_DOUBLE_EQ(s3.area, M_PI * kR * kR);
  EXPECT_DOUBLE_EQ(s3.inertia, M_PI * std::pow(kR, 4) / 4);
  EXPECT_DOUBLE_EQ(s3.polar, M_PI * std::pow(kR, 4) / 2);
}

TEST(ParallelBond, PulledApartGivesKnADelta) {
  const BondLaw law = paper_law();
  const BondSection s = bond_section_2d(kR, kR, 1.0, 1.0);
  const double delta = 1e-6, angle = 0.7;
  BondState2D st;
  const BondMotion2D q = at_rest((kSpacing + delta) * std::cos(angle), (kSpacing + delta) * std::sin(angle));
  const BondForce2D out = bond_step_2d(law, s, kSpacing, q, 1e-6, nullptr, st);
  const double f = kKn * s.area * delta;
  EXPECT_NEAR(out.report.tension, f, 1e-12 * f / delta * 1e-6);
  EXPECT_NEAR(out.fx, f * std::cos(angle), 1e-12);  // A pulled towards B
  EXPECT_NEAR(out.fy, f * std::sin(angle), 1e-12);
  EXPECT_EQ(out.ta, 0.0);
  EXPECT_EQ(out.tb, 0.0);
  EXPECT_NEAR(bond_energy(law, s, out.report), 0.5 * kKn * s.area * delta * delta, 1e-18);
}

TEST(ParallelBond, ShearIncrementIsKsATimesDisplacement) {
  // B slides along t = z x n relative to A, geometry held fixed: F_s = ks A v N dt exactly.
  const BondLaw law = paper_law();
  const BondSection s = bond_section_2d(kR, kR, 1.0, 1.0);
  BondState2D st;
  BondMotion2D q = at_rest(kSpacing, 0.0);
  q.vy = 0.02;
  const double dt = 1e-6;
  BondForce2D out;
  for (int k = 0; k < 1000; ++k) out = bond_step_2d(law, s, kSpacing, q, dt, nullptr, st);
  const double fs = kKs * s.area * 0.02 * 1000 * dt;
  EXPECT_NEAR(out.report.shear, fs, 1e-12 * fs);
  EXPECT_NEAR(out.fy, fs, 1e-12 * fs);      // A dragged along with B
  EXPECT_NEAR(out.ta, 0.5 * kSpacing * fs, 1e-15);  // lever arm to the bond centre
  EXPECT_NEAR(out.tb, 0.5 * kSpacing * fs, 1e-15);
}

TEST(ParallelBond, RotationGivesKnIDeltaThetaAndTheSlipOfTheBondCentre) {
  const BondLaw law = paper_law();
  const BondSection s = bond_section_2d(kR, kR, 1.0, 1.0);
  BondState2D st;
  BondMotion2D q = at_rest(kSpacing, 0.0);
  q.wb = 3.0;
  const double dt = 1e-6, dtheta = 3.0 * 500 * dt;
  BondForce2D out;
  for (int k = 0; k < 500; ++k) out = bond_step_2d(law, s, kSpacing, q, dt, nullptr, st);
  const double m = kKn * s.inertia * dtheta;
  EXPECT_NEAR(out.report.moment, m, 1e-12 * m);
  // B's material point at the bond centre moves by -lB dtheta along t
  const double lb = 0.5 * kSpacing, fs = -kKs * s.area * lb * dtheta;
  EXPECT_NEAR(out.report.shear, fs, 1e-12 * std::fabs(fs));
  EXPECT_NEAR(out.ta, 0.5 * kSpacing * fs + m, 1e-15);
  EXPECT_NEAR(out.tb, lb * fs - m, 1e-15);
}

TEST(ParallelBond, LeverArmsSplitTheGapForUnequalRadii) {
  double la = 0, lb = 0;
  bond_lever_arms(0.011, 0.004, 0.006, la, lb);
  EXPECT_DOUBLE_EQ(la, 0.0045);
  EXPECT_DOUBLE_EQ(lb, 0.0065);
}

// Forces and torques of a random state and motion balance: sum of forces zero,
// sum of moments about the origin zero.
TEST(ParallelBond, ForceAndMomentBalance) {
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  BondLaw law = paper_law();
  law.beta = 0.3;
  for (int trial = 0; trial < 50; ++trial) {
    const double ra = 0.002 + 0.001 * (1 + u(gen)), rb = 0.002 + 0.001 * (1 + u(gen));
    const BondSection s = bond_section_2d(ra, rb, 1.0, 1.0);
    const BondDashpots c = bond_dashpots(law, s, 0.01, 0.02, 1e-8, 2e-8);
    BondState2D st{u(gen), 0.01 * u(gen)};
    BondMotion2D q;
    const double xa[2] = {u(gen), u(gen)};
    q.dx = (ra + rb) * (1.05 + 0.02 * u(gen)) * std::cos(3 * u(gen));
    q.dy = (ra + rb) * (1.05 + 0.02 * u(gen)) * std::sin(3 * u(gen));
    q.vx = u(gen), q.vy = u(gen), q.wa = 10 * u(gen), q.wb = 10 * u(gen), q.ra = ra, q.rb = rb;
    const BondForce2D out = bond_step_2d(law, s, ra + rb, q, 1e-6, &c, st);
    const double xb[2] = {xa[0] + q.dx, xa[1] + q.dy};
    // moments about the origin: xA x F + xB x (-F) + tauA + tauB
    const double mz = xa[0] * out.fy - xa[1] * out.fx - (xb[0] * out.fy - xb[1] * out.fx) + out.ta + out.tb;
    EXPECT_NEAR(mz, 0.0, 1e-13 * (1 + std::fabs(out.ta) + std::fabs(out.tb) + std::hypot(out.fx, out.fy)));
  }
}

TEST(ParallelBond, DashpotsOnlyRemoveEnergy) {
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  BondLaw law = paper_law();
  law.beta = 0.5;
  const BondSection s = bond_section_2d(kR, kR, 1.0, 1.0);
  const BondDashpots c = bond_dashpots(law, s, 0.0086, 0.0086, 2.7e-8, 2.7e-8);
  for (int trial = 0; trial < 100; ++trial) {
    BondMotion2D q = at_rest(kSpacing * std::cos(u(gen)), kSpacing * std::sin(u(gen)));
    q.vx = u(gen), q.vy = u(gen), q.wa = 50 * u(gen), q.wb = 50 * u(gen);
    BondForce2D elastic, total;
    BondState2D st1, st2;
    bond_elastic_2d(law, s, kSpacing, q, 0.0, st1, elastic);
    total = bond_step_2d(law, s, kSpacing, q, 0.0, &c, st2);
    // power of the dashpot forces: F_A . vA + F_B . vB + tA wA + tB wB with vB - vA = q.v
    const double fx = total.fx - elastic.fx, fy = total.fy - elastic.fy;
    const double power = -(fx * q.vx + fy * q.vy) + (total.ta - elastic.ta) * q.wa + (total.tb - elastic.tb) * q.wb;
    EXPECT_LE(power, 1e-15);
  }
}

TEST(ParallelBond, TensionOnlyCarriesNothingInCompression) {
  BondLaw law = paper_law();
  law.tension_only = true;
  const BondSection s = bond_section_2d(kR, kR, 1.0, 1.0);
  BondState2D st{0.5, 0.001};
  BondMotion2D q = at_rest(kSpacing - 1e-6, 0.0);
  q.wb = 5.0;
  q.vy = 0.1;
  const BondForce2D out = bond_step_2d(law, s, kSpacing, q, 1e-6, nullptr, st);
  EXPECT_TRUE(out.report.slack);
  EXPECT_EQ(out.fx, 0.0);
  EXPECT_EQ(out.fy, 0.0);
  EXPECT_EQ(out.ta, 0.0);
  EXPECT_EQ(out.tb, 0.0);
  EXPECT_EQ(st.fs, 0.0);  // a slack fabric forgets its shear force and moment
  EXPECT_EQ(st.m, 0.0);
  // stretched: the same as the plain bond
  BondLaw plain = paper_law();
  BondState2D a, b;
  const BondMotion2D p = at_rest(kSpacing + 2e-6, 1e-7);
  const BondForce2D t1 = bond_step_2d(law, s, kSpacing, p, 1e-6, nullptr, a);
  const BondForce2D t2 = bond_step_2d(plain, s, kSpacing, p, 1e-6, nullptr, b);
  EXPECT_FALSE(t1.report.slack);
  EXPECT_EQ(t1.fx, t2.fx);
  EXPECT_EQ(t1.fy, t2.fy);
  // a plain bond pushes back when compressed
  BondState2D c;
  EXPECT_LT(bond_step_2d(plain, s, kSpacing, at_rest(kSpacing - 1e-6, 0.0), 1e-6, nullptr, c).report.tension, 0.0);
}

TEST(ParallelBond, TensionOnlyDashpotNeverPushes) {
  BondLaw law = paper_law();
  law.tension_only = true;
  law.beta = 1.0;
  const BondSection s = bond_section_2d(kR, kR, 1.0, 1.0);
  const BondDashpots c = bond_dashpots(law, s, 0.0086, 0.0086, 2.7e-8, 2.7e-8);
  BondState2D st;
  BondMotion2D q = at_rest(kSpacing + 1e-9, 0.0);
  q.vx = -10.0;  // closing fast: the dashpot alone would push A away
  const BondForce2D out = bond_step_2d(law, s, kSpacing, q, 0.0, &c, st);
  EXPECT_EQ(out.fx, 0.0);
}

TEST(ParallelBond, BreaksAtTheTensileStrength) {
  BondLaw law = paper_law();
  law.sigma_c = 2e3;  // Pa: breaks at delta = sigma_c / kn = 2e-5 m
  const BondSection s = bond_section_2d(kR, kR, 1.0, 1.0);
  BondState2D a, b;
  EXPECT_FALSE(bond_step_2d(law, s, kSpacing, at_rest(kSpacing + 0.999 * 2e-5, 0), 0, nullptr, a).report.broke);
  const BondForce2D out = bond_step_2d(law, s, kSpacing, at_rest(kSpacing + 1.001 * 2e-5, 0), 0, nullptr, b);
  EXPECT_TRUE(out.report.broke);
  EXPECT_EQ(out.fx, 0.0);
  EXPECT_EQ(out.report.tension, 0.0);
}

TEST(ParallelBond, BendingAndShearFailure) {
  const BondSection s = bond_section_2d(kR, kR, 1.0, 1.0);
  BondLaw law = paper_law();
  law.sigma_c = 1e4;
  // bending alone: sigma = |M| R / I = kn R dtheta -> dtheta_c = sigma_c / (kn R) = 4e-5 rad
  const double dtheta_c = law.sigma_c / (kKn * kR);
  for (double f : {0.99, 1.01}) {
    BondState2D st{0.0, kKn * s.inertia * f * dtheta_c};
    EXPECT_EQ(bond_step_2d(law, s, kSpacing, at_rest(kSpacing, 0), 0, nullptr, st).report.broke, f > 1) << f;
  }
  // tension and bending add: T/A + M R/I
  BondState2D st{0.0, 0.5 * kKn * s.inertia * dtheta_c};
  EXPECT_TRUE(bond_step_2d(law, s, kSpacing, at_rest(kSpacing + 0.51 * law.sigma_c / kKn, 0), 0, nullptr, st)
                  .report.broke);
  // shear: tau = |F_s| / A
  BondLaw shear = paper_law();
  shear.tau_c = 500.0;
  for (double f : {0.99, 1.01}) {
    BondState2D t{-f * shear.tau_c * s.area, 0.0};
    EXPECT_EQ(bond_step_2d(shear, s, kSpacing, at_rest(kSpacing, 0), 0, nullptr, t).report.broke, f > 1) << f;
  }
}

// A pair turning as a rigid body keeps its bond forces in the bond's own frame.
TEST(ParallelBond, RigidRotationLeavesTheBondUnchanged) {
  const BondLaw law = paper_law();
  const BondSection s = bond_section_2d(kR, kR, 1.0, 1.0);
  const double omega = 40.0, dt = 2e-6;
  const double r = kSpacing + 1e-6;
  BondState2D st{0.3, 2e-4};
  BondState3D st3;
  st3.fs[1] = 0.3;  // along t = z x n for n = x
  st3.m[2] = 2e-4;
  double phi = 0.0;
  BondForce2D out;
  BondForce3D out3;
  for (int k = 0; k < 5000; ++k) {
    // half-step kinematics of velocity Verlet: positions at the end of the step
    phi += omega * dt;
    BondMotion2D q = at_rest(r * std::cos(phi), r * std::sin(phi));
    q.vx = -omega * r * std::sin(phi - 0.5 * omega * dt);
    q.vy = omega * r * std::cos(phi - 0.5 * omega * dt);
    q.wa = q.wb = omega;
    out = bond_step_2d(law, s, kSpacing, q, dt, nullptr, st);
    BondMotion3D q3;
    q3.d[0] = q.dx, q3.d[1] = q.dy, q3.v[0] = q.vx, q3.v[1] = q.vy, q3.wa[2] = q3.wb[2] = omega;
    q3.ra = q3.rb = kR;
    out3 = bond_step_3d(law, s, kSpacing, q3, dt, nullptr, st3);
  }
  // vB - vA at the half step is the chord velocity, not the tangent one: the
  // shear drift per step is ks A r omega dt (1 - cos(omega dt / 2)) ~ 1e-11 N
  EXPECT_NEAR(st.fs, 0.3, 1e-6);
  EXPECT_NEAR(st.m, 2e-4, 1e-15);
  EXPECT_NEAR(out.report.tension, kKn * s.area * 1e-6, 1e-9);
  EXPECT_NEAR(std::hypot(st3.fs[0], st3.fs[1]), std::fabs(st.fs), 1e-12);
  EXPECT_NEAR(-st3.fs[0] * std::sin(phi) + st3.fs[1] * std::cos(phi), st.fs, 1e-12);
  EXPECT_NEAR(out3.f[0], out.fx, 1e-10);
  EXPECT_NEAR(out3.f[1], out.fy, 1e-10);
}

// The 3D law with a 2D section on planar motion is the 2D law.
TEST(ParallelBond, ThreeDLawReducesToTwoDInThePlane) {
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  BondLaw law = paper_law();
  law.beta = 0.2;
  const BondSection s = bond_section_2d(kR, 0.003, 1.0, 1.0);
  const BondDashpots c = bond_dashpots(law, s, 0.0086, 0.012, 2.7e-8, 5e-8);
  BondState2D st;
  BondState3D st3;
  double d[2] = {0.0055, 0.0};
  st3.n[0] = 1.0;
  for (int k = 0; k < 2000; ++k) {
    BondMotion2D q;
    q.vx = 0.05 * u(gen), q.vy = 0.05 * u(gen), q.wa = 20 * u(gen), q.wb = 20 * u(gen);
    d[0] += q.vx * 1e-6;
    d[1] += q.vy * 1e-6;
    q.dx = d[0], q.dy = d[1], q.ra = kR, q.rb = 0.003;
    const BondForce2D a = bond_step_2d(law, s, 0.0055, q, 1e-6, &c, st);
    BondMotion3D q3;
    q3.d[0] = q.dx, q3.d[1] = q.dy, q3.v[0] = q.vx, q3.v[1] = q.vy, q3.wa[2] = q.wa, q3.wb[2] = q.wb;
    q3.ra = kR, q3.rb = 0.003;
    const BondForce3D b = bond_step_3d(law, s, 0.0055, q3, 1e-6, &c, st3);
    const double scale = std::hypot(a.fx, a.fy) + 1e-3;
    ASSERT_NEAR(b.f[0], a.fx, 1e-9 * scale) << k;
    ASSERT_NEAR(b.f[1], a.fy, 1e-9 * scale) << k;
    ASSERT_NEAR(b.ta[2], a.ta, 1e-9 * scale * kR) << k;
    ASSERT_NEAR(b.tb[2], a.tb, 1e-9 * scale * kR) << k;
    ASSERT_EQ(b.f[2], 0.0);
  }
}

TEST(ParallelBond, ThreeDTwistAndBending) {
  const BondLaw law = paper_law();
  const BondSection s = bond_section_3d(kR, kR, 1.0);
  const double dt = 1e-6;
  for (int axis : {0, 2}) {  // B turns about x (bending) or about the bond axis z (twist)
    BondMotion3D q;
    q.d[2] = kSpacing;
    q.ra = q.rb = kR;
    q.wb[axis] = 2.0;
    BondState3D st;
    st.n[0] = 0.0, st.n[2] = 1.0;
    for (int k = 0; k < 100; ++k) bond_step_3d(law, s, kSpacing, q, dt, nullptr, st);
    const double want = (axis == 2 ? kKs * s.polar : kKn * s.inertia) * 2.0 * 100 * dt;  // ks J or kn I
    EXPECT_NEAR(st.m[axis], want, 1e-12 * want) << axis;
  }
  // a spin of the whole pair about the bond axis carries the shear force round
  BondState3D spun;
  spun.n[0] = 0.0, spun.n[2] = 1.0;
  spun.fs[0] = 0.2;
  BondMotion3D w;
  w.d[2] = kSpacing;
  w.ra = w.rb = kR;
  w.wa[2] = w.wb[2] = 10.0;
  for (int k = 0; k < 1000; ++k) bond_step_3d(law, s, kSpacing, w, 1e-5, nullptr, spun);
  EXPECT_NEAR(spun.fs[0], 0.2 * std::cos(0.1), 1e-12);
  EXPECT_NEAR(spun.fs[1], 0.2 * std::sin(0.1), 1e-12);
}

/* -------------------------------------------------------------------------- */
// Stability: a chain of bonded disks integrated with velocity Verlet and this
// law, against the exact highest frequency of its stiffness matrix, and the
// block-Gershgorin estimate against both.

namespace {

struct Disk {
  double x, y, th, vx, vy, w, fx, fy, t;
};

// Stiffness matrix of a straight 2D chain along x (DOFs x, y, theta per disk),
// derived from the bond's kinematics: normal spring on uB - uA along n, shear
// spring on the slip of the bond centre (uB - uA).t - lA thA - lB thB, bending
// spring on thB - thA.
std::vector<double> chain_stiffness(int n, double kna, double ksa, double kni, double l) {
  const int dof = 3 * n;
  std::vector<double> k(dof * dof, 0.0);
  auto add = [&](const std::vector<std::pair<int, double>> &g, double stiff) {
    for (auto &a : g)
      for (auto &b : g) k[a.first * dof + b.first] += stiff * a.second * b.second;
  };
  for (int b = 0; b + 1 < n; ++b) {
    const int a = 3 * b, c = 3 * (b + 1);
    add({{a, -1.0}, {c, 1.0}}, kna);
    add({{a + 1, -1.0}, {c + 1, 1.0}, {a + 2, -l}, {c + 2, -l}}, ksa);
    add({{a + 2, -1.0}, {c + 2, 1.0}}, kni);
  }
  return k;
}

// Largest eigenvalue of a symmetric matrix (cyclic Jacobi).
// Integrates the chain with velocity Verlet and the bond law from a tiny random
// perturbation; returns the largest displacement reached.
double chain_growth(int n, double dt, int steps, double m, double inertia) {
  const BondLaw law = paper_law();
  const BondSection s = bond_section_2d(kR, kR, 1.0, 1.0);
  std::vector<Disk> d(n);
  std::vector<BondState2D> st(n - 1);
  std::mt19937 gen(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < n; ++i) d[i] = {i * kSpacing, 0, 0, 1e-6 * u(gen), 1e-6 * u(gen), 1e-3 * u(gen), 0, 0, 0};
  auto forces = [&](double step) {
    for (auto &p : d) p.fx = p.fy = p.t = 0.0;
    for (int b = 0; b + 1 < n; ++b) {
      Disk &a = d[b], &c = d[b + 1];
      BondMotion2D q;
      q.dx = c.x - a.x, q.dy = c.y - a.y, q.vx = c.vx - a.vx, q.vy = c.vy - a.vy, q.wa = a.w, q.wb = c.w;
      q.ra = q.rb = kR;
      const BondForce2D f = bond_step_2d(law, s, kSpacing, q, step, nullptr, st[b]);
      a.fx += f.fx, a.fy += f.fy, a.t += f.ta;
      c.fx -= f.fx, c.fy -= f.fy, c.t += f.tb;
    }
  };
  forces(0.0);
  double biggest = 0.0;
  for (int k = 0; k < steps; ++k) {
    for (auto &p : d) {
      p.vx += 0.5 * dt * p.fx / m, p.vy += 0.5 * dt * p.fy / m, p.w += 0.5 * dt * p.t / inertia;
      p.x += dt * p.vx, p.y += dt * p.vy, p.th += dt * p.w;
    }
    forces(dt);
    for (int i = 0; i < n; ++i) {
      Disk &p = d[i];
      p.vx += 0.5 * dt * p.fx / m, p.vy += 0.5 * dt * p.fy / m, p.w += 0.5 * dt * p.t / inertia;
      biggest = std::max(biggest, std::hypot(p.x - i * kSpacing, p.y));
    }
  }
  return biggest;
}

}  // namespace

TEST(ParallelBondTimestep, EstimateIsSafeAndTightAgainstTheExactLimit) {
  const double m = M_PI * kR * kR * 440.0, inertia = 0.5 * m * kR * kR;
  const BondLaw law = paper_law();
  const BondSection s = bond_section_2d(kR, kR, 1.0, 1.0);
  const double l = 0.5 * kSpacing;
  for (int n : {2, 6, 20}) {
    // exact: largest eigenvalue of M^-1/2 K M^-1/2
    std::vector<double> k = chain_stiffness(n, kKn * s.area, kKs * s.area, kKn * s.inertia, l);
    const int dof = 3 * n;
    for (int i = 0; i < dof; ++i)
      for (int j = 0; j < dof; ++j)
        k[i * dof + j] /= std::sqrt((i % 3 == 2 ? inertia : m) * (j % 3 == 2 ? inertia : m));
    const double exact = verlet_limit(soilbag_test::largest_eigenvalue(k, dof));
    // estimate: block Gershgorin over the bonds
    std::vector<DofRow> tr(n, DofRow(m)), rot(n, DofRow(inertia));
    for (int b = 0; b + 1 < n; ++b) add_bond_rows(bond_blocks(law, s, l, l), tr[b], rot[b], tr[b + 1], rot[b + 1]);
    double w2 = 0.0;
    for (int i = 0; i < n; ++i) w2 = std::max({w2, tr[i].omega2_bound(), rot[i].omega2_bound()});
    const double estimate = verlet_limit(w2);
    std::printf("n = %d: exact limit %.6g s, estimate %.6g s (ratio %.3f)\n", n, exact, estimate, estimate / exact);
    EXPECT_LE(estimate, exact * (1 + 1e-12)) << n;
    EXPECT_GE(estimate, 0.5 * exact) << n;
    // velocity Verlet with the bond law itself: bounded just below the exact limit, explodes just above
    EXPECT_LT(chain_growth(n, 0.98 * exact, 20000, m, inertia), 1e-4) << n;
    EXPECT_GT(chain_growth(n, 1.02 * exact, 20000, m, inertia), 1e-2) << n;
  }
}

TEST(ParallelBondTimestep, BlocksOfOneBondAreOrientationFree) {
  BondLaw law = paper_law();
  const BondSection s = bond_section_3d(kR, kR, 1.0);
  const BondBlocks b = bond_blocks(law, s, 0.002, 0.003);
  EXPECT_DOUBLE_EQ(b.uu, kKn * s.area);
  EXPECT_DOUBLE_EQ(b.u_tha, kKs * s.area * 0.002);
  EXPECT_DOUBLE_EQ(b.u_thb, kKs * s.area * 0.003);
  EXPECT_DOUBLE_EQ(b.tha_tha, std::max(kKs * s.area * 4e-6 + kKn * s.inertia, kKs * s.polar));
  EXPECT_DOUBLE_EQ(b.tha_thb, std::max(std::fabs(kKs * s.area * 6e-6 - kKn * s.inertia), kKs * s.polar));
  // a spring between two DOFs is a diagonal block and an off-diagonal one of norm k
  DofRow a(2.0), c(2.0);
  a.add_spring(10.0, 3.0);
  c.add_block(10.0, 2.0);
  c.add_block(10.0, 3.0);
  EXPECT_DOUBLE_EQ(a.omega2_bound(), c.omega2_bound());
}

// Energy of a free chain (kinetic + the bond's elastic energy) is conserved by
// velocity Verlet to O(dt^2): the forces and torques derive from that energy.
TEST(ParallelBond, FreeChainConservesEnergy) {
  const int n = 5;
  const double m = M_PI * kR * kR * 440.0, inertia = 0.5 * m * kR * kR;
  const BondLaw law = paper_law();
  const BondSection s = bond_section_2d(kR, kR, 1.0, 1.0);
  std::vector<Disk> d(n);
  std::vector<BondState2D> st(n - 1);
  std::mt19937 gen(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < n; ++i) d[i] = {i * kSpacing, 0, 0, 0.05 * u(gen), 0.05 * u(gen), 30 * u(gen), 0, 0, 0};
  double ebond = 0.0;
  auto forces = [&](double step) {
    ebond = 0.0;
    for (auto &p : d) p.fx = p.fy = p.t = 0.0;
    for (int b = 0; b + 1 < n; ++b) {
      Disk &a = d[b], &c = d[b + 1];
      BondMotion2D q;
      q.dx = c.x - a.x, q.dy = c.y - a.y, q.vx = c.vx - a.vx, q.vy = c.vy - a.vy, q.wa = a.w, q.wb = c.w;
      q.ra = q.rb = kR;
      const BondForce2D f = bond_step_2d(law, s, kSpacing, q, step, nullptr, st[b]);
      a.fx += f.fx, a.fy += f.fy, a.t += f.ta;
      c.fx -= f.fx, c.fy -= f.fy, c.t += f.tb;
      ebond += bond_energy(law, s, f.report);
    }
  };
  auto energy = [&] {
    double e = ebond;
    for (auto &p : d) e += 0.5 * m * (p.vx * p.vx + p.vy * p.vy) + 0.5 * inertia * p.w * p.w;
    return e;
  };
  forces(0.0);
  const double e0 = energy();
  double worst = 0.0;
  const double dt = 2e-6;  // ~1/80 of the critical step
  for (int k = 0; k < 100000; ++k) {
    for (auto &p : d) {
      p.vx += 0.5 * dt * p.fx / m, p.vy += 0.5 * dt * p.fy / m, p.w += 0.5 * dt * p.t / inertia;
      p.x += dt * p.vx, p.y += dt * p.vy;
    }
    forces(dt);
    for (auto &p : d) p.vx += 0.5 * dt * p.fx / m, p.vy += 0.5 * dt * p.fy / m, p.w += 0.5 * dt * p.t / inertia;
    worst = std::max(worst, std::fabs(energy() / e0 - 1));
  }
  std::printf("free chain: max relative energy error %.2e over 100000 steps\n", worst);
  EXPECT_LT(worst, 1e-3);
  EXPECT_GT(ebond, 1e-3 * e0);  // the bonds did work
}

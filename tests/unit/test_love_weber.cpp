// Unit tests of the engine-free Love-Weber accumulator (src_fix/core/love_weber.h).
// Independent answers: the outer product by hand, the boundary-traction form of
// the average stress for a body in equilibrium, analytic eigen-decompositions.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "love_weber.h"

using namespace soilbag::core;

namespace {

const Membership kAll{true, true, true};

double tensor(const StressSums &s, int i, int j) { return s.v[StressSums::kS + 3 * i + j]; }

std::vector<double> derived(const Sample &s, int dim) {
  std::vector<double> out(columns(dim).size());
  derive(s, dim, out.data());
  return out;
}

int column(int dim, const std::string &name) {
  const auto &cols = columns(dim);
  for (size_t k = 0; k < cols.size(); ++k)
    if (name == cols[k].name) return static_cast<int>(k);
  ADD_FAILURE() << "no column " << name;
  return -1;
}

}  // namespace

TEST(LoveWeber, TwoDisksGiveBranchTimesForceOverVolume) {
  // Disks of radius 0.01 along 30 degrees, overlap 1e-4, kn = 1e6: f = kn delta n on A.
  const double r = 0.01, delta = 1e-4, kn = 1e6, a = M_PI / 6;
  const double n[3] = {std::cos(a), std::sin(a), 0.0};
  const double dist = 2 * r - delta;
  const double xb[3] = {0.1, 0.2, 0.0};
  const double xa[3] = {xb[0] + dist * n[0], xb[1] + dist * n[1], 0.0};
  const double xc[3] = {xa[0] - (r - delta / 2) * n[0], xa[1] - (r - delta / 2) * n[1], 0.0};
  const double f[3] = {kn * delta * n[0], kn * delta * n[1], 0.0};
  StressSums s;
  add_interaction(s, StraddleRule::kContactPoint, InteractionType::kContact, kAll, xa, xb, xc, f);
  const double V = 0.05 * 0.04;
  const Sample smp = normalise(s, V, StraddleRule::kContactPoint);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(smp.sigma[3 * i + j], dist * n[i] * kn * delta * n[j] / V, 1e-12 * kn * delta / V)
          << i << j;
  // compression positive: along the contact normal the stress is the positive d |f| / V
  const auto out = derived(smp, 2);
  EXPECT_NEAR(out[column(2, "s1")], dist * kn * delta / V, 1e-9);
  EXPECT_NEAR(out[column(2, "s3")], 0.0, 1e-9);
  EXPECT_NEAR(out[column(2, "theta")], 30.0, 1e-9);
  EXPECT_NEAR(out[column(2, "wxy")], 0.0, 1e-9);
  EXPECT_EQ(out[column(2, "contacts")], 1.0);
  EXPECT_NEAR(out[column(2, "fa")], 2.0, 1e-12);     // all normals along one direction
  EXPECT_NEAR(out[column(2, "ftheta")], 30.0, 1e-9);
}

TEST(LoveWeber, TangentialForceGivesTheSkewPart) {
  // Branch along x, force along y: sigma_xy = d f / V, sigma_yx = 0.
  const double xa[3] = {1, 0, 0}, xb[3] = {0, 0, 0}, xc[3] = {0.5, 0, 0}, f[3] = {0, 2, 0};
  StressSums s;
  add_interaction(s, StraddleRule::kContactPoint, InteractionType::kContact, kAll, xa, xb, xc, f);
  const auto out = derived(normalise(s, 1.0, StraddleRule::kContactPoint), 2);
  EXPECT_DOUBLE_EQ(out[column(2, "sxy")], 1.0);
  EXPECT_DOUBLE_EQ(out[column(2, "wxy")], 1.0);
  EXPECT_DOUBLE_EQ(out[column(2, "sxx")], 0.0);
}

TEST(LoveWeber, RulesSelectByTheirPoints) {
  const double xa[3] = {0, 0, 0}, xb[3] = {-2, 0, 0}, xc[3] = {-1, 0, 0}, f[3] = {3, 1, 0};
  // (membership, counted by contact rule, counted by centres rule)
  const struct { Membership m; bool contact, centres; } cases[] = {
      {{true, true, true}, true, true},   {{true, false, true}, true, false},
      {{true, true, false}, false, true}, {{false, false, false}, false, false},
      {{false, true, true}, true, false},
  };
  for (const auto &c : cases) {
    StressSums sc, sb;
    add_interaction(sc, StraddleRule::kContactPoint, InteractionType::kContact, c.m, xa, xb, xc, f);
    add_interaction(sb, StraddleRule::kBothCentres, InteractionType::kContact, c.m, xa, xb, xc, f);
    EXPECT_DOUBLE_EQ(tensor(sc, 0, 0), c.contact ? 6.0 : 0.0);
    EXPECT_DOUBLE_EQ(tensor(sc, 0, 1), c.contact ? 2.0 : 0.0);
    EXPECT_DOUBLE_EQ(sc.v[StressSums::kContacts], c.contact ? 1.0 : 0.0);
    EXPECT_DOUBLE_EQ(tensor(sb, 0, 0), c.centres ? 6.0 : 0.0);
    EXPECT_DOUBLE_EQ(sb.v[StressSums::kContacts], c.centres ? 1.0 : 0.0);
    // coordination counts do not depend on the rule
    const double ends = (c.m.a ? 1.0 : 0.0) + (c.m.b ? 1.0 : 0.0);
    EXPECT_DOUBLE_EQ(sc.v[StressSums::kContactEnds], ends);
    EXPECT_DOUBLE_EQ(sb.v[StressSums::kContactEnds], ends);
  }
}

TEST(LoveWeber, ParticleRuleSplitsAtTheContactPoint) {
  // Contact point off the branch line (a tilted contact plane): each half-branch by hand.
  const double xa[3] = {0.3, 0.1, 0}, xb[3] = {-0.5, 0.4, 0}, xc[3] = {-0.05, 0.3, 0}, f[3] = {2, -0.7, 0};
  StressSums only_a, only_b, both;
  add_interaction(only_a, StraddleRule::kParticle, InteractionType::kContact, {true, false, false}, xa, xb, xc, f);
  add_interaction(only_b, StraddleRule::kParticle, InteractionType::kContact, {false, true, false}, xa, xb, xc, f);
  add_interaction(both, StraddleRule::kParticle, InteractionType::kContact, {true, true, true}, xa, xb, xc, f);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      EXPECT_NEAR(tensor(only_a, i, j), (xa[i] - xc[i]) * f[j], 1e-15);
      EXPECT_NEAR(tensor(only_b, i, j), (xc[i] - xb[i]) * f[j], 1e-15);
      EXPECT_NEAR(tensor(both, i, j), (xa[i] - xb[i]) * f[j], 1e-15);
    }
  EXPECT_DOUBLE_EQ(both.v[StressSums::kFabricWeight], 2.0);   // each particle's view of the contact
  EXPECT_DOUBLE_EQ(only_a.v[StressSums::kFabricWeight], 1.0);
  EXPECT_DOUBLE_EQ(both.v[StressSums::kContacts], 1.0);
}

TEST(LoveWeber, ParticleRuleIsPorosityCorrected) {
  // sigma = (1-n)/sum V_p * sum;  1-n = solid volume / V.
  StressSums s;
  const double xa[3] = {1, 0, 0}, xb[3] = {0, 0, 0}, xc[3] = {0.5, 0, 0}, f[3] = {4, 0, 0};
  add_interaction(s, StraddleRule::kParticle, InteractionType::kContact, kAll, xa, xb, xc, f);
  add_particle(s, 0.8, 0.8, true);
  add_particle(s, 0.8, 0.5, true);    // centre inside, part of it outside
  add_particle(s, 0.6, 0.1, false);   // centre outside, part of it inside
  const double V = 3.0;
  const Sample smp = normalise(s, V, StraddleRule::kParticle);
  const double solid = 0.8 + 0.5 + 0.1;
  EXPECT_NEAR(smp.sigma[0], (solid / V) / 1.6 * 4.0, 1e-15);
  EXPECT_NEAR(smp.solid_fraction, solid / V, 1e-15);
  EXPECT_DOUBLE_EQ(smp.particles, 2.0);
  // with every particle whole and inside, the correction is exactly 1/V
  StressSums t;
  add_interaction(t, StraddleRule::kParticle, InteractionType::kContact, kAll, xa, xb, xc, f);
  add_particle(t, 0.8, 0.8, true);
  add_particle(t, 0.8, 0.8, true);
  EXPECT_NEAR(normalise(t, V, StraddleRule::kParticle).sigma[0], 4.0 / V, 1e-15);
  // no centre inside: zero, not a division by zero
  StressSums e;
  add_particle(e, 1.0, 0.2, false);
  EXPECT_EQ(normalise(e, V, StraddleRule::kParticle).sigma[0], 0.0);
}

TEST(LoveWeber, ParticlesRuleIsHalfBranchesOverPlainVolume) {
  // Three disks in a row, x = 0, 1.9, 3.8 (r = 1, overlap 0.1), pressed by 5 N at each
  // contact; only the first two are "inside" (the third stands for a bag particle,
  // outside the group).  By hand: the inner contact gives d f = 1.9 * 5, the one with
  // the outsider the inside particle's half-branch (r - delta/2) f = 0.95 * 5.
  const double x0[3] = {0, 0, 0}, x1[3] = {1.9, 0, 0}, x2[3] = {3.8, 0, 0};
  const double c01[3] = {0.95, 0, 0}, c12[3] = {2.85, 0, 0};
  const double f01[3] = {-5, 0, 0}, f12[3] = {-5, 0, 0};  // on A (the left one) from B
  StressSums s;
  add_interaction(s, StraddleRule::kParticleHalves, InteractionType::kContact, {true, true, true}, x0, x1, c01, f01);
  add_interaction(s, StraddleRule::kParticleHalves, InteractionType::kContact, {true, false, true}, x1, x2, c12, f12);
  add_particle(s, 0.8, 0.8, true);
  add_particle(s, 0.8, 0.4, true);   // part of it outside: no porosity correction in this rule
  const double V = 2.5;
  const Sample smp = normalise(s, V, StraddleRule::kParticleHalves);
  EXPECT_NEAR(smp.sigma[0], (1.9 * 5.0 + 0.95 * 5.0) / V, 1e-14);
  EXPECT_EQ(smp.sigma[1], 0.0);
  EXPECT_EQ(smp.sigma[4], 0.0);
  EXPECT_DOUBLE_EQ(smp.contacts, 2.0);
  EXPECT_DOUBLE_EQ(smp.particles, 2.0);
  EXPECT_DOUBLE_EQ(smp.coordination, 3.0 / 2.0);  // ends at inside centres: 2 + 1
  EXPECT_NEAR(smp.solid_fraction, 1.2 / V, 1e-15);
  // the sums are those of rule pfc (only the normalisation differs)
  StressSums p;
  add_interaction(p, StraddleRule::kParticle, InteractionType::kContact, {true, true, true}, x0, x1, c01, f01);
  add_interaction(p, StraddleRule::kParticle, InteractionType::kContact, {true, false, true}, x1, x2, c12, f12);
  for (int k = 0; k < StressSums::kParticles; ++k) EXPECT_EQ(p.v[k], s.v[k]) << k;
  // equilibrium: particle 0 is held by the wall at x = -0.95 (5 N to the right), so both
  // inside particles carry no net force; the average is then the boundary sum
  // -(1/V) sum x_c (x) f_c over the forces from outside (wall at -0.95: +5; outsider at 2.85: -5)
  const double xw[3] = {-0.95, 0, 0}, fw[3] = {5, 0, 0};
  add_interaction(s, StraddleRule::kParticleHalves, InteractionType::kWallContact, {true, false, true}, x0, xw, xw, fw);
  const double boundary = -(-0.95 * 5.0 + 2.85 * -5.0);
  EXPECT_NEAR(normalise(s, V, StraddleRule::kParticleHalves).sigma[0], boundary / V, 1e-14);
}

TEST(LoveWeber, WallContactUsesTheHalfBranchToTheContactPoint) {
  // Particle at y = 0.01 (r = 0.01) on a floor y = 0, pushed up by 5 N: compression 0.01 * 5 / V.
  const double xa[3] = {0.2, 0.0099, 0}, xw[3] = {0.2, 0.0, 0}, f[3] = {0.3, 5.0, 0};
  for (StraddleRule rule : {StraddleRule::kContactPoint, StraddleRule::kBothCentres, StraddleRule::kParticle}) {
    StressSums s;
    add_interaction(s, rule, InteractionType::kWallContact, kAll, xa, xw, xw, f);
    EXPECT_NEAR(tensor(s, 1, 1), 0.0099 * 5.0, 1e-15);
    EXPECT_NEAR(tensor(s, 1, 0), 0.0099 * 0.3, 1e-15);
    EXPECT_DOUBLE_EQ(tensor(s, 0, 0), 0.0);
    EXPECT_DOUBLE_EQ(s.v[StressSums::kContacts], 1.0);
    EXPECT_DOUBLE_EQ(s.v[StressSums::kContactEnds], 1.0);  // the wall is no particle
    EXPECT_DOUBLE_EQ(s.v[StressSums::kFabric + 1], 1.0);   // normal along y
    EXPECT_DOUBLE_EQ(s.v[StressSums::kFabricWeight], 1.0);
  }
  // particle rule: a wall never counts as a particle whose centre is inside
  StressSums p;
  add_interaction(p, StraddleRule::kParticle, InteractionType::kWallContact, {false, true, true}, xa, xw, xw, f);
  EXPECT_DOUBLE_EQ(tensor(p, 1, 1), 0.0);
  EXPECT_DOUBLE_EQ(p.v[StressSums::kContacts], 0.0);
}

TEST(LoveWeber, BondInTensionIsNegativeAndNotAContact) {
  const double xa[3] = {0, 0, 0}, xb[3] = {0.005, 0, 0}, xc[3] = {0.0025, 0, 0}, f[3] = {100.0, 0, 0};
  StressSums s;
  add_interaction(s, StraddleRule::kContactPoint, InteractionType::kBond, kAll, xa, xb, xc, f);
  EXPECT_NEAR(tensor(s, 0, 0), -0.5, 1e-15);
  EXPECT_DOUBLE_EQ(s.v[StressSums::kBonds], 1.0);
  EXPECT_DOUBLE_EQ(s.v[StressSums::kContacts], 0.0);
  EXPECT_DOUBLE_EQ(s.v[StressSums::kContactEnds], 0.0);
  EXPECT_DOUBLE_EQ(s.v[StressSums::kFabricWeight], 0.0);
  StressSums out;
  add_interaction(out, StraddleRule::kContactPoint, InteractionType::kBond, {true, true, false}, xa, xb, xc, f);
  EXPECT_DOUBLE_EQ(out.v[StressSums::kBonds], 0.0);
}

// A cluster in equilibrium (random pair and bond forces, each particle's net
// force cancelled by one wall contact on its surface).  The average stress of
// all interactions must equal the boundary-traction form -sum_walls x_c (x) f,
// which involves no branch vectors at all; and it must not depend on the origin.
TEST(LoveWeber, EquilibriumClusterMatchesBoundaryTractions) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int np = 30;
  for (double shift : {0.0, 7.5}) {
    std::mt19937_64 g(9);
    std::uniform_real_distribution<double> w(-1.0, 1.0);
    std::vector<double> x(3 * np), net(3 * np, 0.0);
    for (int i = 0; i < np; ++i)
      for (int k = 0; k < 3; ++k) x[3 * i + k] = w(g) + shift;
    StressSums s;
    for (int n = 0; n < 80; ++n) {
      const int a = static_cast<int>((w(g) + 1) * 0.5 * np) % np;
      const int b = (a + 1 + static_cast<int>((w(g) + 1) * 0.5 * (np - 1))) % np;
      if (a == b) continue;
      const double f[3] = {w(g), w(g), w(g)};
      const double xc[3] = {0.5 * (x[3 * a] + x[3 * b]), 0.5 * (x[3 * a + 1] + x[3 * b + 1]),
                            0.5 * (x[3 * a + 2] + x[3 * b + 2])};
      add_interaction(s, StraddleRule::kContactPoint, n % 4 ? InteractionType::kContact : InteractionType::kBond,
                      kAll, &x[3 * a], &x[3 * b], xc, f);
      for (int k = 0; k < 3; ++k) {
        net[3 * a + k] += f[k];
        net[3 * b + k] -= f[k];
      }
    }
    double boundary[9] = {};
    for (int i = 0; i < np; ++i) {
      const double fw[3] = {-net[3 * i], -net[3 * i + 1], -net[3 * i + 2]};
      const double dir[3] = {u(rng), u(rng), u(rng)};
      const double len = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
      const double xc[3] = {x[3 * i] + 0.01 * dir[0] / len, x[3 * i + 1] + 0.01 * dir[1] / len,
                            x[3 * i + 2] + 0.01 * dir[2] / len};
      add_interaction(s, StraddleRule::kContactPoint, InteractionType::kWallContact, kAll, &x[3 * i], xc, xc, fw);
      for (int p = 0; p < 3; ++p)
        for (int q = 0; q < 3; ++q) boundary[3 * p + q] -= xc[p] * fw[q];
    }
    for (int k = 0; k < 9; ++k) EXPECT_NEAR(s.v[StressSums::kS + k], boundary[k], 1e-12) << "shift " << shift;
  }
}

TEST(LoveWeber, SumsAddAcrossRanks) {
  std::mt19937_64 g(3);
  std::uniform_real_distribution<double> w(-1.0, 1.0);
  StressSums whole, part[3];
  for (int n = 0; n < 50; ++n) {
    const double xa[3] = {w(g), w(g), 0}, xb[3] = {w(g), w(g), 0}, xc[3] = {w(g), w(g), 0}, f[3] = {w(g), w(g), 0};
    const Membership m{w(g) > 0, w(g) > 0, w(g) > 0};
    add_interaction(whole, StraddleRule::kParticle, InteractionType::kContact, m, xa, xb, xc, f);
    add_interaction(part[n % 3], StraddleRule::kParticle, InteractionType::kContact, m, xa, xb, xc, f);
    add_particle(whole, 0.1, 0.05, m.a);
    add_particle(part[n % 3], 0.1, 0.05, m.a);
  }
  StressSums total;
  for (const auto &p : part) total.add(p);
  for (int k = 0; k < StressSums::kSize; ++k) EXPECT_NEAR(total.v[k], whole.v[k], 1e-13) << k;
}

TEST(LoveWeber, CoordinationAndFabricOfASquareCell) {
  // Four particles on a square, contacts along the four sides: normals along x and y.
  const double x[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  const double f[3] = {0, 0, 0};
  StressSums s;
  for (int k = 0; k < 4; ++k) {
    const double *a = x[k], *b = x[(k + 1) % 4];
    const double c[3] = {0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), 0};
    add_interaction(s, StraddleRule::kContactPoint, InteractionType::kContact, kAll, a, b, c, f);
    add_particle(s, 0.5, 0.5, true);
  }
  const auto out = derived(normalise(s, 1.0, StraddleRule::kContactPoint), 2);
  EXPECT_DOUBLE_EQ(out[column(2, "Z")], 2.0);
  EXPECT_DOUBLE_EQ(out[column(2, "fxx")], 0.5);
  EXPECT_DOUBLE_EQ(out[column(2, "fyy")], 0.5);
  EXPECT_DOUBLE_EQ(out[column(2, "fxy")], 0.0);
  EXPECT_DOUBLE_EQ(out[column(2, "fa")], 0.0);
  EXPECT_DOUBLE_EQ(out[column(2, "solid")], 2.0);
  EXPECT_DOUBLE_EQ(out[column(2, "particles")], 4.0);
}

TEST(LoveWeber, PrincipalValuesOfARotatedTensor2D) {
  // diag(s1, s3) rotated by a: sxx = c^2 s1 + s^2 s3, syy = s^2 s1 + c^2 s3, sxy = cs (s1 - s3)
  for (double deg : {-80.0, -45.0, 0.0, 20.0, 89.0, 90.0}) {
    const double a = deg * M_PI / 180, c = std::cos(a), s = std::sin(a), s1 = 60e3, s3 = 20e3;
    Sample smp;
    smp.sigma[0] = c * c * s1 + s * s * s3;
    smp.sigma[4] = s * s * s1 + c * c * s3;
    smp.sigma[1] = smp.sigma[3] = c * s * (s1 - s3);
    const auto out = derived(smp, 2);
    EXPECT_NEAR(out[column(2, "s1")], s1, 1e-9);
    EXPECT_NEAR(out[column(2, "s3")], s3, 1e-9);
    EXPECT_NEAR(out[column(2, "theta")], deg, 1e-9);
    EXPECT_NEAR(out[column(2, "p")], 40e3, 1e-9);
    EXPECT_NEAR(out[column(2, "q")], 20e3, 1e-9);
  }
}

TEST(LoveWeber, JacobiEigenDecomposition3D) {
  std::mt19937_64 g(11);
  std::uniform_real_distribution<double> w(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const double a[6] = {w(g), w(g), w(g), w(g), w(g), w(g)};
    double ev[3], vec[3][3];
    eigen_symmetric3(a, ev, vec);
    const double m[3][3] = {{a[0], a[3], a[4]}, {a[3], a[1], a[5]}, {a[4], a[5], a[2]}};
    EXPECT_GE(ev[0], ev[1]);
    EXPECT_GE(ev[1], ev[2]);
    EXPECT_NEAR(ev[0] + ev[1] + ev[2], a[0] + a[1] + a[2], 1e-13);
    for (int r = 0; r < 3; ++r) {
      double norm = 0.0;
      for (int i = 0; i < 3; ++i) {
        double mv = 0.0;
        for (int j = 0; j < 3; ++j) mv += m[i][j] * vec[r][j];
        EXPECT_NEAR(mv, ev[r] * vec[r][i], 1e-12);
        norm += vec[r][i] * vec[r][i];
      }
      EXPECT_NEAR(norm, 1.0, 1e-13);
    }
  }
  // already diagonal, unsorted: sorted values, axis vectors with positive sign
  const double d[6] = {1.0, 3.0, 2.0, 0, 0, 0};
  double ev[3], vec[3][3];
  eigen_symmetric3(d, ev, vec);
  EXPECT_EQ(ev[0], 3.0);
  EXPECT_EQ(ev[2], 1.0);
  EXPECT_EQ(vec[0][1], 1.0);
  EXPECT_EQ(vec[2][0], 1.0);
}

TEST(LoveWeber, ThreeDimensionalColumns) {
  // Uniaxial compression 10 along z plus hydrostatic 2: s1 = 12 along z, p, q by hand.
  Sample smp;
  smp.sigma[0] = smp.sigma[4] = 2.0;
  smp.sigma[8] = 12.0;
  const auto out = derived(smp, 3);
  EXPECT_NEAR(out[column(3, "s1")], 12.0, 1e-12);
  EXPECT_NEAR(out[column(3, "s3")], 2.0, 1e-12);
  EXPECT_NEAR(out[column(3, "n1z")], 1.0, 1e-12);
  EXPECT_NEAR(out[column(3, "p")], 16.0 / 3, 1e-12);
  EXPECT_NEAR(out[column(3, "q")], 10.0, 1e-12);
}

TEST(LoveWeber, WindowIsTheMeanOfItsSamples) {
  Window w;
  Sample a, b;
  a.sigma[4] = 10.0;
  a.contacts = 3;
  a.volume = 2.0;
  b.sigma[4] = 20.0;
  b.contacts = 4;
  b.volume = 2.0;
  w.add(a);
  w.add(b);
  EXPECT_EQ(w.count(), 2);
  const Sample m = w.mean();
  EXPECT_DOUBLE_EQ(m.sigma[4], 15.0);
  EXPECT_DOUBLE_EQ(m.contacts, 3.5);
  EXPECT_DOUBLE_EQ(m.volume, 2.0);
  w.clear();
  EXPECT_EQ(w.count(), 0);
  EXPECT_EQ(w.mean().sigma[4], 0.0);
}

TEST(LoveWeber, ColumnNamesAreUniqueAndFilled) {
  for (int dim : {2, 3}) {
    std::set<std::string> names;
    for (const Column &c : columns(dim)) {
      EXPECT_TRUE(names.insert(c.name).second) << c.name;
      EXPECT_GT(std::string(c.unit).size(), 0u);
    }
    Sample s;
    std::vector<double> out(columns(dim).size() + 1, -123.0);
    derive(s, dim, out.data());
    EXPECT_EQ(out.back(), -123.0);  // derive writes exactly columns(dim).size() values
  }
  EXPECT_EQ(columns(2).size(), 20u);
  EXPECT_EQ(columns(3).size(), 32u);
}

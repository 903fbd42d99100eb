// Chain geometry and ID lists (src_fix/core/chain_shape.h) against closed-form answers.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "chain_shape.h"

using namespace soilbag::core;

namespace {

// n points spaced evenly along the paper's bag outline (two semicircles of radius
// r0 joined by straight sides of length l0), centred on the origin.
std::vector<double> stadium(int n, double r0, double l0) {
  const double perimeter = 2 * M_PI * r0 + 2 * l0;
  std::vector<double> p;
  for (int k = 0; k < n; ++k) {
    double s = perimeter * k / n, x, y;
    if (s < l0) {
      x = -0.5 * l0 + s, y = -r0;
    } else if ((s -= l0) < M_PI * r0) {
      x = 0.5 * l0 + r0 * std::sin(s / r0), y = -r0 * std::cos(s / r0);
    } else if ((s -= M_PI * r0) < l0) {
      x = 0.5 * l0 - s, y = r0;
    } else {
      s -= l0;
      x = -0.5 * l0 - r0 * std::sin(s / r0), y = r0 * std::cos(s / r0);
    }
    p.insert(p.end(), {x, y, 0.0});
  }
  return p;
}

}  // namespace

TEST(ChainShape, Square) {
  const std::vector<double> p = {0, 0, 2, 0, 2, 1, 0, 1};
  const ChainShape s = chain_shape(p.data(), 4, 2, true);
  EXPECT_DOUBLE_EQ(s.length, 6.0);
  EXPECT_DOUBLE_EQ(s.area, 2.0);
  EXPECT_DOUBLE_EQ(s.width(), 2.0);
  EXPECT_DOUBLE_EQ(s.height(), 1.0);
  EXPECT_DOUBLE_EQ(s.xc, 1.0);
  EXPECT_DOUBLE_EQ(s.yc, 0.5);
  // clockwise order gives the same (positive) area; an open chain has no closing segment
  const std::vector<double> q = {0, 0, 0, 1, 2, 1, 2, 0};
  EXPECT_DOUBLE_EQ(chain_shape(q.data(), 4, 2, true).area, 2.0);
  EXPECT_DOUBLE_EQ(chain_shape(p.data(), 4, 2, false).length, 5.0);
}

TEST(ChainShape, PaperBagOutline) {
  // Eqs. 8-9: L0 = 2 pi r0 + 2 l0 = 0.9142 m, S0 = pi r0^2 + 2 r0 l0
  const double r0 = 0.05, l0 = 0.30;
  const std::vector<double> p = stadium(180, r0, l0);
  const ChainShape s = chain_shape(p.data(), 180, 3, true);
  const double L0 = 2 * M_PI * r0 + 2 * l0, S0 = M_PI * r0 * r0 + 2 * r0 * l0;
  std::printf("180-point outline: L = %.6f m (L0 %.6f), S = %.7f m^2 (S0 %.7f)\n", s.length, L0, s.area, S0);
  EXPECT_NEAR(s.length / L0, 1.0, 2e-4);  // chords of the arcs are a little shorter
  EXPECT_NEAR(s.area / S0, 1.0, 1e-3);
  // the arc ends need not carry a point: short of B by at most 2 r0 (1 - cos(dphi/2)), dphi = 0.1016 rad
  EXPECT_NEAR(s.width(), 0.40, 2 * r0 * (1 - std::cos(0.0508)));
  EXPECT_NEAR(s.height(), 0.10, 1e-12);
  EXPECT_NEAR(s.xc, 0.0, 1e-12);
  EXPECT_NEAR(s.yc, 0.0, 1e-12);
}

TEST(ChainIds, ParsesWithComments) {
  std::vector<long> ids;
  std::string err;
  ASSERT_TRUE(parse_id_list("# bag\n1 2 3\n  4\t5 # tail\n\n6\n", ids, err)) << err;
  EXPECT_EQ(ids, (std::vector<long>{1, 2, 3, 4, 5, 6}));
}

TEST(ChainIds, RejectsBadTokens) {
  std::vector<long> ids;
  std::string err;
  EXPECT_FALSE(parse_id_list("1 2\n3 x4\n", ids, err));
  EXPECT_EQ(err, "line 2: 'x4' is not a positive integer atom ID");
  EXPECT_FALSE(parse_id_list("0\n", ids, err));
  EXPECT_EQ(err, "line 1: '0' is not a positive integer atom ID");
  EXPECT_FALSE(parse_id_list("2.5", ids, err));
}

TEST(ChainLengths, ParsesWithComments) {
  std::vector<double> l;
  std::string err;
  ASSERT_TRUE(parse_length_list("# r0 [m]\n5.0e-3 0.00499 # tail\n\n1\n", l, err)) << err;
  EXPECT_EQ(l, (std::vector<double>{5.0e-3, 0.00499, 1.0}));
}

TEST(ChainLengths, RejectsNonPositiveAndNonFinite) {
  for (const char *bad : {"0", "-1e-3", "inf", "nan", "1e-3x", "1e999"}) {
    std::vector<double> l;
    std::string err;
    EXPECT_FALSE(parse_length_list(std::string("1e-3\n") + bad, l, err)) << bad;
    EXPECT_EQ(err, std::string("line 2: '") + bad + "' is not a finite length > 0");
  }
}

TEST(ChainIds, ChainProblems) {
  EXPECT_EQ(chain_problem({1, 2}, false), "");
  EXPECT_EQ(chain_problem({1}, false), "an open chain needs at least 2 atoms, got 1");
  EXPECT_EQ(chain_problem({1, 2}, true), "a closed chain needs at least 3 atoms, got 2");
  EXPECT_EQ(chain_problem({1, 2, 3, 2}, true), "atom ID 2 appears twice");
}

// Unit tests of the measurement-domain geometry (src_fix/core/region_geometry.h).
// Independent answers: circular-segment and lens formulas written out here,
// and brute-force midpoint integration on fine grids.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "region_geometry.h"

using namespace soilbag::core;

namespace {

// Area of {inside} within the disk by an n x n midpoint grid over its bounding square.
template <class F>
double grid_area(double cx, double cy, double r, F inside, int n = 2000) {
  const double h = 2 * r / n;
  long hits = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double x = cx - r + (i + 0.5) * h, y = cy - r + (j + 0.5) * h;
      if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r && inside(x, y)) ++hits;
    }
  return hits * h * h;
}

double segment(double r, double h) { return r * r * std::acos(h / r) - h * std::sqrt(r * r - h * h); }

}  // namespace

TEST(RegionGeometry, DiskRectangleSimpleCases) {
  const double r = 0.004, A = M_PI * r * r;
  EXPECT_NEAR(disk_rectangle_overlap(0.5, 0.5, r, 0, 1, 0, 1), A, 1e-18);          // inside
  EXPECT_EQ(disk_rectangle_overlap(2.0, 0.5, r, 0, 1, 0, 1), 0.0);                 // outside
  EXPECT_NEAR(disk_rectangle_overlap(0.0, 0.5, r, 0, 1, 0, 1), A / 2, 1e-18);      // centre on an edge
  EXPECT_NEAR(disk_rectangle_overlap(0.0, 0.0, r, 0, 1, 0, 1), A / 4, 1e-18);      // centre on a corner
  // one straight cut at distance h from the centre: a circular segment
  for (double h : {-0.003, -0.001, 0.0, 0.0005, 0.0025, 0.0039}) {
    const double inside_part = h >= 0 ? segment(r, h) : A - segment(r, -h);
    EXPECT_NEAR(disk_rectangle_overlap(0.5, 0.1, r, 0.5 + h, 1, 0, 1), inside_part, 1e-12 * A)
        << h;
  }
  // rectangle inside the disk: its own area
  EXPECT_NEAR(disk_rectangle_overlap(0, 0, 1.0, -0.3, 0.2, -0.1, 0.4), 0.25, 1e-15);
  // degenerate rectangles
  EXPECT_EQ(disk_rectangle_overlap(0, 0, 1.0, 0.2, 0.2, -1, 1), 0.0);
}

TEST(RegionGeometry, DiskRectangleMatchesGridIntegration) {
  std::mt19937_64 g(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int t = 0; t < 12; ++t) {
    const double r = 0.5 + 0.4 * u(g), cx = u(g), cy = u(g);
    const double xlo = u(g) - 0.3, xhi = xlo + 0.2 + std::fabs(u(g)), ylo = u(g) - 0.3, yhi = ylo + 0.1 + std::fabs(u(g));
    const double exact = disk_rectangle_overlap(cx, cy, r, xlo, xhi, ylo, yhi);
    const double grid = grid_area(cx, cy, r, [&](double x, double y) { return x >= xlo && x <= xhi && y >= ylo && y <= yhi; });
    EXPECT_NEAR(exact, grid, 2e-3 * M_PI * r * r) << t;  // grid error ~ perimeter x h
  }
}

TEST(RegionGeometry, DiskDiskLens) {
  EXPECT_EQ(disk_disk_overlap(3.0, 1.0, 2.0), 0.0);
  EXPECT_NEAR(disk_disk_overlap(0.5, 1.0, 2.0), M_PI, 1e-15);           // small one inside
  // equal disks at distance r: lens 2 r^2 (pi/3 - sqrt(3)/4)
  EXPECT_NEAR(disk_disk_overlap(1.0, 1.0, 1.0), 2 * (M_PI / 3 - std::sqrt(3.0) / 4), 1e-14);
  // a small disk centred on the rim of a very large one: nearly half
  EXPECT_NEAR(disk_disk_overlap(1000.0, 1.0, 1000.0), M_PI / 2, 2e-3);
  std::mt19937_64 g(8);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int t = 0; t < 8; ++t) {
    const double r = 0.3 + 0.5 * u(g), R = 0.3 + u(g), d = (r + R) * u(g);
    const double grid = grid_area(0, 0, r, [&](double x, double y) { return (x - d) * (x - d) + y * y <= R * R; });
    EXPECT_NEAR(disk_disk_overlap(d, r, R), grid, 2e-3 * M_PI * r * r) << t;
  }
}

TEST(RegionGeometry, BallBallLens) {
  const double r = 0.01;
  EXPECT_NEAR(ball_ball_overlap(r, r, r), 5.0 / 12.0 * M_PI * r * r * r, 1e-20);  // equal balls, d = r
  EXPECT_NEAR(ball_ball_overlap(0.0, r, 2 * r), 4.0 / 3 * M_PI * r * r * r, 1e-20);
  EXPECT_EQ(ball_ball_overlap(3 * r, r, r), 0.0);
  // a ball centred on a plane-like huge sphere: half
  EXPECT_NEAR(ball_ball_overlap(1e4 * r, r, 1e4 * r), 2.0 / 3 * M_PI * r * r * r, 1e-3 * r * r * r);
}

TEST(RegionGeometry, QuadraturePointsRepresentAreaAndVolume) {
  const double c[3] = {0, 0, 0};
  // half-plane, quarter, disk of half radius (area 1/4)
  EXPECT_NEAR(particle_fraction_inside(c, 1.0, 2, [](double x, double, double) { return x > 0; }), 0.5, 0.01);
  EXPECT_NEAR(particle_fraction_inside(c, 1.0, 2, [](double x, double y, double) { return x > 0 && y > 0; }), 0.25, 0.01);
  EXPECT_NEAR(particle_fraction_inside(c, 1.0, 2, [](double x, double y, double) { return x * x + y * y < 0.25; }), 0.25, 0.01);
  // a cut at x = 0.5 keeps the segment (acos(0.5) - 0.5 sqrt(0.75)) / pi
  EXPECT_NEAR(particle_fraction_inside(c, 1.0, 2, [](double x, double, double) { return x > 0.5; }),
              segment(1.0, 0.5) / M_PI, 0.01);
  // 3D: half space, octant, cap above z = 0.5 (volume pi h^2 (3 - h)/3 with h = 0.5)
  EXPECT_NEAR(particle_fraction_inside(c, 1.0, 3, [](double, double, double z) { return z > 0; }), 0.5, 0.01);
  EXPECT_NEAR(particle_fraction_inside(c, 1.0, 3, [](double x, double y, double z) { return x > 0 && y > 0 && z > 0; }),
              0.125, 0.01);
  EXPECT_NEAR(particle_fraction_inside(c, 1.0, 3, [](double, double, double z) { return z > 0.5; }),
              (M_PI * 0.25 * 2.5 / 3) / (4 * M_PI / 3), 0.015);
}

TEST(RegionGeometry, ShapeVolumesAndMembership) {
  Shape rect;
  rect.kind = Shape::kRectangle;
  rect.lo[0] = 0.1; rect.hi[0] = 0.3; rect.lo[1] = 0.0; rect.hi[1] = 0.1;
  EXPECT_NEAR(rect.volume(), 0.02, 1e-16);
  EXPECT_TRUE(rect.contains(0.1, 0.05, 123.0));   // closed, ignores z
  EXPECT_FALSE(rect.contains(0.31, 0.05, 0.0));

  Shape circle;
  circle.kind = Shape::kCircle;
  circle.centre[0] = 0.2; circle.centre[1] = 0.05; circle.radius = 0.04;
  EXPECT_NEAR(circle.volume(), M_PI * 0.0016, 1e-16);
  const double on_rim[3] = {0.24, 0.05, 0.0};
  EXPECT_NEAR(circle.particle_overlap(on_rim, 0.002), disk_disk_overlap(0.04, 0.002, 0.04), 1e-12 * 1.3e-5);

  Shape box;
  box.kind = Shape::kBox;
  for (int k = 0; k < 3; ++k) { box.lo[k] = 0.0; box.hi[k] = 1.0; }
  const double deep[3] = {0.5, 0.5, 0.5}, face[3] = {0.0, 0.5, 0.5}, edge[3] = {0.0, 0.0, 0.5};
  const double vs = 4.0 / 3 * M_PI * 1e-3;
  EXPECT_NEAR(box.particle_overlap(deep, 0.1), vs, 1e-15);
  EXPECT_NEAR(box.particle_overlap(face, 0.1), vs / 2, 0.01 * vs);
  EXPECT_NEAR(box.particle_overlap(edge, 0.1), vs / 4, 0.01 * vs);

  Shape cyl;
  cyl.kind = Shape::kCylinder;
  cyl.axis = 2;
  cyl.centre[0] = 0.0; cyl.centre[1] = 0.0; cyl.radius = 1.0; cyl.lo[2] = -1.0; cyl.hi[2] = 2.0;
  EXPECT_NEAR(cyl.volume(), 3 * M_PI, 1e-14);
  EXPECT_TRUE(cyl.contains(0.6, 0.6, 1.9));
  EXPECT_FALSE(cyl.contains(0.8, 0.8, 0.0));
  const double cap[3] = {0.0, 0.0, 2.0};
  EXPECT_NEAR(cyl.particle_overlap(cap, 0.1), vs / 2, 0.01 * vs);

  Shape ball;
  ball.kind = Shape::kBall;
  ball.radius = 2.0;
  EXPECT_NEAR(ball.volume(), 32.0 / 3 * M_PI, 1e-13);
}

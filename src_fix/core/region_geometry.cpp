// Measurement-domain geometry: see region_geometry.h.
#include "region_geometry.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace soilbag {
namespace core {

namespace {

// Antiderivative of sqrt(r^2 - x^2) on [-r, r].
double chord_integral(double x, double r) {
  const double t = std::max(-1.0, std::min(1.0, x / r));
  return 0.5 * (x * std::sqrt(std::max(0.0, r * r - x * x)) + r * r * std::asin(t));
}

double sphere_volume(double r) { return 4.0 / 3.0 * M_PI * r * r * r; }

}  // namespace

// Integrates the height of the disk inside the y-range over the x-range, split
// where the circle crosses y = y1 or y = y2 so each piece has one closed form.
double disk_rectangle_overlap(double cx, double cy, double r, double xlo, double xhi, double ylo,
                              double yhi) {
  const double a = std::max(xlo - cx, -r), b = std::min(xhi - cx, r);
  const double y1 = ylo - cy, y2 = yhi - cy;
  if (!(a < b) || !(y1 < y2) || r <= 0.0) return 0.0;
  double cuts[6] = {a, b};
  int n = 2;
  for (double y : {y1, y2}) {
    if (std::fabs(y) >= r) continue;
    const double x = std::sqrt(r * r - y * y);
    for (double c : {-x, x})
      if (c > a && c < b) cuts[n++] = c;
  }
  for (int i = 1; i < n; ++i)  // insertion sort of at most 6 values
    for (int j = i; j > 0 && cuts[j] < cuts[j - 1]; --j) std::swap(cuts[j], cuts[j - 1]);
  double area = 0.0;
  for (int k = 0; k + 1 < n; ++k) {
    const double u = cuts[k], w = cuts[k + 1];
    if (!(w > u)) continue;
    const double m = 0.5 * (u + w);
    const double s = std::sqrt(std::max(0.0, r * r - m * m));
    const bool top_is_line = y2 < s, bottom_is_line = y1 > -s;
    const double top = top_is_line ? y2 : s, bottom = bottom_is_line ? y1 : -s;
    if (top <= bottom) continue;
    const double arc = chord_integral(w, r) - chord_integral(u, r);  // integral of s
    area += (top_is_line ? y2 * (w - u) : arc) - (bottom_is_line ? y1 * (w - u) : -arc);
  }
  return area;
}

double disk_disk_overlap(double d, double r, double R) {
  if (r <= 0.0 || R <= 0.0 || d >= r + R) return 0.0;
  if (d <= std::fabs(R - r)) {
    const double m = std::min(r, R);
    return M_PI * m * m;
  }
  const double alpha = std::acos(std::max(-1.0, std::min(1.0, (d * d + r * r - R * R) / (2.0 * d * r))));
  const double beta = std::acos(std::max(-1.0, std::min(1.0, (d * d + R * R - r * r) / (2.0 * d * R))));
  const double k = (-d + r + R) * (d + r - R) * (d - r + R) * (d + r + R);
  return r * r * alpha + R * R * beta - 0.5 * std::sqrt(std::max(0.0, k));
}

double ball_ball_overlap(double d, double r, double R) {
  if (r <= 0.0 || R <= 0.0 || d >= r + R) return 0.0;
  if (d <= std::fabs(R - r)) return sphere_volume(std::min(r, R));
  const double h = r + R - d;
  return M_PI * h * h * (d * d + 2.0 * d * R - 3.0 * R * R + 2.0 * d * r + 6.0 * r * R - 3.0 * r * r) /
         (12.0 * d);
}

const std::vector<double> &unit_disk_points() {
  // Sunflower (Vogel) spiral: point k at radius sqrt((k + 1/2)/n), angle k times
  // the golden angle; each point stands for an equal share of the area.
  static const std::vector<double> pts = [] {
    const int n = 256;
    const double golden = M_PI * (3.0 - std::sqrt(5.0));
    std::vector<double> p;
    p.reserve(2 * n);
    for (int k = 0; k < n; ++k) {
      const double rho = std::sqrt((k + 0.5) / n), phi = k * golden;
      p.push_back(rho * std::cos(phi));
      p.push_back(rho * std::sin(phi));
    }
    return p;
  }();
  return pts;
}

const std::vector<double> &unit_ball_points() {
  // Cell centres of a 12^3 grid over [-1, 1]^3 that fall inside the unit ball (912 points).
  static const std::vector<double> pts = [] {
    const int n = 12;
    std::vector<double> p;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) {
          const double x = -1.0 + (i + 0.5) * 2.0 / n, y = -1.0 + (j + 0.5) * 2.0 / n,
                       z = -1.0 + (k + 0.5) * 2.0 / n;
          if (x * x + y * y + z * z <= 1.0) p.insert(p.end(), {x, y, z});
        }
    return p;
  }();
  return pts;
}

double Shape::volume() const {
  switch (kind) {
    case kRectangle: return (hi[0] - lo[0]) * (hi[1] - lo[1]);  // x 1 m
    case kCircle: return M_PI * radius * radius;
    case kBox: return (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
    case kBall: return sphere_volume(radius);
    case kCylinder: return M_PI * radius * radius * (hi[axis] - lo[axis]);
  }
  return 0.0;
}

bool Shape::contains(double x, double y, double z) const {
  const double p[3] = {x, y, z};
  switch (kind) {
    case kRectangle: return x >= lo[0] && x <= hi[0] && y >= lo[1] && y <= hi[1];
    case kCircle: {
      const double dx = x - centre[0], dy = y - centre[1];
      return dx * dx + dy * dy <= radius * radius;
    }
    case kBox:
      return x >= lo[0] && x <= hi[0] && y >= lo[1] && y <= hi[1] && z >= lo[2] && z <= hi[2];
    case kBall: {
      const double dx = x - centre[0], dy = y - centre[1], dz = z - centre[2];
      return dx * dx + dy * dy + dz * dz <= radius * radius;
    }
    case kCylinder: {
      if (p[axis] < lo[axis] || p[axis] > hi[axis]) return false;
      double r2 = 0.0;
      for (int k = 0; k < 3; ++k)
        if (k != axis) r2 += (p[k] - centre[k]) * (p[k] - centre[k]);
      return r2 <= radius * radius;
    }
  }
  return false;
}

double Shape::particle_overlap(const double c[3], double r) const {
  switch (kind) {
    case kRectangle:
      if (c[0] - r >= lo[0] && c[0] + r <= hi[0] && c[1] - r >= lo[1] && c[1] + r <= hi[1]) return M_PI * r * r;
      return disk_rectangle_overlap(c[0], c[1], r, lo[0], hi[0], lo[1], hi[1]);
    case kCircle: {
      const double dx = c[0] - centre[0], dy = c[1] - centre[1], d2 = dx * dx + dy * dy;
      if (r <= radius && d2 <= (radius - r) * (radius - r)) return M_PI * r * r;  // no root, no arc
      if (d2 >= (radius + r) * (radius + r)) return 0.0;
      return disk_disk_overlap(std::sqrt(d2), r, radius);
    }
    case kBall:
      return ball_ball_overlap(std::sqrt((c[0] - centre[0]) * (c[0] - centre[0]) +
                                         (c[1] - centre[1]) * (c[1] - centre[1]) +
                                         (c[2] - centre[2]) * (c[2] - centre[2])),
                               r, radius);
    case kBox: {
      bool inside = true;
      for (int k = 0; k < 3; ++k) {
        if (c[k] + r <= lo[k] || c[k] - r >= hi[k]) return 0.0;
        if (c[k] - r < lo[k] || c[k] + r > hi[k]) inside = false;
      }
      if (inside) return sphere_volume(r);
      break;
    }
    case kCylinder: {
      if (c[axis] + r <= lo[axis] || c[axis] - r >= hi[axis]) return 0.0;
      double r2 = 0.0;
      for (int k = 0; k < 3; ++k)
        if (k != axis) r2 += (c[k] - centre[k]) * (c[k] - centre[k]);
      const double rho = std::sqrt(r2);
      if (rho >= radius + r) return 0.0;
      if (rho + r <= radius && c[axis] - r >= lo[axis] && c[axis] + r <= hi[axis]) return sphere_volume(r);
      break;
    }
  }
  // 3D box or cylinder cutting the sphere: quadrature.
  return sphere_volume(r) *
         particle_fraction_inside(c, r, 3, [this](double x, double y, double z) { return contains(x, y, z); });
}

}  // namespace core
}  // namespace soilbag

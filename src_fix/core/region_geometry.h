// Measurement-domain geometry, engine-free: the volume V of a domain and the
// part of a particle (disk in 2D, sphere in 3D) that lies inside it, for the
// solid fraction (and PFC's porosity correction).
//
// Shapes the package recognises from a LIGGGHTS region (in 2D: the section of
// the region by the particles' plane z = 0):
//   2D rectangle (region block; cylinder along x or y), 2D circle (region
//   sphere; cylinder along z), 3D box, 3D ball, 3D cylinder along x, y or z.
// 2D overlaps are exact (circle-rectangle by integrating the circle's
// chord, circle-circle lens); the 3D ball-ball lens is exact; 3D box and cylinder
// use a fixed quadrature of the ball.  Any other region is tested point by point
// (quadrature with the region's own inside test).
#ifndef SOILBAG_CORE_REGION_GEOMETRY_H
#define SOILBAG_CORE_REGION_GEOMETRY_H

#include <vector>

namespace soilbag {
namespace core {

/// Area of the disk (centre cx, cy; radius r) inside the rectangle
/// [xlo, xhi] x [ylo, yhi].  Exact.
double disk_rectangle_overlap(double cx, double cy, double r, double xlo, double xhi, double ylo,
                              double yhi);

/// Area shared by two disks of radii r and R whose centres are d apart.  Exact.
double disk_disk_overlap(double d, double r, double R);

/// Volume shared by two balls of radii r and R whose centres are d apart.  Exact.
double ball_ball_overlap(double d, double r, double R);

/// Fixed point sets for the quadrature of the part of a particle inside a
/// shape: points of the unit disk (2D) or unit ball (3D), each representing an
/// equal share of its area (volume).
const std::vector<double> &unit_disk_points();  ///< x0 y0 x1 y1 ... (sunflower spiral)
const std::vector<double> &unit_ball_points();  ///< x0 y0 z0 ... (cubic grid inside the ball)

/// Fraction of the particle (centre c, radius r) for which `inside(x, y, z)` holds,
/// by the point set of its dimension (2D: points in the plane z = c[2]).
template <class Inside>
double particle_fraction_inside(const double c[3], double r, int dimension, Inside &&inside) {
  const std::vector<double> &pts = dimension == 2 ? unit_disk_points() : unit_ball_points();
  const int stride = dimension == 2 ? 2 : 3;
  const int n = static_cast<int>(pts.size()) / stride;
  int hits = 0;
  for (int k = 0; k < n; ++k) {
    const double *p = &pts[stride * k];
    if (inside(c[0] + r * p[0], c[1] + r * p[1], c[2] + (stride == 3 ? r * p[2] : 0.0))) ++hits;
  }
  return static_cast<double>(hits) / n;
}

/// A measurement domain of known shape.
struct Shape {
  enum Kind { kRectangle, kCircle, kBox, kBall, kCylinder };
  Kind kind = kRectangle;
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};  ///< rectangle, box; cylinder: lo/hi along its axis
  double centre[3] = {0, 0, 0};                  ///< circle, ball; cylinder: the two other coordinates
  double radius = 0.0;                           ///< circle, ball, cylinder
  int axis = 2;                                  ///< cylinder axis 0, 1, 2 (x, y, z)

  /// Area (2D shapes, per metre of thickness: m^2 x 1 m) or volume.
  double volume() const;
  /// Point test (closed shape; 2D shapes ignore z).
  bool contains(double x, double y, double z) const;
  /// Part of the particle of centre c and radius r inside the shape: area for the
  /// 2D shapes (disk), volume for the 3D ones (sphere).
  double particle_overlap(const double c[3], double r) const;
};

}  // namespace core
}  // namespace soilbag

#endif

// Uniform grid of points for the segment contacts' candidate search, engine-free.
//
// The granular pair list cannot serve here: it holds particle pairs closer
// than r_i + r_j + skin, and a disk touching the middle of a stretched bond is
// farther than that from both bond particles (see docs/fix_bag_chain.md).  The
// search bins the candidate particles once per neighbour-list build and, for
// each segment, visits the particles in the cells its bounding box (grown by
// the search reach) covers: O(particles + segments) per build.
#ifndef SOILBAG_CORE_SEGMENT_GRID_H
#define SOILBAG_CORE_SEGMENT_GRID_H

#include <algorithm>
#include <cmath>
#include <vector>

namespace soilbag {
namespace core {

class PointGrid {
 public:
  /// Bins n points (x = xy[stride*k], y = xy[stride*k + 1]) with cells of at
  /// least `cell` (grown so that the grid has at most about 4 n + 64 cells).
  void build(const double *xy, int stride, int n, double cell) {
    n_ = n;
    cell_start_.clear();
    items_.clear();
    if (n <= 0) return;
    xlo_ = ylo_ = INFINITY;
    double xhi = -INFINITY, yhi = -INFINITY;
    for (int k = 0; k < n; ++k) {
      const double x = xy[stride * k], y = xy[stride * k + 1];
      xlo_ = std::min(xlo_, x), xhi = std::max(xhi, x);
      ylo_ = std::min(ylo_, y), yhi = std::max(yhi, y);
    }
    cell_ = cell > 0.0 ? cell : 1.0;
    const double limit = 4.0 * n + 64.0;
    if (!std::isfinite(xhi - xlo_) || !std::isfinite(yhi - ylo_)) cell_ = INFINITY;  // one cell
    for (;;) {
      const double nx = std::isfinite(cell_) ? std::floor((xhi - xlo_) / cell_) + 1.0 : 1.0;
      const double ny = std::isfinite(cell_) ? std::floor((yhi - ylo_) / cell_) + 1.0 : 1.0;
      if (nx * ny <= limit) {
        nx_ = static_cast<int>(nx);
        ny_ = static_cast<int>(ny);
        break;
      }
      cell_ *= 2.0;
    }
    cell_start_.assign(static_cast<size_t>(nx_) * ny_ + 1, 0);
    std::vector<int> cell_of(n);
    for (int k = 0; k < n; ++k) {
      cell_of[k] = index(xy[stride * k], xy[stride * k + 1]);
      ++cell_start_[cell_of[k] + 1];
    }
    for (size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
    items_.resize(n);
    std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (int k = 0; k < n; ++k) items_[fill[cell_of[k]]++] = k;
  }

  /// Calls visit(k) for every point k within the bounding box of segment AB
  /// grown by `reach` (a superset of the points within `reach` of the segment).
  template <class Visit>
  void visit_near_segment(double ax, double ay, double bx, double by, double reach, Visit &&visit) const {
    if (n_ <= 0) return;
    const int i0 = clampx(std::min(ax, bx) - reach), i1 = clampx(std::max(ax, bx) + reach);
    const int j0 = clampy(std::min(ay, by) - reach), j1 = clampy(std::max(ay, by) + reach);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const int c = j * nx_ + i;
        for (int m = cell_start_[c]; m < cell_start_[c + 1]; ++m) visit(items_[m]);
      }
  }

 private:
  int n_ = 0, nx_ = 0, ny_ = 0;
  double xlo_ = 0.0, ylo_ = 0.0, cell_ = 1.0;
  std::vector<int> cell_start_, items_;

  int index(double x, double y) const { return clampy(y) * nx_ + clampx(x); }
  int clampx(double x) const {
    const double f = std::floor((x - xlo_) / cell_);
    return !(f > 0.0) ? 0 : (f >= nx_ ? nx_ - 1 : static_cast<int>(f));  // NaN: cell 0
  }
  int clampy(double y) const {
    const double f = std::floor((y - ylo_) / cell_);
    return !(f > 0.0) ? 0 : (f >= ny_ ? ny_ - 1 : static_cast<int>(f));
  }
};

}  // namespace core
}  // namespace soilbag

#endif

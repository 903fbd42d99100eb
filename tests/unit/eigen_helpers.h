// Small dense linear algebra for the unit tests (independent answers for the
// critical-time-step estimates): the largest eigenvalue of a symmetric matrix.
#ifndef SOILBAG_TESTS_EIGEN_HELPERS_H
#define SOILBAG_TESTS_EIGEN_HELPERS_H

#include <algorithm>
#include <cmath>
#include <vector>

namespace soilbag_test {

/// Largest eigenvalue of the symmetric n x n matrix a (row-major), cyclic Jacobi.
inline double largest_eigenvalue(std::vector<double> a, int n) {
  for (int sweep = 0; sweep < 100; ++sweep) {
    double off = 0.0, diag = 0.0;
    for (int p = 0; p < n; ++p) {
      diag += a[p * n + p] * a[p * n + p];
      for (int q = p + 1; q < n; ++q) off += a[p * n + q] * a[p * n + q];
    }
    if (off <= 1e-30 * diag) break;
    for (int p = 0; p < n; ++p)
      for (int q = p + 1; q < n; ++q) {
        const double apq = a[p * n + q];
        if (std::fabs(apq) < 1e-300) continue;
        const double theta = 0.5 * (a[q * n + q] - a[p * n + p]) / apq;
        const double t = (theta >= 0 ? 1.0 : -1.0) / (std::fabs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
        for (int k = 0; k < n; ++k) {
          const double akp = a[k * n + p], akq = a[k * n + q];
          a[k * n + p] = c * akp - s * akq;
          a[k * n + q] = s * akp + c * akq;
        }
        for (int k = 0; k < n; ++k) {
          const double apk = a[p * n + k], aqk = a[q * n + k];
          a[p * n + k] = c * apk - s * aqk;
          a[q * n + k] = s * apk + c * aqk;
        }
      }
  }
  double big = a[0];
  for (int i = 1; i < n; ++i) big = std::max(big, a[i * n + i]);
  return big;
}

}  // namespace soilbag_test

#endif

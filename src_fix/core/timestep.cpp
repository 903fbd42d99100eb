#include "timestep.h"

#include <cmath>

namespace soilbag {
namespace core {

void DofRow::add_spring(double k, double other) {
  if (!(k > 0.0)) return;
  sum += k / mass;
  if (std::isfinite(other)) sum += k / std::sqrt(mass * other);
}

void DofRow::add_block(double norm, double other) {
  if (!(norm > 0.0) || !std::isfinite(other)) return;
  sum += norm / std::sqrt(mass * other);
}

double verlet_limit(double omega2, double beta) {
  if (!(omega2 > 0.0)) return std::numeric_limits<double>::infinity();
  const double b = beta > 0.0 ? beta : 0.0;
  return 2.0 / std::sqrt(omega2) * (std::sqrt(1.0 + b * b) - b);
}

double spring_limit(double mass, double stiffness, double beta) {
  if (!(stiffness > 0.0)) return std::numeric_limits<double>::infinity();
  return verlet_limit(stiffness / mass, beta);
}

double pair_limit(double m1, double m2, double stiffness, double beta) {
  if (!(stiffness > 0.0)) return std::numeric_limits<double>::infinity();
  const double mu = std::isfinite(m2) ? m1 * m2 / (m1 + m2) : m1;
  return verlet_limit(stiffness / mu, beta);
}

void TimestepLimit::consider(double limit, const std::string &label) {
  if (limit < dt) {
    dt = limit;
    what = label;
  }
}

TimestepVerdict judge_timestep(double dt, double limit, double warn_fraction) {
  if (!(dt < limit)) return TimestepVerdict::kUnstable;
  if (dt > warn_fraction * limit) return TimestepVerdict::kWarn;
  return TimestepVerdict::kOk;
}

}  // namespace core
}  // namespace soilbag

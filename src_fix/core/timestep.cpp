#include "timestep.h"

#include <algorithm>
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

LinkBlocks link_blocks(double kn, double ks, double la, double lb, double kb, double kw) {
  LinkBlocks b;
  b.uu = std::max(kn, ks);
  b.u_tha = ks * std::fabs(la);
  b.u_thb = ks * std::fabs(lb);
  b.tha_tha = std::max(ks * la * la + kb, kw);
  b.thb_thb = std::max(ks * lb * lb + kb, kw);
  b.tha_thb = std::max(std::fabs(ks * la * lb - kb), kw);
  return b;
}

void add_link_side(const LinkBlocks &b, bool side_b, DofRow &u, DofRow &th, double m_other, double i_other) {
  const double u_th_self = side_b ? b.u_thb : b.u_tha, u_th_other = side_b ? b.u_tha : b.u_thb;
  u.add_block(b.uu, u.mass);
  u.add_block(b.uu, m_other);
  u.add_block(u_th_self, th.mass);
  u.add_block(u_th_other, i_other);
  th.add_block(side_b ? b.thb_thb : b.tha_tha, th.mass);
  th.add_block(b.tha_thb, i_other);
  th.add_block(u_th_self, u.mass);
  th.add_block(u_th_self, m_other);
}

void add_link_rows(const LinkBlocks &b, DofRow &ua, DofRow &tha, DofRow &ub, DofRow &thb) {
  add_link_side(b, false, ua, tha, ub.mass, thb.mass);
  add_link_side(b, true, ub, thb, ua.mass, tha.mass);
}

void ParticleRows::add(const LinkBlocks &k, const LinkBlocks *c, bool side_b, double m_other, double i_other,
                       const SpringRef &ref) {
  const double u0 = ku.sum, th0 = kth.sum;
  add_link_side(k, side_b, ku, kth, m_other, i_other);
  if (c) add_link_side(*c, side_b, cu, cth, m_other, i_other);
  if (ku.sum - u0 > top_u) {
    top_u = ku.sum - u0;
    ref_u = ref;
  }
  if (kth.sum - th0 > top_th) {
    top_th = kth.sum - th0;
    ref_th = ref;
  }
}

RowsSummary summarize(const std::vector<ParticleRows> &rows) {
  RowsSummary s;
  for (size_t i = 0; i < rows.size(); ++i) {
    const ParticleRows &r = rows[i];
    if (r.ku.sum > s.omega2) s = {r.ku.sum, static_cast<int>(i), false, s.gamma};
    if (r.kth.sum > s.omega2) s = {r.kth.sum, static_cast<int>(i), true, s.gamma};
    s.gamma = std::max({s.gamma, r.cu.sum, r.cth.sum});
  }
  return s;
}

double damped_verlet_limit(double omega2, double gamma) {
  if (!(omega2 > 0.0)) return std::numeric_limits<double>::infinity();
  const double g = gamma > 0.0 ? gamma : 0.0;
  return 4.0 / (g + std::sqrt(g * g + 4.0 * omega2));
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

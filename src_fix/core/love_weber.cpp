// Love-Weber average stress of a measurement domain: see love_weber.h.
#include "love_weber.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace soilbag {
namespace core {

namespace {

constexpr double kRadToDeg = 57.29577951308232;

// s += w a (x) b, row-major 3x3.
inline void add_outer(double *s, double w, const double a[3], const double b[3]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) s[3 * i + j] += w * a[i] * b[j];
}

}  // namespace

void StressSums::clear() { std::fill(v, v + kSize, 0.0); }

void StressSums::add(const StressSums &other) {
  for (int k = 0; k < kSize; ++k) v[k] += other.v[k];
}

void add_interaction(StressSums &s, StraddleRule rule, InteractionType type, const Membership &in,
                     const double xa[3], const double xb[3], const double xc[3], const double f[3]) {
  const bool wall = type == InteractionType::kWallContact;
  // For the particle rule a wall is no particle: only A's half-branch can count.
  const bool b_particle_in = in.b && !wall;
  double d[3] = {xa[0] - xb[0], xa[1] - xb[1], xa[2] - xb[2]};
  double weight = 0.0;  // how often the interaction counts (fabric weight); 0 = not at all
  switch (rule) {
    case StraddleRule::kContactPoint:
      if (in.c) { add_outer(s.v + StressSums::kS, 1.0, d, f); weight = 1.0; }
      break;
    case StraddleRule::kBothCentres:
      if (in.a && in.b) { add_outer(s.v + StressSums::kS, 1.0, d, f); weight = 1.0; }
      break;
    case StraddleRule::kParticle:
    case StraddleRule::kParticleHalves:
      if (in.a) {
        const double ha[3] = {xa[0] - xc[0], xa[1] - xc[1], xa[2] - xc[2]};
        add_outer(s.v + StressSums::kS, 1.0, ha, f);
        weight += 1.0;
      }
      if (b_particle_in) {
        const double hb[3] = {xc[0] - xb[0], xc[1] - xb[1], xc[2] - xb[2]};
        add_outer(s.v + StressSums::kS, 1.0, hb, f);
        weight += 1.0;
      }
      break;
  }
  if (type == InteractionType::kBond) {
    if (weight > 0.0) s.v[StressSums::kBonds] += 1.0;
    return;
  }
  s.v[StressSums::kContactEnds] += (in.a ? 1.0 : 0.0) + (b_particle_in ? 1.0 : 0.0);
  if (weight == 0.0) return;
  s.v[StressSums::kContacts] += 1.0;
  const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  if (len > 0.0) {
    const double n[3] = {d[0] / len, d[1] / len, d[2] / len};
    double *fab = s.v + StressSums::kFabric;
    fab[0] += weight * n[0] * n[0];
    fab[1] += weight * n[1] * n[1];
    fab[2] += weight * n[2] * n[2];
    fab[3] += weight * n[0] * n[1];
    fab[4] += weight * n[0] * n[2];
    fab[5] += weight * n[1] * n[2];
    s.v[StressSums::kFabricWeight] += weight;
  }
}

void add_particle(StressSums &s, double volume, double volume_inside, bool centre_inside) {
  s.v[StressSums::kSolidVolume] += volume_inside;
  if (!centre_inside) return;
  s.v[StressSums::kParticles] += 1.0;
  s.v[StressSums::kParticleVolume] += volume;
}

Sample normalise(const StressSums &s, double volume, StraddleRule rule) {
  Sample out;
  const double *v = s.v;
  double scale = 1.0 / volume;
  if (rule == StraddleRule::kParticle) {
    const double vp = v[StressSums::kParticleVolume];
    scale = vp > 0.0 ? (v[StressSums::kSolidVolume] / volume) / vp : 0.0;
  }
  for (int k = 0; k < 9; ++k) out.sigma[k] = scale * v[StressSums::kS + k];
  const double w = v[StressSums::kFabricWeight];
  for (int k = 0; k < 6; ++k) out.fabric[k] = w > 0.0 ? v[StressSums::kFabric + k] / w : 0.0;
  out.contacts = v[StressSums::kContacts];
  out.bonds = v[StressSums::kBonds];
  out.particles = v[StressSums::kParticles];
  out.coordination = out.particles > 0.0 ? v[StressSums::kContactEnds] / out.particles : 0.0;
  out.solid_fraction = v[StressSums::kSolidVolume] / volume;
  out.volume = volume;
  return out;
}

void Window::add(const Sample &s) {
  for (int k = 0; k < 9; ++k) sum_.sigma[k] += s.sigma[k];
  for (int k = 0; k < 6; ++k) sum_.fabric[k] += s.fabric[k];
  sum_.contacts += s.contacts;
  sum_.bonds += s.bonds;
  sum_.particles += s.particles;
  sum_.coordination += s.coordination;
  sum_.solid_fraction += s.solid_fraction;
  sum_.volume += s.volume;
  ++count_;
}

Sample Window::mean() const {
  Sample m;
  if (count_ == 0) return m;
  const double inv = 1.0 / count_;
  for (int k = 0; k < 9; ++k) m.sigma[k] = sum_.sigma[k] * inv;
  for (int k = 0; k < 6; ++k) m.fabric[k] = sum_.fabric[k] * inv;
  m.contacts = sum_.contacts * inv;
  m.bonds = sum_.bonds * inv;
  m.particles = sum_.particles * inv;
  m.coordination = sum_.coordination * inv;
  m.solid_fraction = sum_.solid_fraction * inv;
  m.volume = sum_.volume * inv;
  return m;
}

void Window::clear() {
  sum_ = Sample();
  count_ = 0;
}

void eigen_symmetric2(double xx, double yy, double xy, double &s1, double &s2, double &angle) {
  const double c = 0.5 * (xx + yy);
  const double r = std::hypot(0.5 * (xx - yy), xy);
  s1 = c + r;
  s2 = c - r;
  angle = 0.5 * std::atan2(2.0 * xy, xx - yy);
  if (angle <= -0.5 * M_PI) angle += M_PI;  // keep (-pi/2, pi/2]
}

void eigen_symmetric3(const double a6[6], double values[3], double vectors[3][3]) {
  double a[3][3] = {{a6[0], a6[3], a6[4]}, {a6[3], a6[1], a6[5]}, {a6[4], a6[5], a6[2]}};
  double v[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};  // columns: eigenvectors
  const double scale = std::fabs(a6[0]) + std::fabs(a6[1]) + std::fabs(a6[2]) + std::fabs(a6[3]) +
                       std::fabs(a6[4]) + std::fabs(a6[5]);
  for (int sweep = 0; sweep < 50 && scale > 0.0; ++sweep) {
    const double off = std::fabs(a[0][1]) + std::fabs(a[0][2]) + std::fabs(a[1][2]);
    if (off <= 1e-17 * scale) break;
    for (int p = 0; p < 2; ++p) {
      for (int q = p + 1; q < 3; ++q) {
        if (a[p][q] == 0.0) continue;
        // Rotation that zeroes a[p][q] (Numerical Recipes' stable form).
        const double theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
        const double t = (theta >= 0.0 ? 1.0 : -1.0) / (std::fabs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
        for (int k = 0; k < 3; ++k) {  // A <- A J
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {  // A <- J^T A
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) {  // V <- V J
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
    }
  }
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3, [&](int i, int j) { return a[i][i] > a[j][j]; });
  for (int r = 0; r < 3; ++r) {
    const int k = order[r];
    values[r] = a[k][k];
    int big = 0;
    for (int i = 1; i < 3; ++i)
      if (std::fabs(v[i][k]) > std::fabs(v[big][k])) big = i;
    const double sign = v[big][k] < 0.0 ? -1.0 : 1.0;
    for (int i = 0; i < 3; ++i) vectors[r][i] = sign * v[i][k];
  }
}

const std::vector<Column> &columns(int dimension) {
  static const std::vector<Column> two_d = {
      {"sxx", "Pa", "normal stress xx"},
      {"syy", "Pa", "normal stress yy"},
      {"sxy", "Pa", "shear stress, symmetric part (sigma_xy + sigma_yx)/2"},
      {"wxy", "Pa", "skew part (sigma_xy - sigma_yx)/2 (zero at equilibrium without couples)"},
      {"s1", "Pa", "major principal stress"},
      {"s3", "Pa", "minor principal stress"},
      {"theta", "deg", "angle of the s1 axis from the x axis, counter-clockwise, in (-90, 90]"},
      {"p", "Pa", "mean stress (s1 + s3)/2"},
      {"q", "Pa", "deviator (s1 - s3)/2"},
      {"contacts", "-", "contacts (particle-particle and wall) counted by the rule"},
      {"bonds", "-", "bonds counted by the rule"},
      {"particles", "-", "particles of the group whose centre is inside"},
      {"Z", "-", "coordination number: contact ends at those particles per particle"},
      {"solid", "-", "solid fraction: particle area inside / V (1 - porosity)"},
      {"fxx", "-", "fabric tensor of contact normals, xx"},
      {"fyy", "-", "fabric tensor, yy"},
      {"fxy", "-", "fabric tensor, xy"},
      {"fa", "-", "fabric anisotropy 2 (f1 - f3) (Rothenburg-Bathurst a)"},
      {"ftheta", "deg", "angle of the major fabric axis from the x axis, in (-90, 90]"},
      {"V", "m^3", "volume used: area x 1 m"},
  };
  static const std::vector<Column> three_d = {
      {"sxx", "Pa", "normal stress xx"},
      {"syy", "Pa", "normal stress yy"},
      {"szz", "Pa", "normal stress zz"},
      {"sxy", "Pa", "shear stress xy, symmetric part"},
      {"sxz", "Pa", "shear stress xz, symmetric part"},
      {"syz", "Pa", "shear stress yz, symmetric part"},
      {"wxy", "Pa", "skew part (sigma_xy - sigma_yx)/2"},
      {"wxz", "Pa", "skew part (sigma_xz - sigma_zx)/2"},
      {"wyz", "Pa", "skew part (sigma_yz - sigma_zy)/2"},
      {"s1", "Pa", "major principal stress"},
      {"s2", "Pa", "intermediate principal stress"},
      {"s3", "Pa", "minor principal stress"},
      {"n1x", "-", "s1 axis, x component (unit vector, largest component positive)"},
      {"n1y", "-", "s1 axis, y component"},
      {"n1z", "-", "s1 axis, z component"},
      {"n3x", "-", "s3 axis, x component"},
      {"n3y", "-", "s3 axis, y component"},
      {"n3z", "-", "s3 axis, z component"},
      {"p", "Pa", "mean stress (s1 + s2 + s3)/3"},
      {"q", "Pa", "deviator sqrt(3 J2)"},
      {"contacts", "-", "contacts (particle-particle and wall) counted by the rule"},
      {"bonds", "-", "bonds counted by the rule"},
      {"particles", "-", "particles of the group whose centre is inside"},
      {"Z", "-", "coordination number"},
      {"solid", "-", "solid fraction (1 - porosity)"},
      {"fxx", "-", "fabric tensor of contact normals, xx"},
      {"fyy", "-", "fabric tensor, yy"},
      {"fzz", "-", "fabric tensor, zz"},
      {"fxy", "-", "fabric tensor, xy"},
      {"fxz", "-", "fabric tensor, xz"},
      {"fyz", "-", "fabric tensor, yz"},
      {"V", "m^3", "volume used"},
  };
  return dimension == 2 ? two_d : three_d;
}

void derive(const Sample &s, int dimension, double *out) {
  const double *g = s.sigma;  // row-major: g[3i+j] = sigma_ij
  int k = 0;
  if (dimension == 2) {
    const double sxy = 0.5 * (g[1] + g[3]);
    double s1, s3, angle;
    eigen_symmetric2(g[0], g[4], sxy, s1, s3, angle);
    double f1, f3, fangle;
    eigen_symmetric2(s.fabric[0], s.fabric[1], s.fabric[3], f1, f3, fangle);
    const double values[] = {g[0], g[4], sxy, 0.5 * (g[1] - g[3]), s1, s3, angle * kRadToDeg,
                             0.5 * (s1 + s3), 0.5 * (s1 - s3), s.contacts, s.bonds, s.particles,
                             s.coordination, s.solid_fraction, s.fabric[0], s.fabric[1], s.fabric[3],
                             2.0 * (f1 - f3), fangle * kRadToDeg, s.volume};
    for (double x : values) out[k++] = x;
    return;
  }
  const double sym[6] = {g[0], g[4], g[8], 0.5 * (g[1] + g[3]), 0.5 * (g[2] + g[6]), 0.5 * (g[5] + g[7])};
  double ev[3], vec[3][3];
  eigen_symmetric3(sym, ev, vec);
  const double j2 = ((ev[0] - ev[1]) * (ev[0] - ev[1]) + (ev[1] - ev[2]) * (ev[1] - ev[2]) +
                     (ev[2] - ev[0]) * (ev[2] - ev[0])) / 6.0;
  const double values[] = {sym[0], sym[1], sym[2], sym[3], sym[4], sym[5],
                           0.5 * (g[1] - g[3]), 0.5 * (g[2] - g[6]), 0.5 * (g[5] - g[7]),
                           ev[0], ev[1], ev[2], vec[0][0], vec[0][1], vec[0][2], vec[2][0], vec[2][1], vec[2][2],
                           (ev[0] + ev[1] + ev[2]) / 3.0, std::sqrt(3.0 * j2),
                           s.contacts, s.bonds, s.particles, s.coordination, s.solid_fraction,
                           s.fabric[0], s.fabric[1], s.fabric[2], s.fabric[3], s.fabric[4], s.fabric[5],
                           s.volume};
  for (double x : values) out[k++] = x;
}

}  // namespace core
}  // namespace soilbag

#include "chain_shape.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <unordered_set>

namespace soilbag {
namespace core {

ChainShape chain_shape(const double *p, int n, int stride, bool closed) {
  ChainShape s;
  if (n <= 0) return s;
  s.xmin = s.xmax = p[0];
  s.ymin = s.ymax = p[1];
  double twice_area = 0.0, sx = 0.0, sy = 0.0;
  for (int k = 0; k < n; ++k) {
    const double *a = p + k * stride;
    const double *b = p + ((k + 1) % n) * stride;
    s.xmin = std::min(s.xmin, a[0]);
    s.xmax = std::max(s.xmax, a[0]);
    s.ymin = std::min(s.ymin, a[1]);
    s.ymax = std::max(s.ymax, a[1]);
    sx += a[0];
    sy += a[1];
    if (k + 1 < n || closed) s.length += std::hypot(b[0] - a[0], b[1] - a[1]);
    twice_area += a[0] * b[1] - b[0] * a[1];
  }
  s.area = 0.5 * std::fabs(twice_area);
  s.xc = sx / n;
  s.yc = sy / n;
  return s;
}

bool inside_polygon(const double *p, int n, int stride, double x, double y) {
  bool inside = false;
  for (int k = 0, prev = n - 1; k < n; prev = k++) {
    const double *a = p + k * stride, *b = p + prev * stride;
    if ((a[1] > y) != (b[1] > y) && x < a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1])) inside = !inside;
  }
  return inside;
}

namespace {

// Calls take(word, line number) for every whitespace-separated word of `text`
// ('#' starts a comment to the end of the line) until it returns false.
template <class Take>
bool for_each_word(const std::string &text, Take take) {
  std::istringstream lines(text);
  std::string line;
  int number = 0;
  while (std::getline(lines, line)) {
    ++number;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    std::istringstream words(line);
    std::string w;
    while (words >> w)
      if (!take(w, number)) return false;
  }
  return true;
}

}  // namespace

bool parse_id_list(const std::string &text, std::vector<long> &ids, std::string &error) {
  return for_each_word(text, [&](const std::string &w, int number) {
    char *end = nullptr;
    errno = 0;
    const long v = std::strtol(w.c_str(), &end, 10);
    if (end == w.c_str() || *end != '\0' || errno != 0 || v < 1) {
      error = "line " + std::to_string(number) + ": '" + w + "' is not a positive integer atom ID";
      return false;
    }
    ids.push_back(v);
    return true;
  });
}

bool parse_length_list(const std::string &text, std::vector<double> &lengths, std::string &error) {
  return for_each_word(text, [&](const std::string &w, int number) {
    char *end = nullptr;
    errno = 0;
    const double v = std::strtod(w.c_str(), &end);
    if (end == w.c_str() || *end != '\0' || errno != 0 || !std::isfinite(v) || !(v > 0.0)) {
      error = "line " + std::to_string(number) + ": '" + w + "' is not a finite length > 0";
      return false;
    }
    lengths.push_back(v);
    return true;
  });
}

std::string chain_problem(const std::vector<long> &ids, bool closed) {
  const size_t need = closed ? 3 : 2;
  if (ids.size() < need)
    return std::string(closed ? "a closed" : "an open") + " chain needs at least " + std::to_string(need) +
           " atoms, got " + std::to_string(ids.size());
  std::unordered_set<long> seen;
  for (long id : ids)
    if (!seen.insert(id).second) return "atom ID " + std::to_string(id) + " appears twice";
  return "";
}

}  // namespace core
}  // namespace soilbag

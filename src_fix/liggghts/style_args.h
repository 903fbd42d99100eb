// Shared argument parsing and error messages of the package's LIGGGHTS styles.
//
// Every message names the style, the ID, the keyword and the value:
//   "Fix wall/servo top: gain alpha must be in (0,1], got 1.5"
// StyleArgs::fail() is for checks every rank reaches (argument parsing, init);
// for a condition local to one rank use error->one() with message() text.
#ifndef SOILBAG_STYLE_ARGS_H
#define SOILBAG_STYLE_ARGS_H

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <string>

#include "error.h"
#include "lammps.h"

namespace soilbag {

/// Strict number parsing: the whole token must be a number.
inline bool parse_double(const char *s, double &out) {
  char *end = nullptr;
  errno = 0;
  out = std::strtod(s, &end);
  return end != s && *end == '\0' && errno == 0;
}

inline bool parse_long(const char *s, long &out) {
  char *end = nullptr;
  errno = 0;
  out = std::strtol(s, &end, 10);
  return end != s && *end == '\0' && errno == 0;
}

/// Builds and raises the package's error messages for one style instance.
class StyleArgs {
 public:
  /// kind: "Fix" or "Compute"; style and id as in the input command.
  StyleArgs(LAMMPS_NS::LAMMPS *lmp, const char *kind, const char *style, const char *id)
      : lmp_(lmp), prefix_(std::string(kind) + " " + style + " " + id + ": ") {}

  std::string message(const std::string &what) const { return prefix_ + what; }

  /// Collective error (every rank must reach it): prints on rank 0 and exits.
  [[noreturn]] void fail(const std::string &what) const {
    const std::string text = message(what);
    lmp_->error->all(FLERR, text.c_str());
    std::abort();  // not reached
  }

  /// Error on one rank (aborts all ranks; no collective needed).
  [[noreturn]] void fail_one(const std::string &what) const {
    const std::string text = message(what);
    lmp_->error->one(FLERR, text.c_str());
    std::abort();  // not reached
  }

  /// A number for `name`; fails with "<name> must be a number, got '<s>'".
  double number(const char *s, const std::string &name) const {
    double v = 0.0;
    if (!parse_double(s, v)) fail(name + " must be a number, got '" + s + "'");
    return v;
  }

  /// An integer for `name`.
  long integer(const char *s, const std::string &name) const {
    long v = 0;
    if (!parse_long(s, v)) fail(name + " must be an integer, got '" + s + "'");
    return v;
  }

  /// Checks that keyword `key` at arg[iarg] has `n` values; fails naming what it needs.
  void need(int iarg, int narg, int n, const char *key, const std::string &values) const {
    if (iarg + n >= narg) fail(std::string("keyword '") + key + "' needs " + values);
  }

 private:
  LAMMPS_NS::LAMMPS *lmp_;
  std::string prefix_;
};

}  // namespace soilbag

#endif

// Shared argument parsing and error messages of the package's styles (both engines).
//
// Every message names the style, the ID, the keyword and the value:
//   "Fix wall/servo top: gain alpha must be in (0,1], got 1.5"
// StyleArgs::fail() is for checks every rank reaches (argument parsing, init);
// for a condition local to one rank use StyleArgs::fail_one().
//
// Numbers are strict: the whole token must be a number, and a finite one
// ("inf", "nan", "1e999" are refused: they would pass every range check written
// as a comparison and poison the run).  Integers are range-checked against the
// type they end up in, so a value that would wrap (2^32 + 1 as an int) is an
// error, never a different number.
#ifndef SOILBAG_STYLE_ARGS_H
#define SOILBAG_STYLE_ARGS_H

#include <mpi.h>

#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>

#include "lammps.h"
#include "soilbag_engine.h"
#include "update.h"

namespace soilbag {

enum class Parsed { kOk, kNotNumber, kNotFinite, kOutOfRange };

/// The whole token as a double: kNotNumber for text, kNotFinite for inf, nan and
/// values beyond the double range.
inline Parsed parse_number(const char *s, double &out) {
  char *end = nullptr;
  errno = 0;
  out = std::strtod(s, &end);
  if (end == s || *end != '\0') return Parsed::kNotNumber;
  if (errno == ERANGE && std::fabs(out) > 1.0) return Parsed::kNotFinite;  // overflow (underflow gives ~0: fine)
  return std::isfinite(out) ? Parsed::kOk : Parsed::kNotFinite;
}

/// Strict number parsing: the whole token must be a finite number.
inline bool parse_double(const char *s, double &out) { return parse_number(s, out) == Parsed::kOk; }

/// The whole token as a base-10 integer; kOutOfRange beyond the range of long.
inline Parsed parse_integer(const char *s, long &out) {
  char *end = nullptr;
  errno = 0;
  out = std::strtol(s, &end, 10);
  if (end == s || *end != '\0') return Parsed::kNotNumber;
  return errno == ERANGE ? Parsed::kOutOfRange : Parsed::kOk;
}

inline bool parse_long(const char *s, long &out) { return parse_integer(s, out) == Parsed::kOk; }

/// Largest value of an int argument (counts, steps, intervals stored as int).
constexpr long kMaxInt = INT_MAX;

/// A number as the messages print it (%g).
inline std::string number_text(double v) {
  if (std::isnan(v)) return "nan";  // not "-nan": the sign of a NaN means nothing
  std::ostringstream s;
  s << v;
  return s.str();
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
    error_all(lmp_, FLERR, message(what));
  }

  /// Error on one rank (aborts all ranks; no collective needed).  LIGGGHTS'
  /// Error::one() writes to `screen` only (not to the log), where a rank has one,
  /// and does not flush before MPI_Abort, so the message could be lost: write
  /// it here, flushed, to the screen (stderr on a rank without one) and the log,
  /// then let the engine abort without printing it again (error_one_quiet()).
  [[noreturn]] void fail_one(const std::string &what) const {
    const std::string text = message(what);
    int me = 0;
    MPI_Comm_rank(lmp_->world, &me);
    FILE *out = lmp_->screen ? lmp_->screen : stderr;
    std::fprintf(out, "ERROR on proc %d: %s\n", me, text.c_str());
    std::fflush(out);
    if (lmp_->logfile) {
      std::fprintf(lmp_->logfile, "ERROR on proc %d: %s\n", me, text.c_str());
      std::fflush(lmp_->logfile);
    }
    error_one_quiet(lmp_, FLERR, text);  // printed above
  }

  /// A finite number for `name`; fails with "<name> must be a number, got '<s>'"
  /// or "<name> must be a finite number, got 'inf'".
  double number(const char *s, const std::string &name) const {
    double v = 0.0;
    const Parsed p = parse_number(s, v);
    if (p == Parsed::kNotNumber) fail(name + " must be a number, got '" + s + "'");
    if (p != Parsed::kOk) fail(name + " must be a finite number, got '" + s + "'");
    return v;
  }

  /// An integer for `name` in [lo, hi] (the range of the variable it is stored
  /// in, at least): "<name> must be an integer, got '1.5'", "<name> must be >= 1,
  /// got 0", "<name> must be <= 2147483647, got 4294967297".
  long integer(const char *s, const std::string &name, long lo = LONG_MIN, long hi = LONG_MAX) const {
    long v = 0;
    const Parsed p = parse_integer(s, v);
    if (p == Parsed::kNotNumber) fail(name + " must be an integer, got '" + s + "'");
    if (p == Parsed::kOutOfRange) fail(name + " must be " + (s[0] == '-' ? ">= " + std::to_string(lo) : "<= " + std::to_string(hi)) + ", got " + s);
    if (v < lo) fail(name + " must be >= " + std::to_string(lo) + ", got " + s);
    if (v > hi) fail(name + " must be <= " + std::to_string(hi) + ", got " + s);
    return v;
  }

  /// Checks that keyword `key` at arg[iarg] has `n` values; fails naming what it needs.
  void need(int iarg, int narg, int n, const char *key, const std::string &values) const {
    if (iarg + n >= narg) fail(std::string("keyword '") + key + "' needs " + values);
  }

  /// A value of variable `name` (for `what`) evaluated now: fails (collectively:
  /// equal-style variables give the same value on every rank) unless it is finite.
  double finite_variable(double v, const std::string &name, const std::string &what) const {
    if (!std::isfinite(v))
      fail("variable '" + name + "' for " + what + " gives " + number_text(v) + " at step " + step_text() +
           " (must be a finite number)");
    return v;
  }

  std::string step_text() const { return std::to_string(static_cast<long long>(lmp_->update->ntimestep)); }

 private:
  LAMMPS_NS::LAMMPS *lmp_;
  std::string prefix_;
};

}  // namespace soilbag

#endif

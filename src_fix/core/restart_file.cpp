#include "restart_file.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <set>
#include <string>

namespace soilbag {
namespace core {

namespace {

constexpr char kLammpsMagic[] = "LammpS RestartT";  // 15 characters and its NUL
constexpr std::size_t kMagicBytes = sizeof kLammpsMagic;
constexpr int kMaxGroups = 32;                        // MAX_GROUP of both engines
constexpr int kMaxName = 4096;                        // longest ID, style or version string accepted
constexpr int kMaxFixes = 100000;
constexpr std::size_t kMaxStyleData = std::size_t(64) << 20;  // longest force-field style data searched

struct Failure {
  std::size_t offset;
  std::string text;
  int stage = -1;  // how far the walk got (Walk::stage), when known
};

std::string num(long long v) { return std::to_string(v); }

std::uint32_t bswap32(std::uint32_t v) {
  return (v >> 24) | ((v >> 8) & 0xff00u) | ((v << 8) & 0xff0000u) | (v << 24);
}

// " (byte-swapped it reads 5: a file written on a machine of the other byte order?)"
std::string swap_hint(std::int32_t v, long long lo, long long hi) {
  const auto s = static_cast<std::int32_t>(bswap32(static_cast<std::uint32_t>(v)));
  if (v >= lo && v <= hi) return "";
  if (s >= lo && s <= hi)
    return " (byte-swapped it reads " + num(s) + ": a file written on a machine of the other byte order?)";
  return "";
}

class Reader {
 public:
  Reader(const unsigned char *d, std::size_t n, std::size_t start) : at(start), d_(d), n_(n) {}
  std::size_t at;

  std::size_t size() const { return n_; }
  std::size_t left() const { return n_ - at; }

  void need(std::size_t bytes, const std::string &what) const {
    if (left() < bytes)
      throw Failure{at, "expected " + what + " (" + num(static_cast<long long>(bytes)) + " bytes), but the file ends at byte " +
                            num(static_cast<long long>(n_)) + ": it is truncated"};
  }
  std::int32_t i32(const std::string &what) {
    need(4, what);
    std::int32_t v;
    std::memcpy(&v, d_ + at, 4);
    at += 4;
    return v;
  }
  std::int32_t peek32() const {
    std::int32_t v = 0;
    if (left() >= 4) std::memcpy(&v, d_ + at, 4);
    return v;
  }
  long long i64(const std::string &what) {
    need(8, what);
    std::int64_t v;
    std::memcpy(&v, d_ + at, 8);
    at += 8;
    return v;
  }
  double f64(const std::string &what) {
    need(8, what);
    double v;
    std::memcpy(&v, d_ + at, 8);
    at += 8;
    return v;
  }
  double f64_at(std::size_t off) const {
    double v;
    std::memcpy(&v, d_ + off, 8);
    return v;
  }
  // An int in [lo, hi]
  std::int32_t ranged(const std::string &what, long long lo, long long hi) {
    const std::size_t start = at;
    const std::int32_t v = i32(what);
    if (v < lo || v > hi)
      throw Failure{start, "expected " + what + " (" + num(lo) + " to " + num(hi) + "), found " + num(v) +
                               swap_hint(v, lo, hi)};
    return v;
  }
  // length-prefixed, NUL-terminated string of printable characters
  std::string str(const std::string &what, bool allow_empty = false) {
    const std::size_t start = at;
    const std::int32_t n = i32("the length of " + what);
    if (n < (allow_empty ? 0 : 1) || n > kMaxName)
      throw Failure{start, "expected the length of " + what + " (" + num(allow_empty ? 0 : 1) + " to " + num(kMaxName) +
                               " bytes with its NUL), found " + num(n) + swap_hint(n, 1, kMaxName)};
    if (n == 0) return "";
    need(static_cast<std::size_t>(n), what);
    const char *s = reinterpret_cast<const char *>(d_ + at);
    for (std::int32_t k = 0; k < n - 1; ++k) {
      const unsigned char c = static_cast<unsigned char>(s[k]);
      if (c < 0x20 || c == 0x7f)
        throw Failure{at + static_cast<std::size_t>(k), "expected " + what + ": printable characters, found byte " +
                                                            num(c) + " (damaged)"};
    }
    if (s[n - 1] != '\0')
      throw Failure{at + static_cast<std::size_t>(n - 1), "expected the NUL that ends " + what + ", found byte " +
                                                              num(static_cast<unsigned char>(s[n - 1])) + " (damaged)"};
    std::string v(s, static_cast<std::size_t>(n - 1));
    at += static_cast<std::size_t>(n);
    return v;
  }
  bool starts_with(const char *bytes, std::size_t n) const { return left() >= n && std::memcmp(d_ + at, bytes, n) == 0; }

 private:
  const unsigned char *d_;
  std::size_t n_;
};

// What each header flag holds.
enum class Kind { kNone, kString, kInt, kBigint, kDouble, kIntVec, kDoubleVec, kAtomStyle, kSize };

struct Walk {
  RestartEngine engine;
  RestartIntSizes sizes;
  RestartFileSummary s;
  std::set<int> styles_seen;
  int ntypes = -1;
  // milestones passed after the force-field styles: their end 1, each fix record +1, the
  // fix records' end 1000000, each atom chunk +1 (ranks the trial ends of a style's data)
  int stage = 0;
};

// --- header ---------------------------------------------------------------------

// LIGGGHTS 3.8 (read_restart.cpp's enum): VERSION SMALLINT TAGINT BIGINT UNITS NTIMESTEP
// DIMENSION NPROCS PROCGRID_0..2 NEWTON_PAIR NEWTON_BOND X/Y/ZPERIODIC BOUNDARY_00..21
// ATOM_STYLE NATOMS NTYPES NBONDS NBONDTYPES BOND_PER_ATOM (angles, dihedrals,
// impropers likewise) BOXLO_0..BOXHI_2 SPECIAL_LJ_1..SPECIAL_COUL_3 XY XZ YZ
Kind liggghts_kind(int f) {
  if (f == 0 || f == 4) return Kind::kString;
  if (f >= 1 && f <= 3) return Kind::kSize;
  if (f == 5) return Kind::kBigint;
  if (f >= 6 && f <= 21) return Kind::kInt;
  if (f == 22) return Kind::kAtomStyle;
  if (f == 23 || f == 25 || f == 28 || f == 31 || f == 34) return Kind::kBigint;
  if (f == 24 || f == 26 || f == 27 || f == 29 || f == 30 || f == 32 || f == 33 || f == 35 || f == 36) return Kind::kInt;
  if (f >= 37 && f <= 51) return Kind::kDouble;
  return Kind::kNone;
}

// LAMMPS 29 Sep 2021 (lmprestart.h): VERSION SMALLINT TAGINT BIGINT UNITS NTIMESTEP DIMENSION
// NPROCS PROCGRID NEWTON_PAIR NEWTON_BOND X/Y/ZPERIODIC BOUNDARY ATOM_STYLE NATOMS NTYPES
// NBONDS ... IMPROPER_PER_ATOM TRICLINIC BOXLO BOXHI XY XZ YZ SPECIAL_LJ SPECIAL_COUL
// (38-47: MASS PAIR BOND ANGLE DIHEDRAL IMPROPER MULTIPROC MPIIO PROCSPERFILE PERPROC, not
// header flags) IMAGEINT BOUNDMIN TIMESTEP ATOM_ID ATOM_MAP_STYLE ATOM_MAP_USER
// ATOM_SORTFREQ ATOM_SORTBIN COMM_MODE COMM_CUTOFF COMM_VEL (59 NO_PAIR) EXTRA_*_PER_ATOM
// ATOM_MAXSPECIAL NELLIPSOIDS NLINES NTRIS NBODIES
Kind lammps_kind(int f) {
  if (f == 0 || f == 4) return Kind::kString;
  if (f >= 1 && f <= 3) return Kind::kSize;
  if (f == 48) return Kind::kSize;
  if (f == 5 || f == 16 || f == 18 || f == 21 || f == 24 || f == 27) return Kind::kBigint;
  if (f == 8 || f == 14) return Kind::kIntVec;
  if (f == 15) return Kind::kAtomStyle;
  if ((f >= 6 && f <= 13) || f == 17 || f == 19 || f == 20 || f == 22 || f == 23 || f == 25 || f == 26 || f == 28 ||
      f == 29 || f == 30)
    return Kind::kInt;
  if (f == 31 || f == 32 || f == 36 || f == 37 || f == 49) return Kind::kDoubleVec;
  if (f >= 33 && f <= 35) return Kind::kDouble;
  if (f == 50 || f == 55 || f == 57) return Kind::kDouble;
  if ((f >= 51 && f <= 54) || f == 56 || f == 58 || (f >= 60 && f <= 65)) return Kind::kInt;
  if (f >= 66 && f <= 69) return Kind::kBigint;
  return Kind::kNone;
}

const char *liggghts_flag_name(int f) {
  static const char *const names[] = {
      "VERSION", "SMALLINT", "TAGINT", "BIGINT", "UNITS", "NTIMESTEP", "DIMENSION", "NPROCS", "PROCGRID_0",
      "PROCGRID_1", "PROCGRID_2", "NEWTON_PAIR", "NEWTON_BOND", "XPERIODIC", "YPERIODIC", "ZPERIODIC",
      "BOUNDARY_00", "BOUNDARY_01", "BOUNDARY_10", "BOUNDARY_11", "BOUNDARY_20", "BOUNDARY_21", "ATOM_STYLE",
      "NATOMS", "NTYPES", "NBONDS", "NBONDTYPES", "BOND_PER_ATOM", "NANGLES", "NANGLETYPES", "ANGLE_PER_ATOM",
      "NDIHEDRALS", "NDIHEDRALTYPES", "DIHEDRAL_PER_ATOM", "NIMPROPERS", "NIMPROPERTYPES", "IMPROPER_PER_ATOM",
      "BOXLO_0", "BOXHI_0", "BOXLO_1", "BOXHI_1", "BOXLO_2", "BOXHI_2", "SPECIAL_LJ_1", "SPECIAL_LJ_2",
      "SPECIAL_LJ_3", "SPECIAL_COUL_1", "SPECIAL_COUL_2", "SPECIAL_COUL_3", "XY", "XZ", "YZ"};
  return f >= 0 && f < static_cast<int>(sizeof names / sizeof *names) ? names[f] : "?";
}

const char *lammps_flag_name(int f) {
  static const char *const names[] = {
      "VERSION", "SMALLINT", "TAGINT", "BIGINT", "UNITS", "NTIMESTEP", "DIMENSION", "NPROCS", "PROCGRID",
      "NEWTON_PAIR", "NEWTON_BOND", "XPERIODIC", "YPERIODIC", "ZPERIODIC", "BOUNDARY", "ATOM_STYLE", "NATOMS",
      "NTYPES", "NBONDS", "NBONDTYPES", "BOND_PER_ATOM", "NANGLES", "NANGLETYPES", "ANGLE_PER_ATOM",
      "NDIHEDRALS", "NDIHEDRALTYPES", "DIHEDRAL_PER_ATOM", "NIMPROPERS", "NIMPROPERTYPES", "IMPROPER_PER_ATOM",
      "TRICLINIC", "BOXLO", "BOXHI", "XY", "XZ", "YZ", "SPECIAL_LJ", "SPECIAL_COUL", "MASS", "PAIR", "BOND",
      "ANGLE", "DIHEDRAL", "IMPROPER", "MULTIPROC", "MPIIO", "PROCSPERFILE", "PERPROC", "IMAGEINT", "BOUNDMIN",
      "TIMESTEP", "ATOM_ID", "ATOM_MAP_STYLE", "ATOM_MAP_USER", "ATOM_SORTFREQ", "ATOM_SORTBIN", "COMM_MODE",
      "COMM_CUTOFF", "COMM_VEL", "NO_PAIR", "EXTRA_BOND_PER_ATOM", "EXTRA_ANGLE_PER_ATOM",
      "EXTRA_DIHEDRAL_PER_ATOM", "EXTRA_IMPROPER_PER_ATOM", "EXTRA_SPECIAL_PER_ATOM", "ATOM_MAXSPECIAL",
      "NELLIPSOIDS", "NLINES", "NTRIS", "NBODIES"};
  return f >= 0 && f < static_cast<int>(sizeof names / sizeof *names) ? names[f] : "?";
}

void header(Reader &r, Walk &w) {
  const bool lmp = w.engine == RestartEngine::kLammps2021;
  const int last = lmp ? 69 : 51;
  bool first = true;
  int box_flags = 0;
  for (;;) {
    const std::size_t at = r.at;
    const std::int32_t f = r.i32(first ? "the header's first flag (0: the version string)" : "a header flag");
    if (f == -1) break;
    const Kind kind = lmp ? lammps_kind(f) : liggghts_kind(f);
    if (first && f != 0)
      throw Failure{at, "expected the header's first flag 0 (the version string), found " + num(f) + swap_hint(f, 0, 0)};
    if (kind == Kind::kNone || f > last)
      throw Failure{at, "expected a header flag (0 to " + num(last) + ", or -1 for the header's end), found " + num(f) +
                            swap_hint(f, -1, last)};
    const std::string name = std::string("header field ") + (lmp ? lammps_flag_name(f) : liggghts_flag_name(f));
    const std::size_t vat = r.at;
    switch (kind) {
      case Kind::kString: {
        const std::string v = r.str("the " + name);
        if (f == 0) {
          const char *want = lmp ? "" : "Version LIGGGHTS";
          if (!lmp && v.rfind(want, 0) != 0)
            throw Failure{vat + 4, "expected the version string of a LIGGGHTS restart file ('Version LIGGGHTS...'), "
                                   "found '" + v.substr(0, 60) + "'"};
          w.s.version = v;
        } else {
          w.s.units = v;
        }
        break;
      }
      case Kind::kSize: {
        const std::int32_t v = r.i32("the " + name);
        const int want = f == 1 ? w.sizes.smallint : f == 2 ? w.sizes.tagint : f == 3 ? w.sizes.bigint : w.sizes.imageint;
        if (v != want)
          throw Failure{vat, "expected the " + name + " of this build's engine, " + num(want) + " bytes, found " +
                                 num(v) + swap_hint(v, want, want) +
                                 " (written by an engine built with other integer sizes)"};
        break;
      }
      case Kind::kInt: {
        const std::int32_t v = r.i32("the " + name);
        const int nprocs_flag = 7, dim_flag = 6, ntypes_flag = lmp ? 17 : 24;
        if (f == nprocs_flag) {
          if (v < 1 || v > (1 << 24))
            throw Failure{vat, "expected the number of processors that wrote the file (1 to 16777216), found " +
                                   num(v) + swap_hint(v, 1, 1 << 24)};
          w.s.nprocs = v;
        } else if (f == dim_flag) {
          if (v != 2 && v != 3) throw Failure{vat, "expected the dimension (2 or 3), found " + num(v) + swap_hint(v, 2, 3)};
        } else if (f == ntypes_flag) {
          if (v < 0 || v > 1000000)
            throw Failure{vat, "expected the number of atom types (0 to 1000000), found " + num(v) + swap_hint(v, 0, 1000000)};
          w.ntypes = v;
        }
        break;
      }
      case Kind::kBigint: {
        const long long v = r.i64("the " + name);
        if (f == 5) w.s.step = v;
        if (v < 0) throw Failure{vat, "expected a count or step >= 0 in the " + name + ", found " + num(v)};
        if (f == (lmp ? 16 : 23)) w.s.natoms = v;
        break;
      }
      case Kind::kDouble: {
        const double v = r.f64("the " + name);
        if (!std::isfinite(v)) throw Failure{vat, "expected a finite " + name + ", found a non-finite value"};
        if (!lmp && f >= 37 && f <= 42) ++box_flags;
        break;
      }
      case Kind::kIntVec:
      case Kind::kDoubleVec: {
        const std::int32_t n = r.ranged("the number of values of the " + name, 1, 16);
        for (int k = 0; k < n; ++k) {
          if (kind == Kind::kIntVec) {
            r.i32("value " + num(k + 1) + " of the " + name);
          } else {
            const std::size_t at_k = r.at;
            const double v = r.f64("value " + num(k + 1) + " of the " + name);
            if (!std::isfinite(v)) throw Failure{at_k, "expected a finite value in the " + name + ", found a non-finite one"};
          }
        }
        if (lmp && (f == 31 || f == 32)) box_flags += 3;
        break;
      }
      case Kind::kAtomStyle: {
        w.s.atom_style = r.str("the atom style");
        int words = 0;
        if (lmp) words = r.ranged("the number of the atom style's arguments", 0, 1000);
        else if (w.s.atom_style == "hybrid") words = r.ranged("the number of hybrid sub-styles", 1, 1000);
        for (int k = 0; k < words; ++k) w.s.atom_style += " " + r.str("argument " + num(k + 1) + " of the atom style");
        break;
      }
      case Kind::kNone:
        break;
    }
    first = false;
  }
  const std::size_t end = r.at;
  auto missing = [&](const char *what) {
    throw Failure{end - 4, std::string("the header ends without ") + what + " (damaged)"};
  };
  if (w.s.version.empty()) missing("the version string");
  if (w.s.atom_style.empty()) missing("the atom style");
  if (w.s.nprocs < 1) missing("the number of processors that wrote the file");
  if (w.s.natoms < 0) missing("the atom count");
  if (w.ntypes < 0) missing("the number of atom types");
  if (box_flags < 6) missing("the box");
}

// --- groups, type arrays ------------------------------------------------------------

void groups(Reader &r) {
  const int n = r.ranged("the number of groups", 1, kMaxGroups);
  int found = 0;
  for (int slot = 0; slot < kMaxGroups && found < n; ++slot) {
    const std::string name = r.str("the name of group slot " + num(slot + 1), true);
    if (!name.empty()) ++found;
  }
  if (found < n)
    throw Failure{r.at, "expected " + num(n) + " group names in " + num(kMaxGroups) + " slots, found " + num(found)};
}

void type_arrays(Reader &r, Walk &w) {
  const bool lmp = w.engine == RestartEngine::kLammps2021;
  const int mass = lmp ? 38 : 0;
  for (;;) {
    const std::size_t at = r.at;
    const std::int32_t f = r.i32("a type-array flag");
    if (f == -1) return;
    if (f != mass)
      throw Failure{at, "expected a type-array flag (" + num(mass) + ": masses, or -1 for the end), found " + num(f) +
                            swap_hint(f, -1, mass)};
    int n = w.ntypes;
    if (lmp) {
      const std::size_t nat = r.at;
      n = r.i32("the number of per-type masses");
      if (n != w.ntypes)
        throw Failure{nat, "expected one mass per atom type (" + num(w.ntypes) + "), found " + num(n)};
    }
    r.need(8 * static_cast<std::size_t>(n), num(n) + " per-type masses");
    r.at += 8 * static_cast<std::size_t>(n);
  }
}

// --- force fields, fixes, atoms (the rest of the file, from a force-field flag) ----

void fixes(Reader &r, Walk &w) {
  const int n = r.ranged("the number of global fix records", 0, kMaxFixes);
  for (int k = 0; k < n; ++k) {
    const std::string id = r.str("the ID of global fix record " + num(k + 1));
    const std::string style = r.str("the style of fix record '" + id + "'");
    const std::size_t at = r.at;
    const std::int32_t len = r.i32("the length of fix record '" + id + "' (" + style + ")");
    if (len < 0)
      throw Failure{at, "expected the length of fix record '" + id + "' (" + style + "), >= 0 bytes, found " + num(len)};
    if (r.left() < static_cast<std::size_t>(len))
      throw Failure{at, "fix record '" + id + "' (" + style + ") declares " + num(len) + " bytes, but only " +
                            num(static_cast<long long>(r.left())) + " remain: the file is truncated or the length damaged"};
    r.at += static_cast<std::size_t>(len);
    w.s.fixes.push_back(id + " (" + style + ", " + num(len) + " bytes)");
    ++w.stage;
  }
  const int m = r.ranged("the number of per-atom fix records", 0, kMaxFixes);
  for (int k = 0; k < m; ++k) {
    const std::string id = r.str("the ID of per-atom fix record " + num(k + 1));
    const std::string style = r.str("the style of per-atom fix record '" + id + "'");
    r.ranged("the largest per-atom size of fix '" + id + "' (" + style + ")", 0, 100000000);
    w.s.peratom_fixes.push_back(id + " (" + style + ")");
    ++w.stage;
  }
  w.stage = 1000000;
}

void atoms(Reader &r, Walk &w) {
  const bool lmp = w.engine == RestartEngine::kLammps2021;
  if (lmp) {  // file layout flags: MULTIPROC, MPIIO
    for (;;) {
      const std::size_t at = r.at;
      const std::int32_t f = r.i32("a file-layout flag");
      if (f == -1) break;
      if (f != 44 && f != 45)
        throw Failure{at, "expected a file-layout flag (44 MULTIPROC, 45 MPIIO, or -1 for the end), found " + num(f) +
                              swap_hint(f, 44, 45)};
      const std::size_t vat = r.at;
      const std::int32_t v = r.i32(f == 44 ? "the MULTIPROC value" : "the MPIIO value");
      if (v != 0)
        throw Failure{vat, std::string("this file's atoms are written ") +
                               (f == 44 ? "in separate per-processor files (write_restart with '%')"
                                        : "by MPI-IO (write_restart ... fileper/nfile or .mpiio)") +
                               ": check_restart reads single restart files only"};
    }
  }
  w.s.atoms_at = r.at;
  for (int p = 0; p < w.s.nprocs; ++p) {
    const std::string chunk = "the atom chunk of processor " + num(p) + " of " + num(w.s.nprocs);
    if (lmp) {
      std::size_t at = r.at;
      std::int32_t f = r.i32("the PERPROC flag (47) of " + chunk);
      if (f == 46) {  // PROCSPERFILE, before a cluster's chunks
        r.ranged("the PROCSPERFILE value", 1, w.s.nprocs);
        at = r.at;
        f = r.i32("the PERPROC flag (47) of " + chunk);
      }
      if (f != 47) throw Failure{at, "expected the PERPROC flag (47) of " + chunk + ", found " + num(f) + swap_hint(f, 47, 47)};
    }
    const std::size_t at = r.at;
    const std::int32_t n = r.i32("the length of " + chunk);
    if (n < 0) throw Failure{at, "expected the length of " + chunk + " (>= 0 doubles), found " + num(n)};
    const std::size_t bytes = 8 * static_cast<std::size_t>(n);
    if (r.left() < bytes)
      throw Failure{at, chunk + " declares " + num(n) + " doubles (" + num(static_cast<long long>(bytes)) +
                            " bytes), but only " + num(static_cast<long long>(r.left())) +
                            " remain: the file is truncated or the length damaged"};
    const std::size_t start = r.at;
    std::size_t m = 0;
    while (m < static_cast<std::size_t>(n)) {
      const std::size_t rec = start + 8 * m;
      const double len = r.f64_at(rec);
      const long long atom = w.s.atoms_read + 1;
      if (!std::isfinite(len) || len != std::floor(len) || len < 4 || len > static_cast<double>(n - m))
        throw Failure{rec, "expected the length of atom record " + num(atom) + " in " + chunk + " (4 to " +
                               num(static_cast<long long>(n - m)) + " doubles, the rest of the chunk), found " +
                               (std::isfinite(len) ? std::to_string(len) : std::string("a non-finite value")) +
                               " (damaged)"};
      for (int k = 1; k <= 3; ++k)
        if (!std::isfinite(r.f64_at(rec + 8 * k)))
          throw Failure{rec + 8 * k, "expected a finite coordinate of atom record " + num(atom) + " in " + chunk +
                                         ", found a non-finite value"};
      m += static_cast<std::size_t>(len);
      ++w.s.atoms_read;
    }
    r.at = start + bytes;
    ++w.stage;
  }
  if (w.s.atoms_read != w.s.natoms)
    throw Failure{r.at, "expected " + num(w.s.natoms) + " atoms (the header's count) in the " + num(w.s.nprocs) +
                            " atom chunk(s), found " + num(w.s.atoms_read)};
  if (lmp) {
    if (!r.starts_with(kLammpsMagic, kMagicBytes)) {
      r.need(kMagicBytes, "LAMMPS' closing magic string after the last atom chunk");
      throw Failure{r.at, "expected LAMMPS' closing magic string 'LammpS RestartT' after the last atom chunk (damaged)"};
    }
    r.at += kMagicBytes;
  }
  if (r.left() != 0)
    throw Failure{r.at, std::string("expected the end of the file after ") +
                            (lmp ? "the closing magic string" : "the last atom chunk") + ", found " +
                            num(static_cast<long long>(r.left())) + " more bytes (appended or damaged)"};
  w.s.bytes = r.size();
}

void rest(Reader &r, Walk &w, int depth);

// The data of force-field style `name` begins at r.at; its length is not written.
// Its end is the offset from which the rest reads completely; if there is none,
// the failure that got furthest (the real structure gets furthest).
void style_data(Reader &r, Walk &w, const std::string &name, int depth) {
  const std::size_t start = r.at;
  Failure best{start, "", -1};
  const std::size_t limit = std::min(r.size(), start + kMaxStyleData);
  const bool lmp = w.engine == RestartEngine::kLammps2021;
  const int base = lmp ? 39 : 0;
  for (std::size_t q = start; q + 4 <= limit; ++q) {
    Reader c = r;
    c.at = q;
    const std::int32_t f = c.peek32();
    const bool style_flag = (f >= base && f <= base + 4 && !w.styles_seen.count(f)) || (lmp && f == 59 && !w.styles_seen.count(base));
    if (f != -1 && !style_flag) continue;
    Walk trial = w;
    try {
      rest(c, trial, depth + 1);
      w = trial;
      r = c;
      return;
    } catch (Failure &e) {
      // the trial that got furthest through the format; of equals, the earliest (the
      // trials past the real end start inside the fix records or the atoms)
      if (e.stage < 0) e.stage = trial.stage;
      if (e.stage > best.stage) best = e;
    }
  }
  if (best.stage <= 0)
    throw Failure{start, "expected, after the data of " + name + " (from byte " + num(static_cast<long long>(start)) +
                             "), the force-field section's end (-1), the fix records and the atom chunks: none reads "
                             "as them before the end of the file at byte " + num(static_cast<long long>(r.size())) +
                             " (truncated or damaged)", 0};
  throw best;
}

void rest(Reader &r, Walk &w, int depth) {
  const bool lmp = w.engine == RestartEngine::kLammps2021;
  static const char *const kinds[] = {"pair", "bond", "angle", "dihedral", "improper"};
  const int base = lmp ? 39 : 0;
  const std::size_t at = r.at;
  const std::int32_t f = r.i32("a force-field flag");
  if (f == -1) {
    w.stage = 1;
    fixes(r, w);
    atoms(r, w);
    return;
  }
  const bool no_pair = lmp && f == 59;
  if (!no_pair && (f < base || f > base + 4 || w.styles_seen.count(f)) )
    throw Failure{at, "expected a force-field flag (" + num(base) + " to " + num(base + 4) + (lmp ? ", 59" : "") +
                          ", each once, or -1 for the end), found " + num(f) + swap_hint(f, -1, base + 4)};
  if (depth > 6) throw Failure{at, "expected the force-field section's end, found more styles than there are kinds"};
  const std::string kind = no_pair ? "pair" : kinds[f - base];
  w.styles_seen.insert(no_pair ? base : f);
  const std::string style = r.str("the " + kind + " style's name");
  w.s.styles.push_back(kind + " " + style);
  if (no_pair) {
    rest(r, w, depth + 1);
    return;
  }
  style_data(r, w, kind + " style '" + style + "'", depth);
}

}  // namespace

const char *restart_engine_name(RestartEngine engine) {
  return engine == RestartEngine::kLammps2021 ? "LAMMPS 29 Sep 2021" : "LIGGGHTS 3.8";
}

RestartFileCheck check_restart_file(const unsigned char *data, std::size_t size, RestartEngine engine,
                                    const RestartIntSizes &sizes) {
  RestartFileCheck out;
  Walk w{engine, sizes, {}, {}, -1};
  Reader r(data, size, 0);
  try {
    const bool lmp = engine == RestartEngine::kLammps2021;
    const bool lammps_magic = r.starts_with(kLammpsMagic, kMagicBytes);
    if (size == 0) throw Failure{0, "expected a restart file, found an empty file"};
    if (lmp) {
      if (!lammps_magic) {
        Reader l(data, size, 0);
        std::int32_t f = l.peek32();
        if (f == 0 && size >= 8) {
          l.at = 4;
          std::int32_t n = l.peek32();
          if (n > 16 && n < kMaxName && l.left() >= 4 + 16 && std::memcmp(data + 8, "Version LIGGGHTS", 16) == 0)
            throw Failure{0, "expected LAMMPS' magic string 'LammpS RestartT', found the start of a LIGGGHTS "
                             "restart file (written by LIGGGHTS; LAMMPS cannot read it)"};
        }
        r.need(kMagicBytes, "LAMMPS' magic string 'LammpS RestartT'");
        throw Failure{0, "expected LAMMPS' magic string 'LammpS RestartT' at the start, found other bytes "
                         "(not a LAMMPS restart file, or damaged)"};
      }
      r.at = kMagicBytes;
      const std::size_t eat = r.at;
      const std::int32_t endian = r.i32("the byte-order mark (1)");
      if (endian != 1) {
        if (bswap32(static_cast<std::uint32_t>(endian)) == 1u)
          throw Failure{eat, "expected the byte-order mark 1, found it byte-swapped: the file was written on a "
                             "machine of the other byte order"};
        throw Failure{eat, "expected the byte-order mark 1, found " + num(endian) + " (damaged)"};
      }
      const std::size_t vat = r.at;
      const std::int32_t rev = r.i32("the format revision");
      if (rev != 2)
        throw Failure{vat, "expected the format revision of LAMMPS 29 Sep 2021's restart files, 2, found " + num(rev) +
                               swap_hint(rev, 2, 2) + (rev > 2 ? " (a newer LAMMPS?)" : "")};
      w.s.revision = rev;
    } else if (lammps_magic) {
      throw Failure{0, "expected a LIGGGHTS restart file (it starts with flag 0 and the version string), found "
                       "LAMMPS' magic string 'LammpS RestartT' (written by LAMMPS; LIGGGHTS cannot read it)"};
    }
    header(r, w);
    groups(r);
    type_arrays(r, w);
    rest(r, w, 0);
    out.ok = true;
  } catch (const Failure &e) {
    out.ok = false;
    out.offset = e.offset;
    out.problem = e.text;
  }
  out.summary = w.s;
  out.summary.bytes = size;
  return out;
}

}  // namespace core
}  // namespace soilbag

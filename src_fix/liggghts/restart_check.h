// What a style of the package can learn about the restart file being read, and
// the bounds of the records the engine hands it.
//
// Both engines keep the file's fix records (ID, style, global state, per-atom
// index) in Modify from read_restart until the first run's Modify::init().
// LIGGGHTS 3.8's Modify::add_fix() gives a new fix the records that match its
// ID and style (Fix::restart(), unpack_restart()), sets Fix::recent_restart,
// and calls Fix::post_create(); the LAMMPS side of the engine layer gives the
// styles the same hook and flag (src_fix/lammps/engine_lammps.h).  So in
// post_create() a fix can tell whether it was restored, and whether the file
// held state of its style under other IDs only (state that nothing will
// continue: an ID typo, a renamed fix).
#ifndef SOILBAG_RESTART_CHECK_H
#define SOILBAG_RESTART_CHECK_H

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "fix.h"
#include "lammps.h"
#include "soilbag_engine.h"

namespace soilbag {

/// IDs of the records of `style` in the restart file being read (before the
/// first run after read_restart; empty otherwise).
inline std::vector<std::string> restart_ids_of_style(LAMMPS_NS::LAMMPS *lmp, const char *style) {
  std::vector<std::string> ids = restart_record_ids(lmp, style);
  // LIGGGHTS matches the style by its first characters, so "bag/chain" also
  // finds the records of "bag/chain/segments": leave out those of the package's
  // longer style names.
  static const char *const longer[] = {"bag/chain/segments"};
  for (const char *l : longer) {
    const std::string ls(l), st(style);
    if (ls.size() <= st.size() || ls.compare(0, st.size(), st) != 0) continue;
    for (const std::string &id : restart_record_ids(lmp, l))
      for (auto it = ids.begin(); it != ids.end();) it = *it == id ? ids.erase(it) : it + 1;
  }
  return ids;
}

/// "'a', 'b'" for a list of IDs.
inline std::string quoted_list(const std::vector<std::string> &ids) {
  std::string s;
  for (const std::string &id : ids) s += (s.empty() ? "'" : ", '") + id + "'";
  return s;
}

/// The styles of the package that write restart state.
inline const std::vector<std::string> &stateful_styles() {
  static const std::vector<std::string> s = {"bag/chain", "bag/chain/segments", "wall/servo", "damping/cundall",
                                              "energy/balance"};
  return s;
}

/// A package style, other than the fix's own, whose record the restart file
/// holds under the fix's ID ("" if none): that state is not restored (the
/// engine restores a record only into a fix of the same ID and style).
inline std::string restart_style_under_id(LAMMPS_NS::LAMMPS *lmp, const LAMMPS_NS::Fix *fix) {
  for (const std::string &s : stateful_styles()) {
    if (s == fix->style) continue;
    for (const std::string &id : restart_ids_of_style(lmp, s.c_str()))
      if (id == fix->id) return s;
  }
  return "";
}

/// Bytes the engine allocated for a global record (Modify::read_restart: new
/// char[n]).  Fix::restart() is not told n, so the allocation's usable size
/// bounds what may be read (glibc; elsewhere the record's own header is trusted).
inline std::size_t restart_bytes(const char *buf) {
#if defined(__GLIBC__)
  return malloc_usable_size(const_cast<char *>(buf));
#else
  (void)buf;
  return SIZE_MAX;
#endif
}

}  // namespace soilbag

#endif

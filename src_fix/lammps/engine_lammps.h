// The LAMMPS side of the package's engine layer (src_fix/liggghts/soilbag_engine.h):
// include soilbag_engine.h, not this file.  Written against LAMMPS 29 Sep 2021
// (Debian 12's 20220106 packages); see docs/lammps.md for other releases.
#ifndef SOILBAG_ENGINE_LAMMPS_H
#define SOILBAG_ENGINE_LAMMPS_H

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "error.h"
#include "fix.h"
#include "lammps.h"
#include "modify.h"
#include "region.h"

namespace soilbag {

constexpr const char *kEngine = "LAMMPS";

// LAMMPS keeps the restart file's fix records (IDs, styles) protected in
// Modify.  The standard rule that an explicit instantiation may name
// non-public members ([temp.spec.general]/6 in C++20) reads them without
// editing or copying the engine's headers, as the driver does for LIGGGHTS'
// style registry (src_fix/driver/engine_access.h); only to read.  (Internal
// linkage: one instantiation per translation unit.)
namespace {
struct RestartIdGlobalTag { using type = char **LAMMPS_NS::Modify::*; friend type member(RestartIdGlobalTag); };
struct RestartStyleGlobalTag { using type = char **LAMMPS_NS::Modify::*; friend type member(RestartStyleGlobalTag); };
struct RestartIdPeratomTag { using type = char **LAMMPS_NS::Modify::*; friend type member(RestartIdPeratomTag); };
struct RestartStylePeratomTag { using type = char **LAMMPS_NS::Modify::*; friend type member(RestartStylePeratomTag); };
template <typename Tag, typename Tag::type Member>
struct ExposeModify { friend typename Tag::type member(Tag) { return Member; } };
template struct ExposeModify<RestartIdGlobalTag, &LAMMPS_NS::Modify::id_restart_global>;
template struct ExposeModify<RestartStyleGlobalTag, &LAMMPS_NS::Modify::style_restart_global>;
template struct ExposeModify<RestartIdPeratomTag, &LAMMPS_NS::Modify::id_restart_peratom>;
template struct ExposeModify<RestartStylePeratomTag, &LAMMPS_NS::Modify::style_restart_peratom>;
}  // namespace

/// IDs of the global records of `style` in the restart file being read: LAMMPS
/// keeps them from read_restart until the first run's Modify::init(), which
/// lists the records no fix took ("Unused restart file global fix info") and
/// drops them; empty otherwise.
inline std::vector<std::string> restart_record_ids(LAMMPS_NS::LAMMPS *lmp, const char *style) {
  std::vector<std::string> ids;
  LAMMPS_NS::Modify *m = lmp->modify;
  char **id = m->*member(RestartIdGlobalTag{}), **st = m->*member(RestartStyleGlobalTag{});
  for (int k = 0; k < m->nfix_restart_global; ++k)
    if (id && st && id[k] && st[k] && !std::strcmp(st[k], style)) ids.push_back(id[k]);
  return ids;
}

/// Whether the restart file being read holds a record (global or per-atom) with
/// this fix ID and style, which Modify::add_fix() hands the new fix.
inline bool restart_record_for(LAMMPS_NS::LAMMPS *lmp, const char *fix_id, const char *style) {
  LAMMPS_NS::Modify *m = lmp->modify;
  char **gid = m->*member(RestartIdGlobalTag{}), **gst = m->*member(RestartStyleGlobalTag{});
  for (int k = 0; k < m->nfix_restart_global; ++k)
    if (gid && gst && !std::strcmp(gid[k], fix_id) && !std::strcmp(gst[k], style)) return true;
  char **pid = m->*member(RestartIdPeratomTag{}), **pst = m->*member(RestartStylePeratomTag{});
  for (int k = 0; k < m->nfix_restart_peratom; ++k)
    if (pid && pst && !std::strcmp(pid[k], fix_id) && !std::strcmp(pst[k], style)) return true;
  return false;
}

}  // namespace soilbag

// LAMMPS' command base class (src/command.h of LAMMPS 29 Sep 2021), which
// Debian's liblammps-dev does not install; input.h declares it and its command
// registry (Input::command_map) holds creators that return one.  This is the
// engine's definition token for token (a class may be defined in several
// translation units if the definitions are the same), so that the package's
// commands have the vtable the engine calls (destructor of Pointers, command()).
#ifndef LMP_COMMAND_H
#define LMP_COMMAND_H
#include "pointers.h"
namespace LAMMPS_NS {

class Command : protected Pointers {
 public:
  Command(class LAMMPS *lmp) : Pointers(lmp){};
  virtual void command(int, char **) = 0;
};

}    // namespace LAMMPS_NS
#endif

namespace soilbag {

/// The base class of the package's commands (check_restart).
using StyleCommand = LAMMPS_NS::Command;

/// The styles' base class: LAMMPS' Fix plus the hook the styles use in
/// LIGGGHTS, post_create() with recent_restart (this fix takes state from the
/// restart file being read).  LAMMPS calls post_constructor() before it hands
/// the fix its restart records, so the flag comes from the records themselves
/// (restart_record_for()); post_create() only reads the flag and the records'
/// IDs, never the restored state.
class StyleFix : public LAMMPS_NS::Fix {
 public:
  StyleFix(LAMMPS_NS::LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg) {}
  virtual void post_create() {}
  void post_constructor() override {
    recent_restart = restart_record_for(lmp, id, style) ? 1 : 0;
    post_create();
  }

 protected:
  int recent_restart = 0;
};

/// The engine's warning and errors with a plain-text message (LAMMPS' Error
/// treats a char pointer as an fmt format string: braces in a message would be
/// parsed; the std::string overloads print it as it is).
inline void warning(LAMMPS_NS::LAMMPS *lmp, const char *file, int line, const std::string &text) {
  lmp->error->warning(std::string(file), line, text);
}
[[noreturn]] inline void error_all(LAMMPS_NS::LAMMPS *lmp, const char *file, int line, const std::string &text) {
  lmp->error->all(std::string(file), line, text);
}
[[noreturn]] inline void error_one(LAMMPS_NS::LAMMPS *lmp, const char *file, int line, const std::string &text) {
  lmp->error->one(std::string(file), line, text);
}
/// Error::one() after the caller has printed the message: LAMMPS' one() prints
/// to the screen and the log, both silenced here.
[[noreturn]] inline void error_one_quiet(LAMMPS_NS::LAMMPS *lmp, const char *file, int line, const std::string &text) {
  lmp->screen = nullptr;
  lmp->logfile = nullptr;
  error_one(lmp, file, line, text);
}

/// The pair style's reach beyond the touching distance: none in LAMMPS' granular pair styles.
inline double contact_distance_factor(LAMMPS_NS::LAMMPS *) { return 1.0; }

/// Makes room for `n` doubles of this fix's per-atom data in an exchanged atom.
inline void reserve_exchange(LAMMPS_NS::Fix *fix, LAMMPS_NS::LAMMPS *, int n) {
  fix->maxexchange = std::max(fix->maxexchange, n);
}

/// A region that only translates: moving, not rotating.
inline bool region_translates_only(LAMMPS_NS::Region *r) {
  return r->dynamic_check() && r->moveflag && !r->rotateflag;
}

/// A region's current displacement (set by its last prematch()).
inline void region_displacement(LAMMPS_NS::Region *r, double *d) {
  d[0] = r->dx;
  d[1] = r->dy;
  d[2] = r->dz;
}

/// LAMMPS evaluates a moving region's variables in prematch() (LIGGGHTS: at
/// the first match() of a step).
constexpr bool kRegionMatchEvaluatesMotion = false;

}  // namespace soilbag

#endif

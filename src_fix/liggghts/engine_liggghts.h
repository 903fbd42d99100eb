// The LIGGGHTS 3.8 side of the package's engine layer (see soilbag_engine.h):
// include soilbag_engine.h, not this file.
#ifndef SOILBAG_ENGINE_LIGGGHTS_H
#define SOILBAG_ENGINE_LIGGGHTS_H

#include <algorithm>
#include <cstdlib>
#include <string>
#include <vector>

#include "comm.h"
#include "error.h"
#include "fix.h"
#include "lammps.h"
#include "modify.h"
#include "neighbor.h"
#include "pointers.h"
#include "region.h"

namespace soilbag {

constexpr const char *kEngine = "LIGGGHTS";

/// The styles' base class: LIGGGHTS' Fix already has the hook the styles use
/// (post_create(), called after a restart file's records were applied) and
/// the flag recent_restart (this fix was restored from them).
using StyleFix = LAMMPS_NS::Fix;

/// The base class of the package's commands (check_restart): LIGGGHTS 3.8 has no
/// command base class; its command registry calls a creator that constructs the
/// command with the engine's pointers and calls command(narg, arg) (the driver's
/// register_styles()).
class StyleCommand : protected LAMMPS_NS::Pointers {
 public:
  explicit StyleCommand(LAMMPS_NS::LAMMPS *lmp) : Pointers(lmp) {}
  virtual ~StyleCommand() = default;
  virtual void command(int narg, char **arg) = 0;
};

/// The engine's warning and errors with a plain-text message.
inline void warning(LAMMPS_NS::LAMMPS *lmp, const char *file, int line, const std::string &text) {
  lmp->error->warning(file, line, text.c_str());
}
[[noreturn]] inline void error_all(LAMMPS_NS::LAMMPS *lmp, const char *file, int line, const std::string &text) {
  lmp->error->all(file, line, text.c_str());
  std::abort();  // not reached
}
[[noreturn]] inline void error_one(LAMMPS_NS::LAMMPS *lmp, const char *file, int line, const std::string &text) {
  lmp->error->one(file, line, text.c_str());
  std::abort();  // not reached
}
/// Error::one() after the caller has printed the message: LIGGGHTS' one() prints
/// to the screen only, which is silenced here.
[[noreturn]] inline void error_one_quiet(LAMMPS_NS::LAMMPS *lmp, const char *file, int line, const std::string &text) {
  lmp->screen = nullptr;
  error_one(lmp, file, line, text);
}

/// IDs of the records of `style` in the restart file being read, before the
/// first run after read_restart (LIGGGHTS keeps the file's fix records in
/// Modify until that run's Modify::init()); empty otherwise.
inline std::vector<std::string> restart_record_ids(LAMMPS_NS::LAMMPS *lmp, const char *style) {
  std::vector<std::string> ids;
  LAMMPS_NS::Modify *modify = lmp->modify;
  if (!modify->fix_restart_in_progress()) return ids;
  const int n = modify->n_restart_data_global_style(style);
  for (int k = 0; k < n; ++k) {
    const char *id = modify->id_restart_data_global_style(style, k);
    if (id) ids.push_back(id);
  }
  return ids;
}

/// LIGGGHTS' contact_distance_factor: the pair style's reach beyond the touching distance.
inline double contact_distance_factor(LAMMPS_NS::LAMMPS *lmp) { return lmp->neighbor->contactDistanceFactor; }

/// Makes room for `n` doubles of this fix's per-atom data in an exchanged atom.
inline void reserve_exchange(LAMMPS_NS::Fix *, LAMMPS_NS::LAMMPS *lmp, int n) {
  lmp->comm->maxexchange_fix = std::max(lmp->comm->maxexchange_fix, n);
}

// LIGGGHTS 3.8 keeps a region's displacement and its move/rotate flags private
// (LAMMPS has them public).  The standard rule that an explicit instantiation
// may name private members ([temp.spec.general]/6 in C++20) reads them without
// editing the engine's headers, as src_fix/driver/engine_access.h does for the
// style registry; only to read.  (Internal linkage: one instantiation per
// translation unit.)
namespace {
struct RegionMoveTag { using type = int LAMMPS_NS::Region::*; friend type member(RegionMoveTag); };
struct RegionRotateTag { using type = int LAMMPS_NS::Region::*; friend type member(RegionRotateTag); };
struct RegionDxTag { using type = double LAMMPS_NS::Region::*; friend type member(RegionDxTag); };
struct RegionDyTag { using type = double LAMMPS_NS::Region::*; friend type member(RegionDyTag); };
struct RegionDzTag { using type = double LAMMPS_NS::Region::*; friend type member(RegionDzTag); };
template <typename Tag, typename Tag::type Member>
struct ExposeRegion { friend typename Tag::type member(Tag) { return Member; } };
template struct ExposeRegion<RegionMoveTag, &LAMMPS_NS::Region::moveflag>;
template struct ExposeRegion<RegionRotateTag, &LAMMPS_NS::Region::rotateflag>;
template struct ExposeRegion<RegionDxTag, &LAMMPS_NS::Region::dx>;
template struct ExposeRegion<RegionDyTag, &LAMMPS_NS::Region::dy>;
template struct ExposeRegion<RegionDzTag, &LAMMPS_NS::Region::dz>;
}  // namespace

/// A region that only translates: moving, not rotating (union and intersect
/// regions cannot move themselves; their dynamic_check() tells a moving part).
inline bool region_translates_only(LAMMPS_NS::Region *r) {
  return r->dynamic_check() && r->*member(RegionMoveTag{}) && !(r->*member(RegionRotateTag{}));
}

/// LIGGGHTS 3.8 evaluates a moving region's variables at the first match() of
/// a step (prematch() would evaluate them again).
constexpr bool kRegionMatchEvaluatesMotion = true;

/// A region's current displacement (of its last evaluation of the move variables).
inline void region_displacement(LAMMPS_NS::Region *r, double *d) {
  d[0] = r->*member(RegionDxTag{});
  d[1] = r->*member(RegionDyTag{});
  d[2] = r->*member(RegionDzTag{});
}

}  // namespace soilbag

#endif

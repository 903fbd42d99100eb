// The one place where the drivers reach into non-public parts of the engine.
//
// The `fix` and `compute` commands look style names up in Modify::fix_map and
// Modify::compute_map, other commands in Input::command_map.  LAMMPS has them public; LIGGGHTS 3.8 keeps them
// private, and both keep `LAMMPS::help()` private, with no plugin interface.
// To register our styles and print the merged help without editing or copying
// engine headers we use the standard "explicit instantiation may name private
// members" rule of C++ ([temp.spec.general]/6 in C++20, [temp.explicit]/12 in
// C++11): the address of a private member is passed as a template argument
// in an explicit instantiation, and a friend function defined by that
// instantiation hands it out.  Elsewhere the same rule reads a region's
// private displacement in LIGGGHTS and the restart file's fix records in
// LAMMPS (the engine layer, src_fix/liggghts/engine_liggghts.h and
// src_fix/lammps/engine_lammps.h).
#ifndef SOILBAG_ENGINE_ACCESS_H
#define SOILBAG_ENGINE_ACCESS_H

#include <map>
#include <string>

#include "input.h"
#include "lammps.h"
#include "modify.h"
#include "soilbag_engine.h"
#include "universe.h"

namespace soilbag_driver {

using FixCreator = LAMMPS_NS::Fix *(*)(LAMMPS_NS::LAMMPS *, int, char **);
using FixMap = std::map<std::string, FixCreator>;

// A tag type per private member; `Tag::type` is the member-pointer type.
template <typename Tag, typename Tag::type Member>
struct Expose { friend typename Tag::type member(Tag) { return Member; } };

struct HelpTag { using type = void (LAMMPS_NS::LAMMPS::*)(); friend type member(HelpTag); };
template struct Expose<HelpTag, &LAMMPS_NS::LAMMPS::help>;
inline void print_engine_help(LAMMPS_NS::LAMMPS *lmp) { (lmp->*member(HelpTag{}))(); }

#if defined(SOILBAG_ENGINE_LAMMPS)
using ComputeCreator = LAMMPS_NS::Compute *(*)(LAMMPS_NS::LAMMPS *, int, char **);
using ComputeMap = std::map<std::string, ComputeCreator>;
inline FixMap &fix_map(LAMMPS_NS::LAMMPS *lmp) { return *lmp->modify->fix_map; }
inline ComputeMap &compute_map(LAMMPS_NS::LAMMPS *lmp) { return *lmp->modify->compute_map; }
using CommandMap = LAMMPS_NS::Input::CommandCreatorMap;
inline CommandMap &command_map(LAMMPS_NS::LAMMPS *lmp) { return *lmp->input->command_map; }
/// A command's creator as the engine calls it (Input::execute_command(): create, command(), delete).
template <class T>
LAMMPS_NS::Command *create_command(LAMMPS_NS::LAMMPS *lmp) { return new T(lmp); }
inline const char *engine_version(LAMMPS_NS::LAMMPS *lmp) { return lmp->version; }
#else
using ComputeCreator = LAMMPS_NS::Compute *(*)(LAMMPS_NS::LAMMPS *, int, int, char **);
using ComputeMap = std::map<std::string, ComputeCreator>;
struct FixMapTag { using type = FixMap *LAMMPS_NS::Modify::*; friend type member(FixMapTag); };
struct ComputeMapTag { using type = ComputeMap *LAMMPS_NS::Modify::*; friend type member(ComputeMapTag); };
template struct Expose<FixMapTag, &LAMMPS_NS::Modify::fix_map>;
template struct Expose<ComputeMapTag, &LAMMPS_NS::Modify::compute_map>;
inline FixMap &fix_map(LAMMPS_NS::LAMMPS *lmp) { return *(lmp->modify->*member(FixMapTag{})); }
inline ComputeMap &compute_map(LAMMPS_NS::LAMMPS *lmp) { return *(lmp->modify->*member(ComputeMapTag{})); }
// LIGGGHTS 3.8's command registry, Input::command_map (protected): a creator runs the command.
using CommandCreator = void (*)(LAMMPS_NS::LAMMPS *, int, char **);
using CommandMap = std::map<std::string, CommandCreator>;
struct CommandMapTag { using type = CommandMap *LAMMPS_NS::Input::*; friend type member(CommandMapTag); };
template struct Expose<CommandMapTag, &LAMMPS_NS::Input::command_map>;
inline CommandMap &command_map(LAMMPS_NS::LAMMPS *lmp) { return *(lmp->input->*member(CommandMapTag{})); }
template <class T>
void create_command(LAMMPS_NS::LAMMPS *lmp, int narg, char **arg) {
  T cmd(lmp);
  cmd.command(narg, arg);
}
inline const char *engine_version(LAMMPS_NS::LAMMPS *lmp) { return lmp->universe->version; }
#endif

}  // namespace soilbag_driver

#endif

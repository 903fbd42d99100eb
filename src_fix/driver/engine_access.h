// The one place where the driver reaches into private parts of LIGGGHTS 3.8.
//
// LIGGGHTS 3.8 keeps `Modify::fix_map` and `Modify::compute_map` (the style
// registries that `fix` and `compute` commands look names up in) and
// `LAMMPS::help()` private, and offers no plugin interface.  To register our
// styles without editing or copying engine headers we use the standard
// "explicit instantiation may name private members" rule of C++
// ([temp.spec.general]/6 in C++20, [temp.explicit]/12 in C++11): the address
// of a private member is passed as a template argument in an explicit
// instantiation, and a friend function defined by that instantiation hands
// it out.  Elsewhere only fix stress/region uses the same rule, to read a
// region's private displacement (src_fix/liggghts/fix_stress_region.cpp).
//
// If a future engine makes these members public (LAMMPS already has a public
// `Modify::fix_map`), this file shrinks to plain member access.
#ifndef SOILBAG_ENGINE_ACCESS_H
#define SOILBAG_ENGINE_ACCESS_H

#include <map>
#include <string>

#include "lammps.h"
#include "modify.h"

namespace soilbag_driver {

using FixCreator = LAMMPS_NS::Fix *(*)(LAMMPS_NS::LAMMPS *, int, char **);
using ComputeCreator = LAMMPS_NS::Compute *(*)(LAMMPS_NS::LAMMPS *, int, int, char **);
using FixMap = std::map<std::string, FixCreator>;
using ComputeMap = std::map<std::string, ComputeCreator>;

// A tag type per private member; `Tag::type` is the member-pointer type.
struct FixMapTag { using type = FixMap *LAMMPS_NS::Modify::*; friend type member(FixMapTag); };
struct ComputeMapTag { using type = ComputeMap *LAMMPS_NS::Modify::*; friend type member(ComputeMapTag); };
struct HelpTag { using type = void (LAMMPS_NS::LAMMPS::*)(); friend type member(HelpTag); };

template <typename Tag, typename Tag::type Member>
struct Expose { friend typename Tag::type member(Tag) { return Member; } };

template struct Expose<FixMapTag, &LAMMPS_NS::Modify::fix_map>;
template struct Expose<ComputeMapTag, &LAMMPS_NS::Modify::compute_map>;
template struct Expose<HelpTag, &LAMMPS_NS::LAMMPS::help>;

inline FixMap &fix_map(LAMMPS_NS::LAMMPS *lmp) { return *(lmp->modify->*member(FixMapTag{})); }
inline ComputeMap &compute_map(LAMMPS_NS::LAMMPS *lmp) { return *(lmp->modify->*member(ComputeMapTag{})); }
inline void print_engine_help(LAMMPS_NS::LAMMPS *lmp) { (lmp->*member(HelpTag{}))(); }

}  // namespace soilbag_driver

#endif

// The engine layer of the package's styles: the few places where LIGGGHTS 3.8
// and LAMMPS differ in the API the styles use.
//
// Every style is one source (src_fix/liggghts/fix_<name>.{h,cpp}) compiled
// against either engine.  What differs lives behind this header:
//   soilbag::StyleFix          the styles' base class (LIGGGHTS: Fix itself;
//                              LAMMPS: Fix plus LIGGGHTS' post_create() hook
//                              and recent_restart flag)
//   soilbag::warning/error_all/error_one
//                              the engine's Error calls with a plain-text
//                              message (LAMMPS' Error takes fmt format strings
//                              when given a char pointer)
//   soilbag::restart_record_ids()   IDs of the restart file's records of a style
//   soilbag::contact_distance_factor(), reserve_exchange(), region_motion()
// and, for the pair style's contacts and law, src_fix/liggghts/pair_contacts.h.
//
// The engine is told by its headers: LAMMPS (since 2020) defines LAMMPS_TAGINT
// in lmptype.h, LIGGGHTS 3.8 does not; -DSOILBAG_ENGINE_LAMMPS forces LAMMPS.
// The LIGGGHTS side is engine_liggghts.h beside this file; the LAMMPS side is
// src_fix/lammps/engine_lammps.h (on the include path of a LAMMPS build only).
#ifndef SOILBAG_ENGINE_H
#define SOILBAG_ENGINE_H

#include "lmptype.h"

#if defined(SOILBAG_ENGINE_LAMMPS) || defined(LAMMPS_TAGINT)
#ifndef SOILBAG_ENGINE_LAMMPS
#define SOILBAG_ENGINE_LAMMPS 1
#endif
#include "engine_lammps.h"
#else
#define SOILBAG_ENGINE_LIGGGHTS 1
#include "engine_liggghts.h"
#endif

#endif

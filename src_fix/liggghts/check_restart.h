/* check_restart FILE: walks a restart file in the format of the engine this
   driver runs (LIGGGHTS 3.8 or LAMMPS 29 Sep 2021) from its first byte to its
   last and stops with one error naming the file, the byte offset and what was
   expected there if it is truncated, damaged, appended to, or written by
   another engine or with other integer sizes; prints a one-line summary if it
   is complete.  Run it before every read_restart of a file the deck did not
   just write: the engines' read_restart trusts the lengths it reads, and a cut
   file can crash it (segmentation fault) or, at 2 ranks and more, hang it
   (docs/check_restart.md).  Part of the soilbag package; registered by the
   drivers (src_fix/driver/main.cpp). */

#ifdef COMMAND_CLASS

CommandStyle(check_restart,CheckRestart)

#else

#ifndef SOILBAG_CHECK_RESTART_H
#define SOILBAG_CHECK_RESTART_H

#include "soilbag_engine.h"

namespace LAMMPS_NS {

class CheckRestart : public soilbag::StyleCommand {
 public:
  explicit CheckRestart(class LAMMPS *lmp) : soilbag::StyleCommand(lmp) {}
  void command(int, char **) override;
};

}  // namespace LAMMPS_NS

#endif
#endif

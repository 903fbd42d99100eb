/* fix damping/cundall: local non-viscous damping (Cundall 1987) for LIGGGHTS 3.8.
   Part of the soilbag package; the physics lives in src_fix/core/cundall_damping.h.
   Drops into a LIGGGHTS src/ tree unchanged (with core/ on the include path). */

#ifdef FIX_CLASS

FixStyle(damping/cundall,FixDampingCundall)

#else

#ifndef SOILBAG_FIX_DAMPING_CUNDALL_H
#define SOILBAG_FIX_DAMPING_CUNDALL_H

#include <string>
#include <vector>

#include "fix.h"
#include "soilbag_engine.h"

namespace LAMMPS_NS {

class FixDampingCundall : public soilbag::StyleFix {
 public:
  FixDampingCundall(class LAMMPS *, int, char **);
  ~FixDampingCundall();
  int setmask();
  void init();
  void setup(int);
  void post_force(int);
  double compute_scalar();
  double compute_vector(int);
  void write_restart(FILE *);
  void restart(char *);
  void post_create();
  double memory_usage();

 private:
  double gamma_lin_, gamma_ang_;
  std::vector<double> type_scale_;   // per-type ratio (index 1..ntypes), 1 by default
  std::string scale_var_;             // atom-style variable name, empty if unused
  int scale_var_index_;
  int nmax_;
  double *atom_scale_;                // per-atom values of the scale variable
  double dissipated_[2];              // this rank's share: translation, rotation (energy units)
  bool track_energy_;                 // keyword energy: book the dissipated energy
  bool order_warned_;                 // the fix-order warning was given
  double pending_[2];                 // work of this step's damping in the next step's first half kick

  void damp(bool in_setup);

  void check_fix_order();
  void check_overlap();
  [[noreturn]] void fail(const std::string &msg);
};

}  // namespace LAMMPS_NS

#endif
#endif

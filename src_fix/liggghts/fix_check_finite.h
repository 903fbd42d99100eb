/* fix check/finite: a guard that stops the run at the first non-finite
   position, velocity or force (and angular velocity, torque), naming the atom,
   its type and the step.  Part of the soilbag package.  Drops into a LIGGGHTS
   src/ tree unchanged. */

#ifdef FIX_CLASS

FixStyle(check/finite,FixCheckFinite)

#else

#ifndef SOILBAG_FIX_CHECK_FINITE_H
#define SOILBAG_FIX_CHECK_FINITE_H

#include <string>
#include <utility>
#include <vector>

#include "fix.h"
#include "soilbag_engine.h"

namespace LAMMPS_NS {

class FixCheckFinite : public soilbag::StyleFix {
 public:
  FixCheckFinite(class LAMMPS *, int, char **);
  int setmask() override;
  void post_create() override;
  void init() override;
  void setup_pre_exchange() override;
  void setup(int) override;
  void pre_exchange() override;
  void end_of_step() override;

 private:
  enum What { kPosition = 1, kVelocity = 2, kForce = 4, kOmega = 8, kTorque = 16, kRadius = 32, kMass = 64 };
  bool all_atoms_;  // the group is 'all': no mask test in the scan
  bool spin_;       // the atom style has omega and torque
  // the package's fix records of the restart file read before this fix was
  // defined (style, ID), checked against the defined fixes at the first run
  std::vector<std::pair<std::string, std::string>> restart_records_;

  void check(int what, const char *when);
  bool any_non_finite(double **a, int nlocal) const;
  bool any_non_finite(const double *a, int nlocal) const;
  [[noreturn]] void report(int what, const char *when);
};

}  // namespace LAMMPS_NS

#endif
#endif

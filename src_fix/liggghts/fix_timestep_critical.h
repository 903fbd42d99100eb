/* fix timestep/critical: one critical time step of velocity Verlet over every
   spring of the scene (granular pair contacts, the package's walls and bonds),
   with the particles' real masses and moments of inertia; optionally chooses
   the time step as a fraction of it; warns above a safety fraction and stops
   above the stable limit, naming the spring that sets it.  Part of the soilbag
   package; the estimate lives in src_fix/core/timestep.h, the pair style's
   law comes through pair_contacts.h.  Drops into a LIGGGHTS src/ tree
   unchanged (with core/ on the include path). */

#ifdef FIX_CLASS

FixStyle(timestep/critical,FixTimestepCritical)

#else

#ifndef SOILBAG_FIX_TIMESTEP_CRITICAL_H
#define SOILBAG_FIX_TIMESTEP_CRITICAL_H

#include <string>
#include <vector>

#include "fix.h"
#include "pair_contacts.h"
#include "timestep.h"
#include "soilbag_engine.h"

namespace LAMMPS_NS {

class FixTimestepCritical : public soilbag::StyleFix {
 public:
  FixTimestepCritical(class LAMMPS *, int, char **);
  int setmask() override;
  void init() override;
  void setup_pre_force(int) override;
  void end_of_step() override;
  double compute_scalar() override;
  double compute_vector(int) override;

 private:
  double fraction_;     // > 0: the time step is this fraction of the estimate
  enum Reset { kEveryRun, kOnce, kEveryCheck };
  Reset reset_;         // when 'fraction' sets the time step
  bool set_once_;       // 'reset once': the time step has been set
  double warn_;         // warn above this fraction of the estimate
  bool stop_;           // error (true) or warning (false) at or above the estimate
  double reach_;        // count contacts whose gap is below this (m); < 0: the neighbor skin
  int every_;           // re-estimate every this many steps (0: setup only)

  // the pair style's contact law, per type pair (1-based), read in init()
  bool have_pair_;
  soilbag::PairContactLaw law_;

  // last estimate
  double dt_crit_, damping_factor_;
  soilbag::core::SpringCounts springs_;  // counted in the last estimate (all ranks)
  long atom_, partner_;
  int dof_, kind_;
  std::string what_;                // "the translation of atom ID 12 (largest spring: ...)"
  bool warned_;                     // warned in this run
  bool reported_;                   // the estimate was printed once (later: when the time step changes)

  void estimate();
  void judge_and_set(bool in_setup);
  void set_timestep(double dt);
  void add_pair_contacts(std::vector<soilbag::core::ParticleRows> &rows, double reach,
                         soilbag::core::SpringCounts &counts);
  std::string label(int index, bool rotation, const soilbag::core::SpringRef &ref) const;
  double reach() const;
  void report(const std::string &text) const;
  [[noreturn]] void fail(const std::string &msg) const;
};

}  // namespace LAMMPS_NS

#endif
#endif

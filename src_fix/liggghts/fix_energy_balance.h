/* fix energy/balance: the energy terms LIGGGHTS 3.8 does not output, for an
   energy balance of a granular scene: kinetic energy (translation, rotation),
   elastic energy of the granular pair contacts and of the package's plane
   walls, the energy the pair contacts dissipate (dashpots, sliding), and the
   work the walls do on the particles.  Part of the soilbag package; the
   contact law's bookkeeping lives in src_fix/core/contact_energy.h.  Drops into
   a LIGGGHTS src/ tree unchanged (with core/ on the include path). */

#ifdef FIX_CLASS

FixStyle(energy/balance,FixEnergyBalance)

#else

#ifndef SOILBAG_FIX_ENERGY_BALANCE_H
#define SOILBAG_FIX_ENERGY_BALANCE_H

#include <string>
#include <vector>

#include "contact_energy.h"
#include "fix.h"
#include "soilbag_engine.h"

namespace LAMMPS_NS {

class FixWallServo;

class FixEnergyBalance : public soilbag::StyleFix {
 public:
  FixEnergyBalance(class LAMMPS *, int, char **);
  ~FixEnergyBalance() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void pre_force(int) override;
  void end_of_step() override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  void post_create() override;

 private:
  // accumulated terms (this rank's share)
  enum Acc { kViscous = 0, kTangential, kWallWork, kNumAcc };
  // state terms, evaluated on the steps an output asks for them (all ranks)
  enum State { kKinTrans = 0, kKinRot, kPairElastic, kWallElastic, kContacts, kMeanFn, kNumState };

  std::vector<std::string> wall_ids_;
  std::vector<FixWallServo *> walls_;
  std::vector<double> wall_pos_;       // wall position at the last step (global)
  std::vector<double> wall_force_;     // this rank's sum of its contacts' force along the axis, last step
  int ntypes_;
  std::vector<soilbag::core::LinearContactLaw> law_;  // index ti * (ntypes + 1) + tj
  bool per_mass_damping_;              // gamman/gammat per unit effective mass (LIGGGHTS' default)
  std::vector<double> gn_, gt_;        // dashpot coefficients as the tables give them

  double acc_[kNumAcc];
  double state_[kNumState];
  bigint state_step_;                  // step of state_ (-1: none)
  long state_count_;                   // force evaluations when state_ was taken
  long force_count_;                   // force evaluations seen (setups and steps)

  void read_contact_law();
  const soilbag::core::LinearContactLaw &law(int ti, int tj) const { return law_[ti * (ntypes_ + 1) + tj]; }
  double wall_axis_force(int w) const;
  void evaluate_state();
  // Calls f(i, j, d, rsq, radsum, history of the pair, weight) for every touching pair of
  // group atoms in the pair style's half list (weight 1/2 for a pair with a ghost, see the .cpp).
  template <class F> void for_each_touching_pair(F f) const;
  [[noreturn]] void fail(const std::string &msg) const;
};

}  // namespace LAMMPS_NS

#endif
#endif

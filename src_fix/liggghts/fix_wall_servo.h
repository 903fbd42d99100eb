/* fix wall/servo: a rigid plane wall, fixed, moved by a variable, or
   force-controlled by a PFC-style servo with a built-in cyclic load program.
   Part of the soilbag package; the physics lives in src_fix/core/wall_contact.h
   and src_fix/core/servo_controller.h.  Drops into a LIGGGHTS src/ tree
   unchanged (with core/ on the include path). */

#ifdef FIX_CLASS

FixStyle(wall/servo,FixWallServo)

#else

#ifndef SOILBAG_FIX_WALL_SERVO_H
#define SOILBAG_FIX_WALL_SERVO_H

#include <memory>
#include <string>
#include <vector>

#include "fix.h"
#include "pair_contacts.h"
#include "servo_controller.h"
#include "soilbag_interactions.h"
#include "wall_contact.h"
#include "soilbag_engine.h"

namespace LAMMPS_NS {

class FixWallServo : public soilbag::StyleFix, public soilbag::InteractionSource, public soilbag::StiffnessSource {
 public:
  FixWallServo(class LAMMPS *, int, char **);
  ~FixWallServo();
  int setmask();
  void init();
  void setup(int);
  void pre_neighbor();
  void post_force(int);
  double compute_vector(int);
  int modify_param(int, char **);
  void reset_dt();

  void write_restart(FILE *);
  void restart(char *);
  void post_create();
  void grow_arrays(int);
  void copy_arrays(int, int, int);
  void set_arrays(int);
  int pack_exchange(int, double *);
  int unpack_exchange(int, double *);
  int pack_restart(int, double *);
  void unpack_restart(int, int);
  int size_restart(int);
  int maxsize_restart();
  double memory_usage();

  // soilbag::InteractionSource: one kWallContact per touching particle, A the
  // particle, xb = xc = the contact point, f the force on the particle.
  void for_each_interaction(const std::function<void(const soilbag::Interaction &)> &visit);

  // soilbag::StiffnessSource: for every particle of the group whose gap to the
  // wall is below `reach`, the wall contact as a link to a fixed body: kn, kt of
  // its type at a lever arm of its radius, the normal dashpot of beta.
  void add_stiffness(std::vector<soilbag::core::ParticleRows> &rows, double reach, int source,
                     soilbag::core::SpringCounts &counts);

  // Accessors for a scene-wide time-step check and for other styles.
  /// Contact law of atom type `type` (1..ntypes) against this wall.
  const soilbag::core::WallContactLaw &contact_law(int type) const { return law_[type]; }
  /// Summed normal stiffness and dashpot coefficient of the wall's current
  /// contacts (all ranks) at the last force computation.  Current only where an
  /// output or the servo asked for them (fixed walls reduce lazily).
  double contact_stiffness() const { return total_[kKc]; }
  double contact_damping() const { return total_[kCc]; }
  /// Stiffest spring this wall can put on local atom i (kn of its type), 0 if it is
  /// not in the group; its tangential stiffness in `kt`.
  double stiffness_of(int i, double &kt) const;
  /// The wall's own velocity Verlet limit over the group (global; collective call).
  soilbag::core::TimestepLimit timestep_limit();

 private:
  enum Motion { kFixed, kVelocity, kPosition, kServoTarget, kServoProgram };
  // Slots of the summed quantities (one MPI_Allreduce).
  enum Sum { kFn = 0, kFtx, kFty, kFtz, kCount, kKc, kCc, kNumSums };

  int axis_;                 // 0, 1, 2
  double side_;              // +1: particles at larger coordinate (wall below them), -1: above them
  double normal_[3];         // unit normal from the wall into the particles' side
  double pos_, vel_;         // wall coordinate along the axis and velocity along +axis
  bigint vel_step_;          // step at which vel_ was decided (servo)
  Motion motion_;
  std::string var_name_;
  int var_index_;
  soilbag::core::ServoGains gains_;
  bool approach_set_;
  soilbag::core::LoadProgram program_;
  double area_;              // loaded area of the stress (2D: length x 1 m)
  bool area_from_box_;
  // keyword 'extent lo hi' (2D): the wall touches only particles whose centre lies in [lo, hi] along
  // the other in-plane axis (a footing's base); has_extent_ false: the whole plane
  bool has_extent_ = false;
  double extent_lo_ = 0.0, extent_hi_ = 0.0;
  int extent_axis_ = 0;
  void footing_side_contact(int i, bool in_setup, soilbag::core::WallContactForce &c);
  void book_contact(int i, const double *n, const soilbag::core::WallContactLaw &law,
                    const soilbag::core::WallContactForce &c);
  bool in_extent(const double *xi, double margin) const {
    return !has_extent_ || (xi[extent_axis_] >= extent_lo_ - margin && xi[extent_axis_] <= extent_hi_ + margin);
  }
  soilbag::core::LeverArm lever_rule_;
  std::vector<soilbag::core::WallContactLaw> law_;  // index = atom type

  // tangential history per atom (migrates with atoms, written to restart files)
  double **shear_;
  int nmax_;

  // particles near enough to touch before the list must be rebuilt
  std::vector<int> candidates_;
  bool list_valid_;
  double list_pos_;

  // contacts of the last force step on this rank: local index, contact point, force on the particle
  struct ContactRecord {
    int i;
    double xc[3];
    double f[3];
  };
  std::vector<ContactRecord> contacts_;

  double local_[kNumSums];   // this rank's sums of the last force computation
  double total_[kNumSums];   // all ranks' sums, valid when reduced_count_ == force_count_
  long force_count_;         // force computations so far (setups included)
  long reduced_count_;
  double target_;            // target force of the last step (servo modes)

  // local output array of the wall contacts (dump local), filled on dump steps
  double **local_array_;
  int local_max_;

  // Equilibrium control of the load program (keywords eq_ratio, eq_speed): the
  // measurement every eq_every steps, in post_force after this wall's contacts.
  std::vector<double> pair_kn_;  // eq_ratio: kn of each type pair (ti * (ntypes + 1) + tj) of the pair style
  double eq_ratio_;          // force ratio at the last measurement, -1 none (or not measurable)
  double eq_speed_;          // mean plate speed over the last measurement interval, -1 none
  double check_pos_;         // wall position at the last measurement
  double since_check_;       // time since the last measurement, < 0 before the first

  bool discard_peratom_;     // the restart record was of another wall: do not take its tangential histories

  void parse_contact(int &iarg, int narg, char **arg);
  void parse_keywords(int iarg, int narg, char **arg);
  void set_gain(const char *key, const char *val);
  void step(bool in_setup);
  void build_candidates();
  void compute_contacts(bool in_setup);
  void reduce();
  double evaluate_variable();
  void check_wall_in_box() const;
  [[noreturn]] void non_finite_position(int i) const;
  void check_timestep();
  void check_servo_speed() const;
  void fill_local_array();
  bool measure_equilibrium();
  void check_equilibrium_order();
  void report_unsettled_hold(const soilbag::core::LoadProgram::Segment &hold, double time);
  [[noreturn]] void fail(const std::string &msg) const;
};

}  // namespace LAMMPS_NS

#endif
#endif

/* fix wall/servo: a rigid plane wall normal to x, y or z that acts on the
   particles of a group on one side of it.

   Step order (post_force, after the pair forces):
     1. move the wall: servo modes by the velocity decided last step, the
        variable modes by their variable, so the wall position and the particle
        positions belong to the same time;
     2. contact forces of the particles near the wall (src_fix/core/wall_contact.h);
     3. servo modes: sum the normal force and contact stiffness over all ranks,
        advance the load program, decide the velocity for the next step
        (src_fix/core/servo_controller.h); with the program's equilibrium
        control, every eq_every steps first the equilibrium measure (force
        ratio over the group, plate speed: measure_equilibrium()), which may end
        a hold.  The forces on the particles are complete here only if every
        force-producing fix comes before this one and fix damping/cundall
        after it (checked in init() when eq_ratio is used).
   In setup() the same runs without moving the wall or advancing histories, and
   keeps a velocity already decided for this step (restart or consecutive runs),
   so a restarted run continues the uninterrupted one. */

#include "fix_wall_servo.h"

#include <mpi.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <vector>

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "input.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "output.h"
#include "pair.h"
#include "restart_check.h"
#include "restart_record.h"
#include "style_args.h"
#include "update.h"
#include "variable.h"

using namespace LAMMPS_NS;
using namespace FixConst;
namespace core = soilbag::core;

namespace {

const char *const kStyle = "wall/servo";
const char *const kUsage =
    "expected 'fix ID group wall/servo axis position side kn value [kt value] [mu value] [beta value] "
    "[type T ...] motion [keywords]'";
constexpr int kNumOutputs = 18;
constexpr int kLocalColumns = 10;  // tag, particle centre (3), contact point (3), force on the particle (3)
// Global restart record: version 1 (10 values: wall and time-based program), version 2 (19:
// + the equilibrium control's program and measurement state); both are read.
constexpr int kRestartSizeV1 = 10;
constexpr int kRestartSize = 19;
constexpr int kRecordVersion = 2;   // format of the global restart record
constexpr int kPeratomVersion = 1;  // format of the per-atom restart record (tangential springs)
const char *const kMotionNames[] = {"fixed", "velocity", "position", "servo target", "servo program"};

using soilbag::number_text;  // %g, NaN as "nan"

bool is_motion(const char *s) {
  return !std::strcmp(s, "fixed") || !std::strcmp(s, "velocity") || !std::strcmp(s, "position") ||
         !std::strcmp(s, "servo");
}

bool is_gain(const char *s) { return !std::strcmp(s, "alpha") || !std::strcmp(s, "vmax") || !std::strcmp(s, "approach"); }

bool is_program_keyword(const char *s) {
  static const char *const keys[] = {"max",          "min",       "preload",  "cycles",   "rate",
                                     "smooth",       "hold_peak", "hold_trough", "hold_preload", "tolerance",
                                     "eq_ratio",     "eq_speed",  "eq_max",   "eq_every", "stages"};
  for (const char *k : keys)
    if (!std::strcmp(s, k)) return true;
  return false;
}

}  // namespace

/* ---------------------------------------------------------------------- */

FixWallServo::FixWallServo(LAMMPS *lmp, int narg, char **arg)
    : soilbag::StyleFix(lmp, narg, arg), axis_(1), side_(1.0), pos_(0.0), vel_(0.0), vel_step_(-1), motion_(kFixed),
      var_index_(-1), approach_set_(false), area_(0.0), area_from_box_(true),
      lever_rule_(core::LeverArm::kWallPlane), shear_(nullptr), nmax_(0), list_valid_(false), list_pos_(0.0),
      force_count_(0), reduced_count_(-1), target_(0.0), local_array_(nullptr), local_max_(0),
      eq_ratio_(-1.0), eq_speed_(-1.0), check_pos_(0.0), since_check_(-1.0),
      discard_peratom_(false) {
  for (int k = 0; k < kNumSums; ++k) local_[k] = total_[k] = 0.0;
  const soilbag::StyleArgs args(lmp, "Fix", kStyle, id);

  if (narg < 8)
    fail(std::string(kUsage) + ", got " + std::to_string(narg - 3) + " argument(s) after the style name");
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    fail("needs per-atom radius, mass, omega and torque (atom_style granular or sphere)");

  if (!std::strcmp(arg[3], "x")) axis_ = 0;
  else if (!std::strcmp(arg[3], "y")) axis_ = 1;
  else if (!std::strcmp(arg[3], "z")) axis_ = 2;
  else fail(std::string("axis must be x, y or z, got '") + arg[3] + "'");
  if (domain->dimension == 2 && axis_ == 2) fail("axis z is not allowed in 2D (the wall must be normal to x or y)");
  pos_ = args.number(arg[4], "position");
  if (!std::strcmp(arg[5], "above")) side_ = 1.0;
  else if (!std::strcmp(arg[5], "below")) side_ = -1.0;
  else fail(std::string("side must be 'above' or 'below' (where the particles are), got '") + arg[5] + "'");
  normal_[0] = normal_[1] = normal_[2] = 0.0;
  normal_[axis_] = side_;

  int iarg = 6;
  parse_contact(iarg, narg, arg);

  // motion
  if (iarg >= narg)
    fail("expected a motion (fixed, velocity v_name, position v_name, servo target v_name or servo program ...) "
         "after the contact keywords");
  const char *word = arg[iarg];
  auto variable_arg = [&](int at, const std::string &what) {
    if (at >= narg || std::strncmp(arg[at], "v_", 2) != 0 || !arg[at][2])
      fail("motion '" + what + "' needs an equal-style variable v_name, got '" + (at < narg ? arg[at] : "") + "'");
    var_name_ = arg[at] + 2;
  };
  if (!std::strcmp(word, "fixed")) {
    motion_ = kFixed;
    iarg += 1;
  } else if (!std::strcmp(word, "velocity")) {
    motion_ = kVelocity;
    variable_arg(iarg + 1, "velocity");
    iarg += 2;
  } else if (!std::strcmp(word, "position")) {
    motion_ = kPosition;
    variable_arg(iarg + 1, "position");
    iarg += 2;
  } else {  // servo: parse_contact() stops only at a motion word
    if (iarg + 1 < narg && !std::strcmp(arg[iarg + 1], "target")) {
      motion_ = kServoTarget;
      variable_arg(iarg + 2, "servo target");
      iarg += 3;
    } else if (iarg + 1 < narg && !std::strcmp(arg[iarg + 1], "program")) {
      motion_ = kServoProgram;
      iarg += 2;
    } else {
      fail(std::string("motion 'servo' needs 'target v_name' or 'program ...', got '") +
           (iarg + 1 < narg ? arg[iarg + 1] : "") + "'");
    }
  }
  parse_keywords(iarg, narg, arg);

  vector_flag = 1;
  size_vector = kNumOutputs;
  global_freq = 1;
  extvector = -1;
  extlist = new int[kNumOutputs]{0, 0, 1, 1, 1, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0};
  local_flag = 1;
  size_local_cols = kLocalColumns;
  size_local_rows = 0;
  local_freq = 1;
  restart_global = 1;
  restart_peratom = 1;
  create_attribute = 1;

  grow_arrays(atom->nmax);
  atom->add_callback(0);
  atom->add_callback(1);
  for (int i = 0; i < atom->nlocal; ++i) shear_[i][0] = shear_[i][1] = shear_[i][2] = 0.0;
}

FixWallServo::~FixWallServo() {
  atom->delete_callback(id, 0);
  atom->delete_callback(id, 1);
  memory->destroy(shear_);
  memory->destroy(local_array_);
  delete[] extlist;
}

void FixWallServo::fail(const std::string &msg) const { soilbag::StyleArgs(lmp, "Fix", kStyle, id).fail(msg); }

// Contact keywords: defaults for every type first, then 'type T' blocks whose
// omitted values take the defaults.  Ends at the motion keyword.
void FixWallServo::parse_contact(int &iarg, int narg, char **arg) {
  const soilbag::StyleArgs args(lmp, "Fix", kStyle, id);
  const int ntypes = atom->ntypes;
  if (iarg >= narg || std::strcmp(arg[iarg], "kn") != 0)
    fail(std::string("expected 'kn value' (normal stiffness) after the side, got '") + (iarg < narg ? arg[iarg] : "") +
         "'");
  core::WallContactLaw defaults;
  std::vector<core::WallContactLaw> per_type(ntypes + 1);
  // which values a type block set: bit 0 kn, 1 kt, 2 mu, 3 beta
  std::vector<int> set(ntypes + 1, 0);
  std::vector<bool> seen(ntypes + 1, false);
  int current = 0;  // 0: the defaults block
  while (iarg < narg && !is_motion(arg[iarg])) {
    const char *key = arg[iarg];
    if (!std::strcmp(key, "type")) {
      if (iarg + 1 >= narg) fail("keyword 'type' needs an atom type");
      long t = 0;
      if (!soilbag::parse_long(arg[iarg + 1], t) || t < 1 || t > ntypes)
        fail("keyword 'type': atom type must be an integer in 1.." + std::to_string(ntypes) + ", got '" +
             arg[iarg + 1] + "'");
      if (seen[t]) fail("keyword 'type': type " + std::to_string(t) + " is given twice");
      seen[t] = true;
      current = static_cast<int>(t);
      iarg += 2;
      continue;
    }
    int bit = -1;
    if (!std::strcmp(key, "kn")) bit = 0;
    else if (!std::strcmp(key, "kt")) bit = 1;
    else if (!std::strcmp(key, "mu")) bit = 2;
    else if (!std::strcmp(key, "beta")) bit = 3;
    if (bit < 0)
      fail(std::string("unknown keyword '") + key +
           "' before the motion (expected kn, kt, mu, beta, type or a motion: fixed, velocity, position, servo)");
    if (iarg + 1 >= narg) fail(std::string("keyword '") + key + "' needs a value");
    const std::string where = current ? " for type " + std::to_string(current) : std::string();
    const double v = args.number(arg[iarg + 1], key + where);
    if (bit == 0 && !(v > 0.0)) fail("kn" + where + " must be > 0, got " + arg[iarg + 1]);
    if (bit > 0 && !(v >= 0.0)) fail(std::string(key) + where + " must be >= 0, got " + arg[iarg + 1]);
    core::WallContactLaw &law = current ? per_type[current] : defaults;
    double *slot[4] = {&law.kn, &law.kt, &law.mu, &law.beta};
    *slot[bit] = v;
    if (current) set[current] |= 1 << bit;
    iarg += 2;
  }
  law_.assign(ntypes + 1, defaults);
  for (int t = 1; t <= ntypes; ++t) {
    if (set[t] & 1) law_[t].kn = per_type[t].kn;
    if (set[t] & 2) law_[t].kt = per_type[t].kt;
    if (set[t] & 4) law_[t].mu = per_type[t].mu;
    if (set[t] & 8) law_[t].beta = per_type[t].beta;
  }
}

void FixWallServo::parse_keywords(int iarg, int narg, char **arg) {
  const soilbag::StyleArgs args(lmp, "Fix", kStyle, id);
  const bool servo = motion_ == kServoTarget || motion_ == kServoProgram;
  core::LoadProgramParams prog;
  bool have_max = false, have_preload = false;
  double length = -1.0, area = -1.0;
  while (iarg < narg) {
    const char *key = arg[iarg];
    if (iarg + 1 >= narg) fail(std::string("keyword '") + key + "' needs a value");
    const char *val = arg[iarg + 1];
    if (is_program_keyword(key) && motion_ != kServoProgram)
      fail(std::string("keyword '") + key + "' belongs to 'servo program'");
    if (is_gain(key)) {
      if (!servo) fail(std::string("keyword '") + key + "' needs a servo motion ('servo target' or 'servo program')");
      set_gain(key, val);
    } else if (!std::strcmp(key, "length")) {
      if (domain->dimension != 2) fail("keyword 'length' is for 2D; use 'area' in 3D");
      length = args.number(val, "length");
      if (!(length > 0.0)) fail(std::string("length must be > 0, got ") + val);
    } else if (!std::strcmp(key, "area")) {
      if (domain->dimension != 3) fail("keyword 'area' is for 3D; use 'length' in 2D");
      area = args.number(val, "area");
      if (!(area > 0.0)) fail(std::string("area must be > 0, got ") + val);
    } else if (!std::strcmp(key, "extent")) {
      if (domain->dimension != 2) fail("keyword 'extent' is for 2D (a wall of finite length along the other axis)");
      if (iarg + 2 >= narg) fail("keyword 'extent' needs two values: lo hi (m)");
      extent_lo_ = args.number(val, "extent lo");
      extent_hi_ = args.number(arg[iarg + 2], "extent hi");
      if (!(extent_hi_ > extent_lo_))
        fail(std::string("extent needs lo < hi, got ") + val + " " + arg[iarg + 2]);
      has_extent_ = true;
      extent_axis_ = axis_ == 0 ? 1 : 0;
      ++iarg;  // (two values)
    } else if (!std::strcmp(key, "contact_point")) {
      if (!std::strcmp(val, "mid")) lever_rule_ = core::LeverArm::kMidOverlap;
      else if (!std::strcmp(val, "wall")) lever_rule_ = core::LeverArm::kWallPlane;
      else fail(std::string("keyword 'contact_point' needs 'mid' or 'wall', got '") + val + "'");
    } else if (!std::strcmp(key, "cycles")) {
      prog.cycles = static_cast<int>(args.integer(val, "cycles", 1, soilbag::kMaxInt));
    } else if (!std::strcmp(key, "eq_every")) {
      prog.eq_every = static_cast<int>(args.integer(val, "eq_every", 1, soilbag::kMaxInt));
    } else if (!std::strcmp(key, "stages")) {
      prog.stages = static_cast<int>(args.integer(val, "stages", 1, soilbag::kMaxInt));
    } else if (!std::strcmp(key, "eq_ratio")) {
      prog.eq_ratio = args.number(val, key);
      if (!(prog.eq_ratio > 0.0 && prog.eq_ratio < 1.0)) fail(std::string("eq_ratio must be in (0, 1), got ") + val);
    } else if (!std::strcmp(key, "eq_speed") || !std::strcmp(key, "eq_max")) {
      const double v = args.number(val, key);
      if (!(v > 0.0)) fail(std::string(key) + " must be > 0, got " + val);
      (key[3] == 's' ? prog.eq_speed : prog.eq_max) = v;
    } else if (is_program_keyword(key)) {
      const double v = args.number(val, key);
      if (!std::strcmp(key, "max")) { prog.fmax = v; have_max = true; }
      else if (!std::strcmp(key, "min")) prog.fmin = v;
      else if (!std::strcmp(key, "preload")) { prog.preload = v; have_preload = true; }
      else if (!std::strcmp(key, "rate")) prog.rate = v;
      else if (!std::strcmp(key, "smooth")) prog.smooth = v;
      else if (!std::strcmp(key, "hold_peak")) prog.hold_peak = v;
      else if (!std::strcmp(key, "hold_trough")) prog.hold_trough = v;
      else if (!std::strcmp(key, "hold_preload")) prog.hold_preload = v;
      else prog.tolerance = v;
    } else {
      fail(std::string("unknown keyword '") + key + "'");
    }
    iarg += 2;
  }
  if (motion_ == kServoProgram) {
    if (!have_max) fail("'servo program' needs keyword 'max' (the peak force)");
    if (!have_preload) prog.preload = prog.fmin;
    const std::string problem = core::validate(prog);
    if (!problem.empty()) fail("servo program: " + problem);
    program_ = core::LoadProgram(prog);
  }
  if (has_extent_ && !(length > 0.0)) length = extent_hi_ - extent_lo_;  // the stress of the finite wall
  if (length > 0.0) { area_ = length; area_from_box_ = false; }  // 2D: length x 1 m of thickness
  if (area > 0.0) { area_ = area; area_from_box_ = false; }
}

int FixWallServo::setmask() { return PRE_NEIGHBOR | POST_FORCE; }

/* ---------------------------------------------------------------------- */

void FixWallServo::init() {
  if (std::strncmp(update->integrate_style, "respa", 5) == 0) fail("run_style respa is not supported");
  if (!var_name_.empty()) {
    var_index_ = input->variable->find(const_cast<char *>(var_name_.c_str()));
    if (var_index_ < 0) fail("variable '" + var_name_ + "' does not exist");
    if (!input->variable->equalstyle(var_index_))
      fail("variable '" + var_name_ + "' is not an equal-style variable");
  }
  check_servo_speed();
  if (area_from_box_) {
    const int a = (axis_ + 1) % 3, b = (axis_ + 2) % 3;
    if (domain->dimension == 2) area_ = domain->prd[axis_ == 0 ? 1 : 0];
    else area_ = domain->prd[a] * domain->prd[b];
  }
  check_wall_in_box();
  check_timestep();
  if (motion_ == kServoProgram && program_.params().equilibrium()) {
    check_equilibrium_order();
    if (program_.params().eq_ratio > 0.0 && (!force->pair || !force->pair_style || !std::strstr(force->pair_style, "gran")))
      fail(std::string("eq_ratio: the force ratio needs the contacts of a granular pair style (its mean contact force), "
                       "found pair style '") + (force->pair_style ? force->pair_style : "none") +
           "'; without one use eq_speed alone");
    if (program_.params().eq_ratio > 0.0) {
      std::vector<std::string> ignored;  // (rolling friction, cohesion: not in kn delta)
      const soilbag::PairContactLaw law =
          soilbag::read_pair_contact_law(lmp, soilbag::StyleArgs(lmp, "Fix", kStyle, id), ignored);
      pair_kn_.assign(law.table.size(), 0.0);
      for (size_t k = 0; k < law.table.size(); ++k) pair_kn_[k] = law.table[k].kn;
    }
  }
  if (comm->me == 0) {
    for (int t = 1; t <= atom->ntypes; ++t)
      if (law_[t].mu > 0.0 && !(law_[t].kt > 0.0)) {
        const std::string text = std::string("Fix wall/servo ") + id + ": mu " + number_text(law_[t].mu) +
                                 " for type " + std::to_string(t) +
                                 " has no effect with kt 0 (no tangential spring, no friction)";
        soilbag::warning(lmp, FLERR, text);
      }
  }
}

// The force ratio sums the total force on every particle of the group: this
// fix must see every force of the step in its post_force(), so every later
// post_force fix must add none, and the damping (which changes the force it
// damps) must come later.
void FixWallServo::check_equilibrium_order() {
  if (!(program_.params().eq_ratio > 0.0)) return;
  static const char *const passive[] = {"enforce2d", "store/force", "stress/region", "damping/cundall"};
  const int me_index = modify->find_fix(id);
  std::string later, damping;
  for (int j = 0; j < modify->nfix; ++j) {
    if (!(modify->fmask[j] & POST_FORCE) || j == me_index) continue;
    const char *st = modify->fix[j]->style;
    if (j < me_index) {
      if (!std::strcmp(st, "damping/cundall")) damping += std::string(damping.empty() ? "" : ", ") + modify->fix[j]->id;
      continue;
    }
    bool quiet = false;
    for (const char *q : passive) quiet = quiet || !std::strcmp(st, q);
    if (!quiet) later += std::string(later.empty() ? "" : ", ") + modify->fix[j]->id + " (" + st + ")";
  }
  if (!later.empty())
    fail("eq_ratio: fix(es) " + later + " come after this fix and may add force that the force ratio would miss; " +
         "define this fix after every force-producing fix (and before fix damping/cundall)");
  if (!damping.empty())
    fail("eq_ratio: fix damping/cundall " + damping + " comes before this fix, so the force ratio would see the " +
         "damped force; define fix damping/cundall after this fix");
}

// The equilibrium measure of this step (collective; every eq_every steps, after
// this wall's contact forces, so the particles' forces are complete):
//   force ratio = (sum |f_i| / N) / (sum kn_c delta_c / N_c), f_i the total
//   force on each of the N particles of the group (x and y in 2D), kn_c delta_c
//   the normal spring force of each of the N_c touching particle pairs of the
//   group (overlap delta_c > 0 from the positions and radii, kn_c of its type
//   pair from the pair style's law), as the sample preparation computes its
//   criterion (kn_ss times the mean overlap); -1 without contacts;
//   plate speed = |wall travel since the last measurement| / its time, -1 at the
//   first measurement.
// Cost: a loop over the group's particles and one over the pair style's
// neighbour list (distances only), and one MPI_Allreduce of 4 numbers.
// Returns whether the criteria in use hold.
bool FixWallServo::measure_equilibrium() {
  const core::LoadProgramParams &p = program_.params();
  if (p.eq_ratio > 0.0) {
    const int nlocal = atom->nlocal, dim = domain->dimension, ntypes = atom->ntypes;
    double **f = atom->f, **x = atom->x;
    const double *radius = atom->radius;
    const int *mask = atom->mask, *type = atom->type;
    const auto *tag = atom->tag;
    double local[4] = {0.0, 0.0, 0.0, 0.0}, all[4];
    for (int i = 0; i < nlocal; ++i) {
      if (!(mask[i] & groupbit)) continue;
      const double fz = dim == 3 ? f[i][2] : 0.0;
      local[0] += std::sqrt(f[i][0] * f[i][0] + f[i][1] * f[i][1] + fz * fz);
      local[1] += 1.0;
    }
    const NeighList *list = force->pair->list;
    const bool newton = force->newton_pair;
    const double *special_lj = force->special_lj;
    for (int ii = 0; ii < list->inum; ++ii) {
      const int i = list->ilist[ii];
      if (!(mask[i] & groupbit)) continue;
      const int *jlist = list->firstneigh[i];
      const int jnum = list->numneigh[i];
      const double *kn_i = &pair_kn_[type[i] * (ntypes + 1)];
      for (int jj = 0; jj < jnum; ++jj) {
        if (special_lj[(jlist[jj] >> SBBITS) & 3] == 0.0) continue;  // as the pair's compute()
        const int j = jlist[jj] & NEIGHMASK;
        if (!(mask[j] & groupbit)) continue;
        // with newton off a pair with a ghost is listed on both ranks: the owner of the lower tag counts it
        if (j >= nlocal && !newton && tag[i] > tag[j]) continue;
        const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
        const double rsq = dx * dx + dy * dy + dz * dz, radsum = radius[i] + radius[j];
        if (rsq >= radsum * radsum) continue;
        local[2] += kn_i[type[j]] * (radsum - std::sqrt(rsq));
        local[3] += 1.0;
      }
    }
    MPI_Allreduce(local, all, 4, MPI_DOUBLE, MPI_SUM, world);
    eq_ratio_ = (all[1] > 0.0 && all[3] > 0.0 && all[2] > 0.0) ? (all[0] / all[1]) / (all[2] / all[3]) : -1.0;
  }
  eq_speed_ = since_check_ > 0.0 ? std::fabs(pos_ - check_pos_) / since_check_ : -1.0;
  check_pos_ = pos_;
  since_check_ = 0.0;
  const bool ratio_ok = !(p.eq_ratio > 0.0) || (eq_ratio_ >= 0.0 && eq_ratio_ < p.eq_ratio);
  const bool speed_ok = !(p.eq_speed > 0.0) || (eq_speed_ >= 0.0 && eq_speed_ < p.eq_speed);
  return ratio_ok && speed_ok;
}

// A hold that reached eq_max without equilibrium: rank 0 says so (the outputs
// count it: f_ID[17]).
void FixWallServo::report_unsettled_hold(const core::LoadProgram::Segment &hold, double time) {
  if (comm->me != 0) return;
  const core::LoadProgramParams &p = program_.params();
  std::string what;
  if (hold.phase == core::LoadPhase::kHoldPeak) what = "the hold at the peak";
  else if (hold.phase == core::LoadPhase::kHoldTrough) what = "the hold at the trough";
  else
    what = "the hold after load increment " + std::to_string(hold.stage) + " of " + std::to_string(p.stages) +
           " of the " + (hold.phase == core::LoadPhase::kLoading ? "loading" : "unloading");
  std::string measured;
  if (p.eq_ratio > 0.0)
    measured += "force ratio " + number_text(eq_ratio_) + " (tolerance " + number_text(p.eq_ratio) + ")";
  if (p.eq_speed > 0.0)
    measured += std::string(measured.empty() ? "" : ", ") + "plate speed " + number_text(eq_speed_) +
                " m/s (tolerance " + number_text(p.eq_speed) + ")";
  const std::string text = std::string("Fix wall/servo ") + id + ": " + what + " of cycle " +
                           std::to_string(hold.cycle) + " (target " + number_text(hold.to) + ") ended at eq_max = " +
                           number_text(p.eq_max) + " s without equilibrium at step " +
                           soilbag::StyleArgs(lmp, "Fix", kStyle, id).step_text() + " after " + number_text(time) +
                           " s; last measurement: " + measured;
  soilbag::warning(lmp, FLERR, text);
}

// A servo wall moves at most vmax (approach) per unit time: less than half the
// skin per step, so the neighbor lists see every particle it can reach.
void FixWallServo::check_servo_speed() const {
  if (motion_ != kServoTarget && motion_ != kServoProgram) return;
  const double limit = 0.5 * neighbor->skin / update->dt;
  if (!(gains_.vmax < limit))
    fail("vmax " + number_text(gains_.vmax) + " is not below skin/(2 dt) = " + number_text(limit) +
         ": lower vmax or the time step, or raise the neighbor skin");
  if (!(gains_.approach < limit))
    fail("approach " + number_text(gains_.approach) + " is not below skin/(2 dt) = " + number_text(limit));
}

// The time step changed (timestep command between runs, fix timestep/critical
// during one): the servo law reads dt every step; only its speed limit depends on it.
void FixWallServo::reset_dt() { check_servo_speed(); }

void FixWallServo::check_wall_in_box() const {
  if (!std::isfinite(pos_))
    fail("the wall position is " + number_text(pos_) + " at step " + soilbag::StyleArgs(lmp, "Fix", kStyle, id).step_text() +
         (motion_ == kServoTarget || motion_ == kServoProgram
              ? " (the servo measured a non-finite force: a particle with a non-finite position or velocity "
                "touches the wall; fix check/finite names it)"
              : ""));
  const double lo = domain->boxlo[axis_], hi = domain->boxhi[axis_];
  if (pos_ < lo || pos_ > hi)
    fail("the wall at " + number_text(pos_) + " is outside the box [" + number_text(lo) + ", " + number_text(hi) +
         "] along " + "xyz"[axis_] + (update->whichflag ? " (runaway wall: check the motion, target and vmax)" : ""));
}

core::TimestepLimit FixWallServo::timestep_limit() {
  const double inertia_factor = domain->dimension == 2 ? 0.5 : 0.4;  // as fix nve/sphere
  struct { double dt; int tag; } mine = {INFINITY, 0}, all = {INFINITY, 0};
  for (int i = 0; i < atom->nlocal; ++i) {
    if (!(atom->mask[i] & groupbit)) continue;
    const double lim = core::wall_contact_timestep(law_[atom->type[i]], atom->rmass[i], inertia_factor);
    if (lim < mine.dt) mine = {lim, atom->tag[i]};
  }
  MPI_Allreduce(&mine, &all, 1, MPI_DOUBLE_INT, MPI_MINLOC, world);
  core::TimestepLimit result;
  if (all.tag > 0) result.consider(all.dt, "wall contact of atom ID " + std::to_string(all.tag));
  return result;
}

void FixWallServo::check_timestep() {
  // a scene-wide check (fix timestep/critical) covers this wall's springs with all others on the same particles
  for (int k = 0; k < modify->nfix; ++k)
    if (!std::strcmp(modify->fix[k]->style, soilbag::kSceneTimestepStyle)) return;
  const core::TimestepLimit lim = timestep_limit();
  if (!std::isfinite(lim.dt)) return;
  const double dt = update->dt;
  const core::TimestepVerdict verdict = core::judge_timestep(dt, lim.dt, 0.5);
  if (verdict == core::TimestepVerdict::kUnstable)
    fail("time step " + number_text(dt) + " is not below the stable limit " + number_text(lim.dt) + " of the " +
         lim.what + " (reduce the time step, or kn/kt of its type)");
  if (verdict == core::TimestepVerdict::kWarn && comm->me == 0) {
    const std::string text = std::string("Fix wall/servo ") + id + ": time step " + number_text(dt) +
                             " is above half the stable limit " + number_text(lim.dt) + " of the " + lim.what;
    soilbag::warning(lmp, FLERR, text);
  }
}

void FixWallServo::add_stiffness(std::vector<core::ParticleRows> &rows, double reach, int source,
                                 core::SpringCounts &counts) {
  double **x = atom->x;
  const double *radius = atom->radius, *rmass = atom->rmass;
  const int *mask = atom->mask, *type = atom->type;
  const core::SpringRef ref{core::SpringKind::kWall, source, 0};
  for (int i = 0; i < atom->nlocal; ++i) {
    if (!(mask[i] & groupbit) || !in_extent(x[i], reach)) continue;
    if (!(side_ * (x[i][axis_] - pos_) - radius[i] < reach)) continue;
    const core::WallContactLaw &law = law_[type[i]];
    const core::LinkBlocks k = core::link_blocks(law.kn, law.kt, radius[i], 0.0);
    const core::LinkBlocks c = core::link_blocks(core::wall_dashpot(law, rmass[i]), 0.0, radius[i], 0.0);
    rows[i].add(k, &c, false, core::kInfiniteMass, core::kInfiniteMass, ref);
    counts.add(core::SpringKind::kWall);
  }
}

double FixWallServo::stiffness_of(int i, double &kt) const {
  if (!(atom->mask[i] & groupbit)) {
    kt = 0.0;
    return 0.0;
  }
  const core::WallContactLaw &law = law_[atom->type[i]];
  kt = law.kt;
  return law.kn;
}

/* ---------------------------------------------------------------------- */

// The motion's equal-style variable now; a non-finite value stops the run
// (every rank evaluates it and gets the same value: a collective error).
double FixWallServo::evaluate_variable() {
  modify->clearstep_compute();
  const double v = input->variable->compute_equal(var_index_);
  modify->addstep_compute(update->ntimestep + 1);
  return soilbag::StyleArgs(lmp, "Fix", kStyle, id)
      .finite_variable(v, var_name_, std::string("motion '") + kMotionNames[motion_] + "'");
}

void FixWallServo::setup(int) {
  list_valid_ = false;
  step(true);
}

void FixWallServo::pre_neighbor() { list_valid_ = false; }  // atoms were exchanged and sorted

void FixWallServo::post_force(int) { step(false); }

void FixWallServo::step(bool in_setup) {
  const double dt = update->dt;
  const bool servo = motion_ == kServoTarget || motion_ == kServoProgram;
  // 1. move the wall
  if (motion_ == kVelocity) {
    vel_ = evaluate_variable();
    if (!in_setup) pos_ += vel_ * dt;
  } else if (motion_ == kPosition) {
    const double p = evaluate_variable();
    if (!in_setup) vel_ = (p - pos_) / dt;
    pos_ = p;
  } else if (servo && !in_setup) {
    pos_ += vel_ * dt;
  }
  if (motion_ == kVelocity || motion_ == kPosition) {
    if (std::fabs(vel_) * dt > 0.5 * neighbor->skin)
      fail("the wall moves " + number_text(std::fabs(vel_) * dt) + " per step, more than skin/2 = " +
           number_text(0.5 * neighbor->skin) + " (variable '" + var_name_ + "')");
  }
  check_wall_in_box();
  if (motion_ == kServoProgram && !in_setup) program_.advance(dt);

  // 2. contact forces
  compute_contacts(in_setup);

  // 3. servo decision
  if (servo) {
    reduce();
    if (motion_ == kServoTarget) {
      target_ = evaluate_variable();
    } else {
      if (!in_setup && program_.params().equilibrium()) {
        // equilibrium control: measure every eq_every steps, then let the program end a hold
        if (since_check_ >= 0.0) since_check_ += dt;
        const bool measured = update->ntimestep % program_.params().eq_every == 0;
        const bool met = measured && measure_equilibrium();
        const bool was_holding = program_.holding();
        core::LoadProgram::Segment hold{};
        double held = 0.0;
        if (was_holding) {
          hold = program_.segments()[program_.state().segment];
          held = program_.hold_time();
        }
        if (program_.conclude(measured, met) == core::LoadProgram::HoldEnd::kMaxTime)
          report_unsettled_hold(hold, held);
      }
      if (!in_setup) program_.observe(total_[kFn], dt);
      target_ = program_.target();
    }
    if (!(in_setup && vel_step_ == update->ntimestep)) {
      vel_ = side_ * core::servo_speed(total_[kFn], target_, total_[kKc], total_[kCc], dt, gains_);
      vel_step_ = update->ntimestep;
    }
  }
  // local output for dump local on the steps a dump is written
  if (in_setup || output->next_dump_any == update->ntimestep) fill_local_array();
}

// A particle of the group whose position is not finite (rank-local error).
void FixWallServo::non_finite_position(int i) const {
  double **x = atom->x;
  const soilbag::StyleArgs args(lmp, "Fix", kStyle, id);
  args.fail_one("atom ID " + std::to_string(atom->tag[i]) + " (type " + std::to_string(atom->type[i]) +
                ") has a non-finite position (" + number_text(x[i][0]) + ", " + number_text(x[i][1]) + ", " +
                number_text(x[i][2]) + ") at step " + args.step_text());
}

void FixWallServo::build_candidates() {
  // A particle can reach the wall before the next rebuild only if its gap is
  // below the particle travel since this build (at most skin: skin/2 before and
  // after it relative to the engine's last neighbour build) plus the wall
  // travel that triggers a rebuild (skin/2).
  const double reach = 1.5 * neighbor->skin;
  double **x = atom->x;
  const double *radius = atom->radius;
  const int *mask = atom->mask;
  candidates_.clear();
  for (int i = 0; i < atom->nlocal; ++i) {
    if (!(mask[i] & groupbit)) continue;
    if (has_extent_ && !in_extent(x[i], 0.0)) {
      // beside a footing (a wall of finite extent): a candidate when it could reach the footing's
      // corner or side face before the next rebuild (it may be on the far side of the base plane)
      const double dt = x[i][extent_axis_] < extent_lo_ ? extent_lo_ - x[i][extent_axis_]
                                                         : x[i][extent_axis_] - extent_hi_;
      const double d = std::max(0.0, side_ * (x[i][axis_] - pos_));
      if (!std::isfinite(dt + d)) non_finite_position(i);
      if (std::sqrt(dt * dt + d * d) - radius[i] < reach) candidates_.push_back(i);
      continue;
    }
    const double d = side_ * (x[i][axis_] - pos_);
    if (!(d > 0.0) && !std::isfinite(d)) non_finite_position(i);
    if (!(d > 0.0))
      soilbag::StyleArgs(lmp, "Fix", kStyle, id)
          .fail_one("atom ID " + std::to_string(atom->tag[i]) + " has its centre at " + number_text(x[i][axis_]) +
                    ", on the far side of the wall at " + number_text(pos_) + " (particles must be " +
                    (side_ > 0 ? "above" : "below") + " it)");
    if (d - radius[i] < reach) candidates_.push_back(i);
  }
  list_pos_ = pos_;
  list_valid_ = true;
}

// Applies one contact's force and torque to particle i, records it, and adds the wall's reaction
// to the sums: F along the axis (towards the particles' side) of what the particle exerts, the
// other components, and the contact's stiffness and dashpot along the axis.  For the plane
// (n = the wall normal) these are c.fn, -c.ft, kn and the dashpot exactly (the history has no
// normal component).
inline __attribute__((always_inline)) void FixWallServo::book_contact(int i, const double *n, const core::WallContactLaw &law,
                                const core::WallContactForce &c) {
  double **x = atom->x, **f = atom->f, **torque = atom->torque;
  const int ax = axis_;
  ContactRecord rec;
  rec.i = i;
  for (int k = 0; k < 3; ++k) {
    rec.f[k] = c.fn * n[k] + c.ft[k];
    rec.xc[k] = x[i][k] - c.lever * n[k];
    f[i][k] += rec.f[k];
    torque[i][k] += c.torque[k];
  }
  contacts_.push_back(rec);
  local_[kFn] += side_ * rec.f[ax];  // the particle pushes the wall by -rec.f
  for (int k = 0; k < 3; ++k)
    if (k != ax) local_[kFtx + k] -= rec.f[k];
  local_[kCount] += 1.0;
  local_[kKc] += law.kn * n[ax] * n[ax];
  local_[kCc] += core::wall_dashpot(law, atom->rmass[i]) * n[ax] * n[ax];
}

void FixWallServo::compute_contacts(bool in_setup) {
  if (!list_valid_ || std::fabs(pos_ - list_pos_) > 0.5 * neighbor->skin) build_candidates();
  for (int k = 0; k < kNumSums; ++k) local_[k] = 0.0;
  contacts_.clear();
  ++force_count_;

  double **x = atom->x, **v = atom->v, **omega = atom->omega;
  const double *radius = atom->radius, *rmass = atom->rmass;
  const int *type = atom->type;
  const double dt = update->dt;
  const bool update_history = !in_setup;
  const double *n = normal_;
  const int ax = axis_;
  core::WallContactForce c;
  for (const int i : candidates_) {
    if (has_extent_ && !in_extent(x[i], 0.0)) {
      footing_side_contact(i, in_setup, c);
      continue;
    }
    const double d = side_ * (x[i][ax] - pos_);
    if (!(d > 0.0) && !std::isfinite(d)) non_finite_position(i);
    if (!(d > 0.0))
      soilbag::StyleArgs(lmp, "Fix", kStyle, id)
          .fail_one("atom ID " + std::to_string(atom->tag[i]) + " passed through the wall at " + number_text(pos_) +
                    " (overlap larger than its radius: time step too large or stiffness too low)");
    if (d >= radius[i]) {
      shear_[i][0] = shear_[i][1] = shear_[i][2] = 0.0;
      continue;
    }
    double vrel[3] = {v[i][0], v[i][1], v[i][2]};
    vrel[ax] -= vel_;
    const core::WallContactLaw &law = law_[type[i]];
    const core::WallParticle p{d, radius[i], rmass[i], vrel, omega[i]};
    core::wall_contact(law, n, p, lever_rule_, dt, update_history, shear_[i], c);
    book_contact(i, n, law, c);
  }
}

// A particle beside a footing (keyword 'extent'): the footing is a rigid body, its base on the
// wall plane between lo and hi and its sides rising from the base's ends away from the particles.
// The nearest point of the body to the centre is the base's end (the corner) when the centre is on
// the particles' side of the base plane, else the side face at the same height; the contact acts
// along the line from that point to the centre.  The wall's force F is the component along its
// axis (towards the particles' side) of what the particle exerts on it (a side face's friction).
void FixWallServo::footing_side_contact(int i, bool in_setup, core::WallContactForce &c) {
  double **x = atom->x, **v = atom->v, **omega = atom->omega;
  const int ax = axis_, et = extent_axis_;
  const double edge = x[i][et] < extent_lo_ ? extent_lo_ : extent_hi_;
  const double dt = x[i][et] - edge;                       // from the edge to the centre, along the extent
  const double d = std::max(0.0, side_ * (x[i][ax] - pos_));  // height above the base plane (0 beside the body)
  const double dist = std::sqrt(dt * dt + d * d);
  if (!(dist < atom->radius[i])) {
    shear_[i][0] = shear_[i][1] = shear_[i][2] = 0.0;
    return;
  }
  if (!(dist > 0.0)) non_finite_position(i);
  double n[3] = {0.0, 0.0, 0.0};
  n[et] = dt / dist;
  n[ax] = side_ * d / dist;
  double vrel[3] = {v[i][0], v[i][1], v[i][2]};
  vrel[ax] -= vel_;
  const core::WallContactLaw &law = law_[atom->type[i]];
  const core::WallParticle p{dist, atom->radius[i], atom->rmass[i], vrel, omega[i]};
  core::wall_contact(law, n, p, lever_rule_, update->dt, !in_setup, shear_[i], c);
  book_contact(i, n, law, c);
}

void FixWallServo::reduce() {
  if (reduced_count_ == force_count_) return;
  MPI_Allreduce(local_, total_, kNumSums, MPI_DOUBLE, MPI_SUM, world);
  reduced_count_ = force_count_;
}

/* ---------------------------------------------------------------------- */

double FixWallServo::compute_vector(int n) {
  reduce();  // fixed and prescribed walls reduce only when an output asks
  switch (n) {
    case 0: return pos_;
    case 1: return vel_;
    case 2: return total_[kFn];
    case 3: return std::sqrt(total_[kFtx] * total_[kFtx] + total_[kFty] * total_[kFty] + total_[kFtz] * total_[kFtz]);
    case 4: return (motion_ == kServoTarget || motion_ == kServoProgram) ? target_ : 0.0;
    case 5: return total_[kFn] / area_;
    case 6: return total_[kCount];
    case 7: return motion_ == kServoProgram ? program_.cycle() : 0.0;
    case 8: return motion_ == kServoProgram ? static_cast<double>(program_.phase()) : 0.0;
    case 9: return motion_ == kServoProgram ? program_.progress() : 0.0;
    case 10: return total_[kKc];
    case 11: return eq_ratio_;
    case 12: return eq_speed_;
    case 13: return motion_ == kServoProgram ? program_.stage() : 0.0;
    case 14: return motion_ == kServoProgram && program_.holding() ? 1.0 : 0.0;
    case 15: return motion_ == kServoProgram ? program_.hold_time() : 0.0;
    case 16: return motion_ == kServoProgram ? program_.state().unsettled : 0.0;
    case 17: return motion_ == kServoProgram ? program_.state().settled : 0.0;
    default: return 0.0;
  }
}

// alpha, vmax or approach from its text, for the fix command and fix_modify.
void FixWallServo::set_gain(const char *key, const char *val) {
  const double v = soilbag::StyleArgs(lmp, "Fix", kStyle, id).number(val, key);
  if (!std::strcmp(key, "alpha")) {
    if (!core::servo_alpha_valid(v)) fail(std::string("alpha must be in (0,1], got ") + val);
    gains_.alpha = v;
    return;
  }
  if (!(v > 0.0)) fail(std::string(key) + " must be > 0, got " + val);
  if (!std::strcmp(key, "vmax")) {
    gains_.vmax = v;
    if (!approach_set_) gains_.approach = v;  // approach follows vmax unless it was set
  } else {
    gains_.approach = v;
    approach_set_ = true;
  }
}

int FixWallServo::modify_param(int narg, char **arg) {
  if (!is_gain(arg[0])) return 0;
  if (narg < 2) fail(std::string("fix_modify keyword '") + arg[0] + "' needs a value");
  if (motion_ != kServoTarget && motion_ != kServoProgram)
    fail(std::string("fix_modify keyword '") + arg[0] + "' needs a servo motion");
  set_gain(arg[0], arg[1]);
  return 2;
}

/* ---------------------------------------------------------------------- */

void FixWallServo::for_each_interaction(const std::function<void(const soilbag::Interaction &)> &visit) {
  double **x = atom->x;
  soilbag::Interaction it;
  it.kind = soilbag::InteractionKind::kWallContact;
  it.b = -1;
  for (const ContactRecord &rec : contacts_) {
    it.a = rec.i;
    for (int k = 0; k < 3; ++k) {
      it.xa[k] = x[rec.i][k];
      it.xb[k] = it.xc[k] = rec.xc[k];
      it.f[k] = rec.f[k];
    }
    visit(it);
  }
}

void FixWallServo::fill_local_array() {
  const int rows = static_cast<int>(contacts_.size());
  if (rows > local_max_) {
    local_max_ = rows;
    memory->destroy(local_array_);
    memory->create(local_array_, local_max_, kLocalColumns, "wall/servo:local");
  }
  int row = 0;
  for_each_interaction([&](const soilbag::Interaction &it) {
    double *out = local_array_[row++];
    out[0] = atom->tag[it.a];
    for (int k = 0; k < 3; ++k) {
      out[1 + k] = it.xa[k];
      out[4 + k] = it.xc[k];
      out[7 + k] = it.f[k];
    }
  });
  size_local_rows = rows;
  array_local = local_array_;
}

/* ----------------------------------------------------------------------
   restart: wall and controller state (global), tangential history (per atom)
------------------------------------------------------------------------- */

void FixWallServo::write_restart(FILE *fp) {
  if (comm->me != 0) return;
  const core::LoadProgram::State &s = program_.state();
  const std::vector<double> list = core::pack_record(
      core::RecordStyle::kWallServo, kRecordVersion,
      {static_cast<double>(axis_), side_, static_cast<double>(motion_), pos_, vel_, static_cast<double>(vel_step_),
       s.preloaded ? 1.0 : 0.0, s.settle, s.t, target_,
       // version 2: the equilibrium control (whether on, program and measurement state)
       program_.params().equilibrium() ? 1.0 : 0.0, static_cast<double>(s.segment), s.s,
       static_cast<double>(s.settled), static_cast<double>(s.unsettled), eq_ratio_, eq_speed_, check_pos_,
       since_check_});
  const int size = static_cast<int>(list.size() * sizeof(double));
  fwrite(&size, sizeof(int), 1, fp);
  fwrite(list.data(), sizeof(double), list.size(), fp);
}

// What continues: everything when axis, side and motion are those of the
// record; position and tangential histories when only the motion changed (a
// fixed wall's record holds nothing else); nothing when axis or side changed.
void FixWallServo::restart(char *buf) {
  std::vector<double> list;
  const std::string problem =
      core::unpack_record(buf, soilbag::restart_bytes(buf), core::RecordStyle::kWallServo, kRecordVersion, list);
  // a record of format version 1 (before the equilibrium control) is read as well
  bool v1 = false;
  if (!problem.empty()) {
    std::vector<double> old;
    if (core::unpack_record(buf, soilbag::restart_bytes(buf), core::RecordStyle::kWallServo, 1, old).empty()) {
      v1 = true;
      list = old;
    } else {
      std::string text = problem;
      const std::string reads = "this build reads version " + std::to_string(kRecordVersion);
      const size_t at = text.find(reads);
      if (at != std::string::npos) text.replace(at, reads.size(), "this build reads versions 1 and 2");
      fail("the restart file's record of this fix " + text);
    }
  }
  bool sound = list.size() == static_cast<size_t>(v1 ? kRestartSizeV1 : kRestartSize);
  for (size_t k = 0; sound && k < list.size(); ++k) sound = std::isfinite(list[k]);
  if (sound) {
    const double a = list[0], m = list[2];
    sound = (a == 0.0 || a == 1.0 || a == 2.0) && (list[1] == 1.0 || list[1] == -1.0) && m >= 0.0 &&
            m <= static_cast<double>(kServoProgram) && m == std::floor(m);
  }
  if (!sound)
    fail("the restart file's record of this fix holds " + std::to_string(list.size()) +
         " values that are not a wall's state (damaged)");
  const int axis = static_cast<int>(list[0]), motion = static_cast<int>(list[2]);
  const double side = list[1];
  if (axis != axis_ || side != side_) {
    discard_peratom_ = true;
    if (comm->me == 0) {
      const std::string text = std::string("Fix wall/servo ") + id + ": the restart file holds a wall normal to " +
                               "xyz"[axis] + " with the particles " + (side > 0 ? "above" : "below") +
                               " it, this fix a wall normal to " + "xyz"[axis_] + " with them " +
                               (side_ > 0 ? "above" : "below") + ": nothing is restored (the wall starts at " +
                               number_text(pos_) + " from its command, at rest, the load program from its start, " +
                               "no tangential contact history)";
      soilbag::warning(lmp, FLERR, text);
    }
    return;
  }
  if (motion_ == kFixed && motion == kFixed && list[3] != pos_ && comm->me == 0) {
    const std::string text = std::string("Fix wall/servo ") + id + ": the wall continues at the restart file's " +
                             "position " + number_text(list[3]) + ", not at its command's " + number_text(pos_);
    soilbag::warning(lmp, FLERR, text);
  }
  pos_ = list[3];
  if (motion != motion_) {
    if (motion != kFixed && comm->me == 0) {
      const std::string text = std::string("Fix wall/servo ") + id + ": the restart file holds a wall moved by '" +
                               kMotionNames[motion] + "', this fix has motion '" + kMotionNames[motion_] +
                               "': the position " + number_text(pos_) + " and the tangential contact histories " +
                               "continue; the wall's velocity, the servo's last target and the load program's " +
                               "state are reset";
      soilbag::warning(lmp, FLERR, text);
    }
    return;
  }
  vel_ = list[4];
  vel_step_ = static_cast<bigint>(list[5]);
  core::LoadProgram::State st;
  st.preloaded = list[6] != 0.0;
  st.settle = list[7];
  st.t = list[8];
  target_ = list[9];
  const bool eq_here = motion_ == kServoProgram && program_.params().equilibrium();
  const bool eq_there = !v1 && list[10] != 0.0;
  if (eq_here && eq_there) {
    const double nseg = static_cast<double>(program_.segments().size());
    if (!(list[11] >= 0.0 && list[11] <= nseg && list[11] == std::floor(list[11]) && list[12] >= 0.0 &&
          list[13] >= 0.0 && list[14] >= 0.0))
      fail("the restart file's record of this fix holds the equilibrium-controlled program at segment " +
           number_text(list[11]) + " of " + number_text(nseg) +
           ": not this program's (give the restarted wall the same program keywords)");
    st.segment = static_cast<int>(list[11]);
    st.s = list[12];
    st.settled = static_cast<int>(list[13]);
    st.unsettled = static_cast<int>(list[14]);
    program_.set_state(st);
  } else {
    program_.set_state(st);
    // a program with equilibrium control continues one without it (or an older
    // record): its segment is the one at the record's time with every hold at its
    // minimum time; a program without it continues on the record's time
    if (eq_here) {
      program_.set_time(st.t);
      if (comm->me == 0 && st.preloaded) {
        const std::string text = std::string("Fix wall/servo ") + id + ": the restart file's load program had no " +
                                 "equilibrium control (" + (v1 ? "a record of format version 1" : "its keywords") +
                                 "); this one continues at the record's time " + number_text(st.t) +
                                 " s since the cycles started, counted with every hold at its minimum time";
        soilbag::warning(lmp, FLERR, text);
      }
    }
  }
  if (!v1) {
    eq_ratio_ = list[15];
    eq_speed_ = list[16];
    check_pos_ = list[17];
    since_check_ = list[18];
  }
}

// The restart file held wall/servo state under other IDs only (a renamed or
// new wall): say what this wall starts from.
void FixWallServo::post_create() {
  if (recent_restart) return;
  const std::string other = soilbag::restart_style_under_id(lmp, this);
  const std::vector<std::string> ids = soilbag::restart_ids_of_style(lmp, style);
  if (comm->me != 0 || (ids.empty() && other.empty())) return;
  std::string text = std::string("Fix wall/servo ") + id + ": ";
  if (!other.empty())
    text += "the restart file holds the state of a fix " + other + " with this ID, not of a fix wall/servo; ";
  if (!ids.empty())
    text += "the restart file holds the state of fix wall/servo " + soilbag::quoted_list(ids) + ", none for '" +
            id + "'; ";
  text += "this wall starts from its command (at " + number_text(pos_) +
          ", at rest, the load program from its start, no tangential contact history; use the ID of the "
          "restart file's wall to continue it)";
  soilbag::warning(lmp, FLERR, text);
}

void FixWallServo::grow_arrays(int nmax) {
  memory->grow(shear_, nmax, 3, "wall/servo:shear");
  for (int i = nmax_; i < nmax; ++i) shear_[i][0] = shear_[i][1] = shear_[i][2] = 0.0;
  nmax_ = nmax;
}

void FixWallServo::copy_arrays(int i, int j, int) {
  for (int k = 0; k < 3; ++k) shear_[j][k] = shear_[i][k];
}

void FixWallServo::set_arrays(int i) { shear_[i][0] = shear_[i][1] = shear_[i][2] = 0.0; }

int FixWallServo::pack_exchange(int i, double *buf) {
  for (int k = 0; k < 3; ++k) buf[k] = shear_[i][k];
  return 3;
}

int FixWallServo::unpack_exchange(int nlocal, double *buf) {
  for (int k = 0; k < 3; ++k) shear_[nlocal][k] = buf[k];
  return 3;
}

// Per-atom record: [6, tag, shear x y z, checksum].
int FixWallServo::pack_restart(int i, double *buf) {
  for (int k = 0; k < 3; ++k) buf[2 + k] = shear_[i][k];
  return core::peratom_seal(buf, 3, core::RecordStyle::kWallServo, kPeratomVersion, static_cast<long>(atom->tag[i]));
}

void FixWallServo::unpack_restart(int nlocal, int nth) {
  double **extra = atom->extra;
  const int store = atom->nextra_store;
  const int m = core::peratom_offset(extra[nlocal], store, nth);
  const double *r = m + 6 <= store ? &extra[nlocal][m] : nullptr;
  const bool sound = core::peratom_sound(r, store - m, core::RecordStyle::kWallServo, kPeratomVersion, 3,
                                         static_cast<long>(atom->tag[nlocal]));
  if (!sound)
    soilbag::StyleArgs(lmp, "Fix", kStyle, id)
        .fail_one("the restart file's per-atom record of atom ID " + std::to_string(atom->tag[nlocal]) +
                  " is not a wall/servo record of format version " + std::to_string(kPeratomVersion) +
                  " for this atom (damaged or cut short, or written by an older version of the package)");
  for (int k = 0; k < 3; ++k) shear_[nlocal][k] = discard_peratom_ ? 0.0 : r[2 + k];
}

int FixWallServo::size_restart(int) { return 6; }

int FixWallServo::maxsize_restart() { return 6; }

double FixWallServo::memory_usage() {
  return 3.0 * nmax_ * sizeof(double) + candidates_.capacity() * sizeof(int) +
         contacts_.capacity() * sizeof(ContactRecord) + static_cast<double>(local_max_) * kLocalColumns * sizeof(double);
}

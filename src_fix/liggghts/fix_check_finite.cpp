/* fix check/finite: stops the run at the first non-finite value of the
   particles' state.

   Where it looks, and why there:
     end_of_step()         velocities and angular velocities of the step just
                           completed: a non-finite force or torque from any pair
                           style, fix or variable enters them in the step's
                           second half kick, so it is caught in the step it
                           appears (on every particle some fix integrates), at
                           the cost of 6 doubles per particle;
     pre_exchange()        positions, velocities, forces, angular velocities and
                           torques, on the steps the neighbor lists are rebuilt:
                           before a non-finite coordinate reaches the engine's
                           binning (whose index arithmetic it breaks), and the
                           forces of particles no fix integrates;
     setup_pre_exchange()  all of them, radii and masses before a run (values
                           set by commands between runs);
     setup()               the forces of the run's setup.
   The scan reads each per-atom array as one block (the engine allocates them
   contiguously) and tests the exponent bits of every double with integer
   operations, which the compiler vectorises; only when a value is non-finite
   does it look for the atom.  The error is rank-local (error->one through
   StyleArgs::fail_one, which also writes it to stderr and the log so that a
   message from any rank is seen): no collective per step.  */

#include "fix_check_finite.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "group.h"
#include "modify.h"
#include "restart_check.h"
#include "style_args.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {

const char *const kStyle = "check/finite";

// Bit 63 of the result is set if some value among n doubles is inf or nan:
// their exponent field is all ones, E, and E + 2^52 = 2^63 exactly, while every
// finite value's exponent field plus 2^52 stays below 2^63.
std::uint64_t non_finite_bits(const double *a, long n) {
  constexpr std::uint64_t kExp = 0x7ff0000000000000ull, kOne = 0x0010000000000000ull;
  std::uint64_t acc = 0;
  for (long k = 0; k < n; ++k) {
    std::uint64_t b;
    std::memcpy(&b, a + k, sizeof b);
    acc |= (b & kExp) + kOne;
  }
  return acc;
}

bool finite3(const double *v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

std::string vec(const double *v) {
  return "(" + soilbag::number_text(v[0]) + ", " + soilbag::number_text(v[1]) + ", " + soilbag::number_text(v[2]) + ")";
}

}  // namespace

/* ---------------------------------------------------------------------- */

FixCheckFinite::FixCheckFinite(LAMMPS *lmp, int narg, char **arg)
    : soilbag::StyleFix(lmp, narg, arg), all_atoms_(igroup == 0), spin_(atom->omega_flag && atom->torque_flag) {
  if (narg > 3)
    soilbag::StyleArgs(lmp, "Fix", kStyle, id)
        .fail(std::string("takes no arguments after the style name ('fix ID group check/finite'), got '") + arg[3] +
              "'");
  nevery = 1;
}

int FixCheckFinite::setmask() { return PRE_EXCHANGE | END_OF_STEP; }

// The package's state in the restart file being read (the engine keeps its fix
// records until the first run): remembered, and at the first run compared with
// the fixes then defined, so that state no fix continues is not lost silently
// (a fix of another ID or style says so itself when it is defined; this covers
// a fix that is not defined at all).
void FixCheckFinite::post_create() {
  for (const std::string &s : soilbag::stateful_styles())
    for (const std::string &rid : soilbag::restart_ids_of_style(lmp, s.c_str())) restart_records_.emplace_back(s, rid);
}

void FixCheckFinite::init() {
  if (restart_records_.empty()) return;
  std::string lost;
  for (const auto &r : restart_records_) {
    const int k = modify->find_fix(r.second.c_str());
    if (k >= 0 && r.first == modify->fix[k]->style) continue;
    lost += std::string(lost.empty() ? "" : ", ") + "fix " + r.first + " '" + r.second + "'";
  }
  restart_records_.clear();  // the engine dropped the records at this first run
  if (lost.empty() || comm->me != 0) return;
  const std::string text = std::string("Fix ") + kStyle + " " + id + ": the restart file holds the state of " + lost +
                           ", and no fix of that style and ID is defined at this first run: that state is not "
                           "continued (define the fix with the same ID before the first run to continue it)";
  soilbag::warning(lmp, FLERR, text);
}

void FixCheckFinite::setup_pre_exchange() {
  int what = kPosition | kVelocity | (spin_ ? kOmega : 0);
  if (atom->radius_flag) what |= kRadius;
  if (atom->rmass_flag) what |= kMass;
  check(what, "before the run (a value set between runs)");
}

void FixCheckFinite::setup(int) { check(kForce | (spin_ ? kTorque : 0), "in the forces of the run's setup"); }

void FixCheckFinite::pre_exchange() {
  check(kPosition | kVelocity | kForce | (spin_ ? kOmega | kTorque : 0), "before the neighbor lists are rebuilt");
}

// The report names every non-finite quantity of the atom found (force too).
void FixCheckFinite::end_of_step() { check(kVelocity | (spin_ ? kOmega : 0), "at the end of the step"); }

/* ---------------------------------------------------------------------- */

bool FixCheckFinite::any_non_finite(double **a, int nlocal) const {
  if (nlocal == 0) return false;
  if (all_atoms_ && a[nlocal - 1] == a[0] + 3 * (nlocal - 1))  // one contiguous block
    return non_finite_bits(a[0], 3L * nlocal) >> 63;
  const int *mask = atom->mask;
  for (int i = 0; i < nlocal; ++i)
    if ((mask[i] & groupbit) && (non_finite_bits(a[i], 3) >> 63)) return true;
  return false;
}

bool FixCheckFinite::any_non_finite(const double *a, int nlocal) const {
  if (all_atoms_) return non_finite_bits(a, nlocal) >> 63;
  const int *mask = atom->mask;
  for (int i = 0; i < nlocal; ++i)
    if ((mask[i] & groupbit) && (non_finite_bits(a + i, 1) >> 63)) return true;
  return false;
}

void FixCheckFinite::check(int what, const char *when) {
  const int nlocal = atom->nlocal;
  int bad = 0;
  if ((what & kPosition) && any_non_finite(atom->x, nlocal)) bad |= kPosition;
  if ((what & kVelocity) && any_non_finite(atom->v, nlocal)) bad |= kVelocity;
  if ((what & kForce) && any_non_finite(atom->f, nlocal)) bad |= kForce;
  if ((what & kOmega) && any_non_finite(atom->omega, nlocal)) bad |= kOmega;
  if ((what & kTorque) && any_non_finite(atom->torque, nlocal)) bad |= kTorque;
  if ((what & kRadius) && any_non_finite(atom->radius, nlocal)) bad |= kRadius;
  if ((what & kMass) && any_non_finite(atom->rmass, nlocal)) bad |= kMass;
  if (bad) report(what, when);
}

// The first atom (in this rank's order) with a non-finite value, all its state,
// and how many atoms of this rank are affected.
void FixCheckFinite::report(int what, const char *when) {
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  int first = -1, count = 0, first_bad = 0;
  const int all = kPosition | kVelocity | kForce | (spin_ ? kOmega | kTorque : 0) |
                  (what & (kRadius | kMass));  // name every non-finite quantity of the atoms
  for (int i = 0; i < nlocal; ++i) {
    if (!(mask[i] & groupbit)) continue;
    int b = 0;
    if ((all & kPosition) && !finite3(atom->x[i])) b |= kPosition;
    if ((all & kVelocity) && !finite3(atom->v[i])) b |= kVelocity;
    if ((all & kForce) && !finite3(atom->f[i])) b |= kForce;
    if ((all & kOmega) && !finite3(atom->omega[i])) b |= kOmega;
    if ((all & kTorque) && !finite3(atom->torque[i])) b |= kTorque;
    if ((all & kRadius) && !std::isfinite(atom->radius[i])) b |= kRadius;
    if ((all & kMass) && !std::isfinite(atom->rmass[i])) b |= kMass;
    if (!b) continue;
    if (first < 0) first = i, first_bad = b;
    ++count;
  }
  const soilbag::StyleArgs args(lmp, "Fix", kStyle, id);
  if (first < 0) args.fail_one(std::string("a non-finite value ") + when + " (internal error: no atom found)");
  const int i = first;
  static const char *const names[] = {"position", "velocity", "force", "angular velocity", "torque", "radius", "mass"};
  std::vector<const char *> parts;
  for (int k = 0; k < 7; ++k)
    if (first_bad & (1 << k)) parts.push_back(names[k]);
  std::string which;
  for (size_t k = 0; k < parts.size(); ++k)
    which += std::string(k == 0 ? "" : (k + 1 == parts.size() ? " and " : ", ")) + parts[k];
  std::string state = "position " + vec(atom->x[i]) + ", velocity " + vec(atom->v[i]) + ", force " + vec(atom->f[i]);
  if (spin_) state += ", angular velocity " + vec(atom->omega[i]) + ", torque " + vec(atom->torque[i]);
  if (atom->radius_flag) state += ", radius " + soilbag::number_text(atom->radius[i]);
  if (atom->rmass_flag) state += ", mass " + soilbag::number_text(atom->rmass[i]);
  args.fail_one("atom ID " + std::to_string(static_cast<long>(atom->tag[i])) + " (type " +
                std::to_string(atom->type[i]) + ") has a non-finite " + which + " at step " + args.step_text() +
                ", " + when + ": " + state +
                (count > 1 ? "; " + std::to_string(count - 1) + " more atom(s) of this rank too" : std::string()));
}

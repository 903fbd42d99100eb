/* fix timestep/critical: the scene's critical time step of velocity Verlet.

   Every particle of the group gets two Gershgorin rows (translation: its mass;
   rotation: its moment of inertia, as fix nve/sphere) to which every spring on
   it adds its block norms (core/timestep.h): the granular pair contacts
   (LIGGGHTS: `pair_style gran model hooke/stiffness`, LAMMPS: `pair_style
   granular` with model hooke; kn, kt per type pair, pair_contacts.h; the
   tangential spring acts at the contact point, so it couples translation and
   rotation),
   and whatever the package's styles report through soilbag::StiffnessSource
   (fix wall/servo: its plate contacts; fix bag/chain: the parallel bonds,
   translation and rotation).  Contacts count when their gap is below `reach`
   (default: the neighbor skin), so contacts that may form before the next
   neighbor list build are included.  The dashpots fill rows of the same
   structure; the limit is 4 / (gamma + sqrt(gamma^2 + 4 omega^2)) with both
   bounds at their maxima over the group.

   The estimate runs in setup_pre_force() (neighbor lists and ghosts are
   current, no force has been computed with the time step yet) and, with
   `every N`, at the end of every N-th step.  A new time step is applied the way
   the `timestep` command of later LAMMPS versions does it: the elapsed time is
   booked with the old one (update_time), then the pair style and every fix
   refresh what they derived from dt (reset_dt).  */

#include "fix_timestep_critical.h"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "force.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair.h"
#include "soilbag_interactions.h"
#include "style_args.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;
namespace core = soilbag::core;

// (inside LAMMPS_NS, so that fmt() below is found before the namespace fmt
// that LAMMPS' headers bring into the global scope)
namespace LAMMPS_NS {
namespace {

const char *const kStyle = "timestep/critical";
constexpr int kNumOutputs = 11;

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

// x rounded down to 3 significant digits: a time step that reads well and does
// not change with the summation order of the estimate (rank count).
double floor3(double x) {
  const double scale = std::pow(10.0, std::floor(std::log10(x)) - 2.0);
  return std::floor(x / scale * (1.0 + 1e-12)) * scale;
}

}  // namespace
}  // namespace LAMMPS_NS

/* ---------------------------------------------------------------------- */

FixTimestepCritical::FixTimestepCritical(LAMMPS *lmp, int narg, char **arg)
    : soilbag::StyleFix(lmp, narg, arg), fraction_(0.0), reset_(kEveryRun), set_once_(false), warn_(0.8), stop_(true), reach_(-1.0), every_(1000),
      have_pair_(false),
      dt_crit_(INFINITY), damping_factor_(1.0), atom_(0), partner_(0), dof_(0), kind_(0), warned_(false), reported_(false) {
  const soilbag::StyleArgs args(lmp, "Fix", kStyle, id);
  // one scene, one time step: a second fix would set or judge it by its own group
  for (int k = 0; k < modify->nfix; ++k)
    if (modify->fix[k] && modify->fix[k] != this && !std::strcmp(modify->fix[k]->style, kStyle))
      fail(std::string("fix timestep/critical ") + modify->fix[k]->id +
           " is already defined; one fix timestep/critical per scene (it covers every spring of its group: "
           "unfix the other, or give one fix the union of the groups)");
  if (!atom->radius_flag || !atom->rmass_flag)
    fail("needs per-atom radius and mass (atom_style granular or sphere)");
  bool warn_given = false, reset_given = false;
  int iarg = 3;
  while (iarg < narg) {
    const char *key = arg[iarg];
    auto value = [&](const char *what) {
      args.need(iarg, narg, 1, key, what);
      return arg[iarg + 1];
    };
    if (!std::strcmp(key, "fraction")) {
      const char *v = value("a fraction in (0,1)");
      fraction_ = args.number(v, "keyword 'fraction'");
      if (!(fraction_ > 0.0 && fraction_ < 1.0)) fail(std::string("keyword 'fraction' must be in (0,1), got ") + v);
    } else if (!std::strcmp(key, "every")) {
      const char *v = value("a number of steps");
      every_ = static_cast<int>(args.integer(v, "keyword 'every'", 0, soilbag::kMaxInt));
    } else if (!std::strcmp(key, "reset")) {
      const char *v = value("'run', 'once' or 'every'");
      if (!std::strcmp(v, "run")) reset_ = kEveryRun;
      else if (!std::strcmp(v, "once")) reset_ = kOnce;
      else if (!std::strcmp(v, "every")) reset_ = kEveryCheck;
      else fail(std::string("keyword 'reset' needs 'run', 'once' or 'every', got '") + v + "'");
      reset_given = true;
    } else if (!std::strcmp(key, "warn")) {
      const char *v = value("a fraction in (0,1]");
      warn_ = args.number(v, "keyword 'warn'");
      if (!(warn_ > 0.0 && warn_ <= 1.0)) fail(std::string("keyword 'warn' must be in (0,1], got ") + v);
      warn_given = true;
    } else if (!std::strcmp(key, "unstable")) {
      const char *v = value("'error' or 'warn'");
      if (!std::strcmp(v, "error")) stop_ = true;
      else if (!std::strcmp(v, "warn")) stop_ = false;
      else fail(std::string("keyword 'unstable' needs 'error' or 'warn', got '") + v + "'");
    } else if (!std::strcmp(key, "reach")) {
      const char *v = value("a distance or 'skin'");
      if (!std::strcmp(v, "skin")) {
        reach_ = -1.0;
      } else {
        reach_ = args.number(v, "keyword 'reach'");
        if (!(reach_ >= 0.0)) fail(std::string("keyword 'reach' must be >= 0 or 'skin', got ") + v);
      }
    } else {
      fail(std::string("unknown keyword '") + key + "'");
    }
    iarg += 2;
  }
  if (reset_given && !(fraction_ > 0.0)) fail("keyword 'reset' needs 'fraction' (the time step it sets)");
  if (reset_ == kEveryCheck && every_ == 0)
    fail("keyword 'reset every' needs 'every' > 0 (the steps at which it resets the time step)");
  if (fraction_ > 0.0 && !(fraction_ < warn_))
    fail("keyword 'fraction' " + fmt(fraction_) + " is not below the warning fraction " + fmt(warn_) +
         (warn_given ? "" : " (default)") + ": lower 'fraction' or raise 'warn'");
  if (every_ > 0) nevery = every_;

  scalar_flag = 1;
  vector_flag = 1;
  size_vector = kNumOutputs;
  global_freq = 1;
  extscalar = 0;
  extvector = 0;
}

int FixTimestepCritical::setmask() {
  int mask = PRE_FORCE;  // for setup_pre_force(); pre_force() itself does nothing
  if (every_ > 0) mask |= END_OF_STEP;
  return mask;
}

void FixTimestepCritical::fail(const std::string &msg) const { soilbag::StyleArgs(lmp, "Fix", kStyle, id).fail(msg); }

void FixTimestepCritical::report(const std::string &text) const {
  if (comm->me != 0) return;
  const std::string line = "Fix " + std::string(kStyle) + " " + id + ": " + text + "\n";
  if (screen) fputs(line.c_str(), screen);
  if (logfile) fputs(line.c_str(), logfile);
}

double FixTimestepCritical::reach() const { return reach_ < 0.0 ? neighbor->skin : reach_; }

/* ---------------------------------------------------------------------- */

// The pair style's contact law per type pair, and the springs this fix cannot see.
void FixTimestepCritical::init() {
  if (std::strncmp(update->integrate_style, "respa", 5) == 0) fail("run_style respa is not supported");
  if (reach_ > neighbor->skin)
    fail("keyword 'reach' " + fmt(reach_) + " is larger than the neighbor skin " + fmt(neighbor->skin) +
         ": the neighbor list does not hold pairs that far apart (raise the skin or lower 'reach')");
  have_pair_ = false;
  if (force->pair) {
    std::vector<std::string> ignored;
    law_ = soilbag::read_pair_contact_law(lmp, soilbag::StyleArgs(lmp, "Fix", kStyle, id), ignored);
    if (comm->me == 0)
      for (const std::string &what : ignored)
        soilbag::warning(lmp, FLERR, "Fix timestep/critical " + std::string(id) + ": " + what +
                                     " are not included in the estimate");
    have_pair_ = true;
  }
  if (comm->me == 0) {
    std::string missed;
    for (int k = 0; k < modify->nfix; ++k)
      if (!std::strncmp(modify->fix[k]->style, "wall/gran", 9))
        missed += std::string(missed.empty() ? "" : ", ") + "fix " + modify->fix[k]->style + " " + modify->fix[k]->id;
    if (force->bond) missed += std::string(missed.empty() ? "" : ", ") + "bond_style " + force->bond_style;
    if (!missed.empty())
      soilbag::warning(lmp, FLERR, "Fix timestep/critical " + std::string(id) + ": the springs of " + missed +
                                   " are not included in the estimate");
  }
  int bad = 0, any = 0;
  for (int i = 0; i < atom->nlocal; ++i)
    if ((atom->mask[i] & groupbit) && !(atom->radius[i] > 0.0 && atom->rmass[i] > 0.0 &&
                                        std::isfinite(atom->radius[i]) && std::isfinite(atom->rmass[i])))
      bad = 1;
  MPI_Allreduce(&bad, &any, 1, MPI_INT, MPI_MAX, world);
  if (any) fail("every particle of the group needs radius > 0 and mass > 0");
}

/* ---------------------------------------------------------------------- */

void FixTimestepCritical::setup_pre_force(int) {
  warned_ = false;
  estimate();
  judge_and_set(true);
}

void FixTimestepCritical::end_of_step() {
  estimate();
  judge_and_set(false);
}

// Pair contacts within reach, from the pair style's neighbor list (a half list
// with newton off: a pair of two owned atoms appears once, a pair with a ghost
// on both ranks, each adding its owned atom's rows).
void FixTimestepCritical::add_pair_contacts(std::vector<core::ParticleRows> &rows, double reach,
                                            core::SpringCounts &counts) {
  NeighList *list = force->pair->list;
  if (!list) return;
  double **x = atom->x;
  const double *radius = atom->radius, *rmass = atom->rmass;
  const int *type = atom->type;
  const auto *tag = atom->tag;
  const int nlocal = atom->nlocal;
  const double c = domain->dimension == 2 ? 0.5 : 0.4;
  for (int ii = 0; ii < list->inum; ++ii) {
    const int i = list->ilist[ii];
    const int *jlist = list->firstneigh[i];
    for (int jj = 0; jj < list->numneigh[i]; ++jj) {
      const int j = jlist[jj] & NEIGHMASK;
      const double dx = x[j][0] - x[i][0], dy = x[j][1] - x[i][1], dz = x[j][2] - x[i][2];
      const double gap = std::sqrt(dx * dx + dy * dy + dz * dz) - radius[i] - radius[j];
      if (!(gap < reach)) continue;
      const soilbag::PairLawEntry &law = law_.of(type[i], type[j]);
      const double kn = law.kn, kt = law.kt;
      if (!(kn > 0.0 || kt > 0.0)) continue;
      const double mi = rmass[i], mj = rmass[j], meff = mi * mj / (mi + mj);
      const double cn = law.normal_dashpot(meff), ct = law.tangential_dashpot(meff);
      // the contact point lies within the overlap: lever arms at most the radii
      const core::LinkBlocks k = core::link_blocks(kn, kt, radius[i], radius[j]);
      const core::LinkBlocks d = core::link_blocks(cn, ct, radius[i], radius[j]);
      const double ii_ = c * mi * radius[i] * radius[i], ij_ = c * mj * radius[j] * radius[j];
      rows[i].add(k, &d, false, mj, ij_, {core::SpringKind::kContact, -1, static_cast<long>(tag[j])});
      if (j < nlocal) rows[j].add(k, &d, true, mi, ii_, {core::SpringKind::kContact, -1, static_cast<long>(tag[i])});
      if (j < nlocal || tag[i] < tag[j]) counts.add(core::SpringKind::kContact);
    }
  }
}

std::string FixTimestepCritical::label(int i, bool rotation, const core::SpringRef &ref) const {
  std::string s = std::string(rotation ? "the rotation" : "the translation") + " of atom ID " +
                  std::to_string(static_cast<long>(atom->tag[i])) + " (type " + std::to_string(atom->type[i]) + ")";
  const std::string source = ref.source >= 0 && ref.source < modify->nfix
                                 ? std::string("fix ") + modify->fix[ref.source]->style + " " + modify->fix[ref.source]->id
                                 : std::string();
  switch (ref.kind) {
    case core::SpringKind::kContact:
      s += ", largest spring: its pair contact with atom ID " + std::to_string(ref.partner);
      break;
    case core::SpringKind::kWall:
      s += ", largest spring: its contact with the wall of " + source;
      break;
    case core::SpringKind::kBond:
      s += ", largest spring: its bond to atom ID " + std::to_string(ref.partner) + " (" + source + ")";
      break;
    default:
      break;
  }
  return s;
}

// One estimate over the group, reduced over all ranks; the rank owning the row
// that sets the limit writes the label and broadcasts it.
void FixTimestepCritical::estimate() {
  const int nlocal = atom->nlocal;
  const double *radius = atom->radius, *rmass = atom->rmass;
  const double c = domain->dimension == 2 ? 0.5 : 0.4;
  std::vector<core::ParticleRows> rows;
  rows.reserve(nlocal);
  for (int i = 0; i < nlocal; ++i) rows.emplace_back(rmass[i], c * rmass[i] * radius[i] * radius[i]);
  const double r = reach();
  core::SpringCounts counts;
  if (have_pair_) add_pair_contacts(rows, r, counts);
  for (int k = 0; k < modify->nfix; ++k)
    if (auto *src = dynamic_cast<soilbag::StiffnessSource *>(modify->fix[k])) src->add_stiffness(rows, r, k, counts);

  struct {
    double value;
    int rank;
  } mine{0.0, comm->me}, top{0.0, 0};
  int index = -1;
  bool rotation = false;
  double gamma = 0.0;
  const int *mask = atom->mask;
  for (int i = 0; i < nlocal; ++i) {
    if (!(mask[i] & groupbit)) continue;
    const core::ParticleRows &p = rows[i];
    if (p.ku.sum > mine.value) mine.value = p.ku.sum, index = i, rotation = false;
    if (p.kth.sum > mine.value) mine.value = p.kth.sum, index = i, rotation = true;
    gamma = std::max({gamma, p.cu.sum, p.cth.sum});
  }
  MPI_Allreduce(&mine, &top, 1, MPI_DOUBLE_INT, MPI_MAXLOC, world);
  double gamma_all = 0.0;
  MPI_Allreduce(&gamma, &gamma_all, 1, MPI_DOUBLE, MPI_MAX, world);
  MPI_Allreduce(counts.n, springs_.n, 4, MPI_LONG, MPI_SUM, world);

  dt_crit_ = core::damped_verlet_limit(top.value, gamma_all);
  damping_factor_ = std::isfinite(dt_crit_) ? dt_crit_ / core::verlet_limit(top.value) : 1.0;
  // what sets it: [atom ID, dof, kind, partner] and the label, from the owner of that row
  double info[4] = {0.0, 0.0, 0.0, 0.0};
  std::string text;
  if (comm->me == top.rank && index >= 0) {
    const core::ParticleRows &p = rows[index];
    const core::SpringRef &ref = rotation ? p.ref_th : p.ref_u;
    info[0] = static_cast<double>(atom->tag[index]);
    info[1] = rotation ? 2.0 : 1.0;
    info[2] = static_cast<double>(ref.kind);
    info[3] = static_cast<double>(ref.partner);
    text = label(index, rotation, ref);
  }
  MPI_Bcast(info, 4, MPI_DOUBLE, top.rank, world);
  int length = static_cast<int>(text.size());
  MPI_Bcast(&length, 1, MPI_INT, top.rank, world);
  text.resize(length);
  MPI_Bcast(&text[0], length, MPI_CHAR, top.rank, world);
  atom_ = static_cast<long>(info[0]);
  dof_ = static_cast<int>(info[1]);
  kind_ = static_cast<int>(info[2]);
  partner_ = static_cast<long>(info[3]);
  what_ = text;
}

void FixTimestepCritical::set_timestep(double dt) {
  update->update_time();  // book the elapsed time with the old step
  update->dt = dt;
  if (force->pair) force->pair->reset_dt();
  for (int k = 0; k < modify->nfix; ++k) modify->fix[k]->reset_dt();
}

void FixTimestepCritical::judge_and_set(bool in_setup) {
  const std::string counted = std::to_string(springs_.of(core::SpringKind::kContact)) + " pair contacts, " +
                              std::to_string(springs_.of(core::SpringKind::kWall)) + " wall contacts and " +
                              std::to_string(springs_.of(core::SpringKind::kBond)) + " bonds within reach " +
                              fmt(reach()) + " m";
  if (!std::isfinite(dt_crit_)) {
    if (in_setup) report("no spring acts on the group (" + counted + "): time step left at " + fmt(update->dt) + " s");
    return;
  }
  const double before = update->dt;
  const bool reset = reset_ == kEveryCheck || (in_setup && (reset_ == kEveryRun || !set_once_));
  if (fraction_ > 0.0 && reset) {
    const double dt = floor3(fraction_ * dt_crit_);
    if (dt != update->dt) set_timestep(dt);
    set_once_ = true;
  }
  const double dt = update->dt;
  const std::string limit = "critical time step " + fmt(dt_crit_) + " s, set by " + what_ + "; damping factor " +
                            fmt(damping_factor_);
  if (in_setup && (!reported_ || dt != before))
    report(limit + "; " + counted + "; time step " + fmt(dt) + " s = " + fmt(dt / dt_crit_) + " of it" +
           (dt != before ? " (set by 'fraction " + fmt(fraction_) + "')" : ""));
  reported_ = true;
  const core::TimestepVerdict v = core::judge_timestep(dt, dt_crit_, warn_);
  if (v == core::TimestepVerdict::kUnstable) {
    const std::string msg = "the time step " + fmt(dt) + " s is at or above the stable limit: " + limit +
                            " (step " + std::to_string(static_cast<long>(update->ntimestep)) +
                            "); reduce the time step or use 'fraction'";
    if (stop_) fail(msg);
    if (!warned_ && comm->me == 0) soilbag::warning(lmp, FLERR, "Fix timestep/critical " + std::string(id) + ": " + msg);
    warned_ = true;
  } else if (v == core::TimestepVerdict::kWarn && !warned_) {
    if (comm->me == 0)
      soilbag::warning(lmp, FLERR, "Fix timestep/critical " + std::string(id) + ": the time step " + fmt(dt) +
                                   " s is above " + fmt(warn_) + " of the " + limit + " (step " +
                                   std::to_string(static_cast<long>(update->ntimestep)) + ")");
    warned_ = true;
  }
}

/* ---------------------------------------------------------------------- */

double FixTimestepCritical::compute_scalar() { return std::isfinite(dt_crit_) ? dt_crit_ : 0.0; }

double FixTimestepCritical::compute_vector(int n) {
  const bool known = std::isfinite(dt_crit_);
  switch (n) {
    case 0: return known ? dt_crit_ : 0.0;
    case 1: return update->dt;
    case 2: return known ? update->dt / dt_crit_ : 0.0;
    case 3: return static_cast<double>(atom_);
    case 4: return dof_;
    case 5: return kind_;
    case 6: return static_cast<double>(partner_);
    case 7: return damping_factor_;
    case 8: return static_cast<double>(springs_.of(core::SpringKind::kContact));
    case 9: return static_cast<double>(springs_.of(core::SpringKind::kWall));
    case 10: return static_cast<double>(springs_.of(core::SpringKind::kBond));
    default: return 0.0;
  }
}

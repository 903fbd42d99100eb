/* fix energy/balance: energy terms of a granular scene for an energy balance.

   Per step (pre_force, before the pair style runs, from the same positions,
   velocities and contact histories it will use): the energy each touching pair
   contact of `pair_style gran model hooke/stiffness tangential history` will
   dissipate in this step's force evaluation, by the law's own rules
   (src_fix/core/contact_energy.h).  Per step (end_of_step): the work the listed
   walls (fix wall/servo) do on the particles, by the trapezoidal rule over the
   wall's travel.  On the steps an output asks (compute_vector): kinetic
   energies, the contacts' and walls' elastic energies, the contact count and
   the mean elastic normal force of the contacts.

   A pair of two owned atoms is in this rank's half neighbour list once; with
   newton off a pair with a ghost atom is in the lists of both owners, which
   compute it from identical data: each books half of it. */

#include "fix_energy_balance.h"

#include <mpi.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_property_global.h"
#include "fix_wall_servo.h"
#include "force.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "pair_gran.h"
#include "restart_check.h"
#include "restart_record.h"
#include "style_args.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;
namespace core = soilbag::core;

namespace {
const char *const kStyle = "energy/balance";
constexpr int kVectorSize = 11;
constexpr int kRecordVersion = 1;  // restart record: the accumulated terms, the walls they were booked for

// 32-bit FNV-1a hash of the wall IDs in order (identifies the walls whose work a record holds).
double walls_hash(const std::vector<std::string> &ids) {
  std::uint32_t h = 2166136261u;
  for (const std::string &id : ids)
    for (size_t k = 0; k <= id.size(); ++k) {  // with the terminating zero: ("ab","c") != ("a","bc")
      h ^= static_cast<unsigned char>(id.c_str()[k]);
      h *= 16777619u;
    }
  return static_cast<double>(h);
}
}  // namespace

FixEnergyBalance::FixEnergyBalance(LAMMPS *lmp, int narg, char **arg)
    : soilbag::StyleFix(lmp, narg, arg), ntypes_(0), per_mass_damping_(true), state_step_(-1), state_count_(-1),
      force_count_(0) {
  for (double &a : acc_) a = 0.0;
  for (double &s : state_) s = 0.0;
  const soilbag::StyleArgs args(lmp, "Fix", kStyle, id);
  int iarg = 3;
  while (iarg < narg) {
    if (!std::strcmp(arg[iarg], "wall")) {
      args.need(iarg, narg, 1, "wall", "the ID of a fix wall/servo");
      for (const std::string &w : wall_ids_)
        if (w == arg[iarg + 1])
          fail(std::string("keyword 'wall': fix '") + arg[iarg + 1] + "' is given twice (its work would be booked twice)");
      wall_ids_.push_back(arg[iarg + 1]);
      iarg += 2;
    } else {
      fail(std::string("unknown keyword '") + arg[iarg] + "'");
    }
  }
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag)
    fail("needs per-atom radius, mass and omega (atom_style granular or sphere)");
  if (force->newton_pair) fail("needs newton off (the granular decks' setting)");

  vector_flag = 1;
  size_vector = kVectorSize;
  global_freq = 1;
  extvector = -1;
  extlist = new int[kVectorSize];
  for (int k = 0; k < kVectorSize; ++k) extlist[k] = 1;
  extlist[8] = 0;  // the mean normal force
  restart_global = 1;
}

FixEnergyBalance::~FixEnergyBalance() { delete[] extlist; }

int FixEnergyBalance::setmask() { return PRE_FORCE | END_OF_STEP; }

void FixEnergyBalance::fail(const std::string &msg) const { soilbag::StyleArgs(lmp, "Fix", kStyle, id).fail(msg); }

/* ---------------------------------------------------------------------- */

void FixEnergyBalance::init() {
  if (std::strncmp(update->integrate_style, "respa", 5) == 0) fail("run_style respa is not supported");
  read_contact_law();
  walls_.clear();
  const int me_index = modify->find_fix(id);
  for (const std::string &w : wall_ids_) {
    const int k = modify->find_fix(w.c_str());
    if (k < 0) fail("keyword 'wall': no fix with ID '" + w + "'");
    auto *wall = dynamic_cast<FixWallServo *>(modify->fix[k]);
    if (!wall)
      fail("keyword 'wall': fix '" + w + "' is a fix " + modify->fix[k]->style + ", not a fix wall/servo");
    // its setup() must have found the wall's contacts of the run's first force evaluation
    if (k > me_index) fail("keyword 'wall': fix '" + w + "' is defined after this fix; define it before");
    walls_.push_back(wall);
    if (comm->me == 0) {
      for (int t = 1; t <= atom->ntypes; ++t) {
        const core::WallContactLaw &wl = wall->contact_law(t);
        if (wl.beta > 0.0 || (wl.kt > 0.0 && wl.mu > 0.0)) {
          const std::string text = std::string("Fix ") + kStyle + " " + id + ": wall '" + w +
                                   "' damps or has friction for atom type " + std::to_string(t) +
                                   "; what it dissipates is not booked (the balance misses it)";
          soilbag::warning(lmp, FLERR, text);
          break;
        }
      }
    }
  }
  wall_pos_.assign(walls_.size(), 0.0);
  wall_force_.assign(walls_.size(), 0.0);
}

// The pair style's law per type pair: kn, kt, gamman, gammat, coefficientFriction
// (fix property/global ... peratomtypepair), as hooke/stiffness reads them.
void FixEnergyBalance::read_contact_law() {
  auto *pg = force->pair ? dynamic_cast<PairGran *>(force->pair) : nullptr;
  if (!pg) fail("needs pair_style gran (model hooke/stiffness tangential history)");
  if (!pg->contact_match("normal", "hooke/stiffness") || !pg->contact_match("tangential", "history"))
    fail("knows pair_style gran model hooke/stiffness tangential history only");
  if (!pg->contact_match("rolling_friction", "off") || !pg->contact_match("cohesion", "off"))
    fail("knows pair_style gran without rolling friction and cohesion only");
  if (pg->dnum_pair() != 3)
    fail("the pair style's contact history holds " + std::to_string(pg->dnum_pair()) +
         " values; the fix knows the tangential spring alone (3 values)");
  ntypes_ = atom->ntypes;
  per_mass_damping_ = !modify->find_fix_property("gamman_abs", "property/global", "peratomtypepair", ntypes_,
                                                 ntypes_, kStyle, false);
  auto table = [&](const char *name, bool required) {
    std::vector<double> out((ntypes_ + 1) * (ntypes_ + 1), 0.0);
    auto *p = dynamic_cast<FixPropertyGlobal *>(
        modify->find_fix_property(name, "property/global", "peratomtypepair", ntypes_, ntypes_, kStyle, false));
    if (!p) {
      if (required)
        fail(std::string("needs 'fix property/global ") + name + " peratomtypepair " + std::to_string(ntypes_) +
             " ...' (the pair style's table), not found");
      return out;
    }
    for (int i = 1; i <= ntypes_; ++i)
      for (int j = 1; j <= ntypes_; ++j) {
        const double v = p->compute_array(i - 1, j - 1);
        if (!(std::isfinite(v) && v >= 0.0))
          fail(std::string("fix property/global ") + name + " holds " + soilbag::number_text(v) + " for types " +
               std::to_string(i) + "-" + std::to_string(j) + " (must be a finite number >= 0)");
        out[i * (ntypes_ + 1) + j] = v;
      }
    return out;
  };
  const std::vector<double> kn = table("kn", true), kt = table("kt", true),
                            mu = table("coefficientFriction", true);
  gn_ = table(per_mass_damping_ ? "gamman" : "gamman_abs", true);
  gt_ = table(per_mass_damping_ ? "gammat" : "gammat_abs", true);
  law_.assign(kn.size(), core::LinearContactLaw());
  for (size_t k = 0; k < kn.size(); ++k) {
    law_[k].kn = kn[k] / force->nktv2p;
    law_[k].kt = kt[k] / force->nktv2p;
    law_[k].mu = mu[k];
  }
}

/* ---------------------------------------------------------------------- */

// The sum, over this rank's contacts of wall w, of the force on the particle
// along the wall's axis (the axis of each contact: from the contact point on the
// plane to the particle's centre).
double FixEnergyBalance::wall_axis_force(int w) const {
  double sum = 0.0;
  walls_[w]->for_each_interaction([&](const soilbag::Interaction &it) {
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (std::fabs(it.xa[k] - it.xc[k]) > std::fabs(it.xa[axis] - it.xc[axis])) axis = k;
    sum += it.f[axis];
  });
  return sum;
}

void FixEnergyBalance::setup(int) {
  ++force_count_;
  for (size_t w = 0; w < walls_.size(); ++w) {
    wall_pos_[w] = walls_[w]->compute_vector(0);
    wall_force_[w] = wall_axis_force(static_cast<int>(w));
  }
}

void FixEnergyBalance::end_of_step() {
  for (size_t w = 0; w < walls_.size(); ++w) {
    const double pos = walls_[w]->compute_vector(0);
    const double f = wall_axis_force(static_cast<int>(w));
    acc_[kWallWork] += 0.5 * (wall_force_[w] + f) * (pos - wall_pos_[w]);
    wall_pos_[w] = pos;
    wall_force_[w] = f;
  }
}

// The touching pairs of the pair style's half neighbour list, with their contact history.
template <class F>
void FixEnergyBalance::for_each_touching_pair(F f) const {
  NeighList *list = force->pair->list;
  NeighList *hist = force->pair->listgranhistory;
  if (!list || !hist) return;
  const int dnum = static_cast<PairGran *>(force->pair)->dnum();
  double **x = atom->x;
  const double *radius = atom->radius;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  for (int ii = 0; ii < list->inum; ++ii) {
    const int i = list->ilist[ii];
    if (!(mask[i] & groupbit)) continue;
    const int *jlist = list->firstneigh[i];
    double *allhist = hist->firstdouble[i];
    for (int jj = 0; jj < list->numneigh[i]; ++jj) {
      const int j = jlist[jj] & NEIGHMASK;
      if (!(mask[j] & groupbit)) continue;
      const double d[3] = {x[i][0] - x[j][0], x[i][1] - x[j][1], x[i][2] - x[j][2]};
      const double rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      const double radsum = radius[i] + radius[j];
      if (!(rsq < radsum * radsum)) continue;
      f(i, j, d, rsq, radsum, &allhist[dnum * jj], j < nlocal ? 1.0 : 0.5);
    }
  }
}

// What this step's pair evaluation will dissipate: the same inputs, the same law.
void FixEnergyBalance::pre_force(int) {
  ++force_count_;
  double **v = atom->v, **omega = atom->omega;
  const double *radius = atom->radius, *rmass = atom->rmass;
  const int *type = atom->type;
  const double dt = update->dt;
  double viscous = 0.0, tangential = 0.0;
  for_each_touching_pair([&](int i, int j, const double *d, double rsq, double radsum, double *history, double w) {
    const double r = std::sqrt(rsq), rinv = 1.0 / r;
    const double en[3] = {d[0] * rinv, d[1] * rinv, d[2] * rinv};
    const double delta = radsum - r;
    // relative velocity at the contact point (LIGGGHTS' default surface model)
    const double vr[3] = {v[i][0] - v[j][0], v[i][1] - v[j][1], v[i][2] - v[j][2]};
    const double vn = vr[0] * en[0] + vr[1] * en[1] + vr[2] * en[2];
    const double cri = radius[i] - 0.5 * delta, crj = radius[j] - 0.5 * delta;
    double wr[3];
    for (int k = 0; k < 3; ++k) wr[k] = (cri * omega[i][k] + crj * omega[j][k]) * rinv;
    const double vt[3] = {vr[0] - vn * en[0] - (d[2] * wr[1] - d[1] * wr[2]),
                          vr[1] - vn * en[1] - (d[0] * wr[2] - d[2] * wr[0]),
                          vr[2] - vn * en[2] - (d[1] * wr[0] - d[0] * wr[1])};
    const int ti = type[i], tj = type[j];
    core::LinearContactLaw l = law(ti, tj);
    const double meff = rmass[i] * rmass[j] / (rmass[i] + rmass[j]);
    const double g = per_mass_damping_ ? meff : 1.0;
    l.cn = g * gn_[ti * (ntypes_ + 1) + tj];
    l.ct = g * gt_[ti * (ntypes_ + 1) + tj];
    const core::ContactStepEnergy e = core::linear_contact_step(l, delta, vn, vt, en, history, dt, true);
    viscous += w * e.viscous;
    tangential += w * e.tangential;
  });
  acc_[kViscous] += viscous;
  acc_[kTangential] += tangential;
}

/* ---------------------------------------------------------------------- */

void FixEnergyBalance::evaluate_state() {
  double local[kNumState] = {0.0};
  double **v = atom->v, **omega = atom->omega;
  const double *radius = atom->radius, *rmass = atom->rmass;
  const int *type = atom->type, *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double inertia = domain->dimension == 2 ? 0.5 : 0.4;
  for (int i = 0; i < nlocal; ++i) {
    if (!(mask[i] & groupbit)) continue;
    local[kKinTrans] += 0.5 * rmass[i] * (v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]);
    local[kKinRot] += 0.5 * inertia * rmass[i] * radius[i] * radius[i] *
                      (omega[i][0] * omega[i][0] + omega[i][1] * omega[i][1] + omega[i][2] * omega[i][2]);
  }
  for_each_touching_pair([&](int i, int j, const double *, double rsq, double radsum, double *history, double w) {
    const double delta = radsum - std::sqrt(rsq);
    const core::LinearContactLaw &l = law(type[i], type[j]);
    local[kPairElastic] += w * core::contact_elastic_energy(l, delta, history);
    local[kContacts] += w;
    local[kMeanFn] += w * l.kn * delta;  // summed here, divided below
  });
  for (size_t wi = 0; wi < walls_.size(); ++wi) {
    FixWallServo *wall = walls_[wi];
    const double pos = wall->compute_vector(0);
    wall->for_each_interaction([&](const soilbag::Interaction &it) {
      int axis = 0;
      for (int k = 1; k < 3; ++k)
        if (std::fabs(it.xa[k] - it.xc[k]) > std::fabs(it.xa[axis] - it.xc[axis])) axis = k;
      const core::WallContactLaw &wl = wall->contact_law(type[it.a]);
      const double delta = radius[it.a] - std::fabs(it.xa[axis] - pos);
      double e = delta > 0.0 ? 0.5 * wl.kn * delta * delta : 0.0;
      if (wl.kt > 0.0) {
        double ft2 = 0.0;
        for (int k = 0; k < 3; ++k)
          if (k != axis) ft2 += it.f[k] * it.f[k];
        e += 0.5 * ft2 / wl.kt;
      }
      local[kWallElastic] += e;
    });
  }
  MPI_Allreduce(local, state_, kNumState, MPI_DOUBLE, MPI_SUM, world);
  state_[kMeanFn] = state_[kContacts] > 0.0 ? state_[kMeanFn] / state_[kContacts] : 0.0;
  state_step_ = update->ntimestep;
  state_count_ = force_count_;
}

// 1 E_kin translation, 2 E_kin rotation, 3 pair elastic, 4 wall elastic,
// 5 pair viscous dissipation, 6 pair tangential dissipation, 7 wall work,
// 8 pair contacts, 9 mean elastic normal force, 10 total kinetic, 11 total elastic
double FixEnergyBalance::compute_vector(int n) {
  if (n >= 4 && n <= 6) {
    double total[kNumAcc];
    MPI_Allreduce(acc_, total, kNumAcc, MPI_DOUBLE, MPI_SUM, world);
    return total[n - 4];
  }
  if (!(state_step_ == update->ntimestep && state_count_ == force_count_)) evaluate_state();
  switch (n) {
    case 0: return state_[kKinTrans];
    case 1: return state_[kKinRot];
    case 2: return state_[kPairElastic];
    case 3: return state_[kWallElastic];
    case 7: return state_[kContacts];
    case 8: return state_[kMeanFn];
    case 9: return state_[kKinTrans] + state_[kKinRot];
    case 10: return state_[kPairElastic] + state_[kWallElastic];
    default: return 0.0;
  }
}

// Restart: the accumulated terms, and the walls the work was booked for.  Rank
// 0 carries the restored totals.
void FixEnergyBalance::write_restart(FILE *fp) {
  double total[kNumAcc];
  MPI_Allreduce(acc_, total, kNumAcc, MPI_DOUBLE, MPI_SUM, world);
  if (comm->me == 0) {
    std::vector<double> payload(total, total + kNumAcc);
    payload.push_back(static_cast<double>(wall_ids_.size()));
    payload.push_back(walls_hash(wall_ids_));
    const std::vector<double> list = core::pack_record(core::RecordStyle::kEnergyBalance, kRecordVersion, payload);
    const int size = static_cast<int>(list.size() * sizeof(double));
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list.data(), sizeof(double), list.size(), fp);
  }
}

void FixEnergyBalance::restart(char *buf) {
  std::vector<double> list;
  const std::string problem = core::unpack_record(buf, soilbag::restart_bytes(buf), core::RecordStyle::kEnergyBalance,
                                                  kRecordVersion, list);
  if (!problem.empty()) fail("the restart file's record of this fix " + problem);
  bool sound = list.size() == kNumAcc + 2;
  for (size_t k = 0; sound && k < list.size(); ++k) sound = std::isfinite(list[k]);
  if (!sound)
    fail("the restart file's record of this fix holds " + std::to_string(list.size()) +
         " values that are not the accumulated energy terms (damaged)");
  for (int k = 0; k < kNumAcc; ++k) acc_[k] = comm->me == 0 ? list[k] : 0.0;
  if (list[kNumAcc] != static_cast<double>(wall_ids_.size()) || list[kNumAcc + 1] != walls_hash(wall_ids_)) {
    acc_[kWallWork] = 0.0;
    if (comm->me == 0) {
      const std::string text = std::string("Fix ") + kStyle + " " + id + ": the restart file's wall work was " +
                               "booked for other walls than this fix's; the wall work (f_" + id +
                               "[7]) counts from zero, the dissipation terms continue";
      soilbag::warning(lmp, FLERR, text);
    }
  }
}

// The restart file held the terms of this style under other IDs only.
void FixEnergyBalance::post_create() {
  if (recent_restart) return;
  const std::string other = soilbag::restart_style_under_id(lmp, this);
  const std::vector<std::string> ids = soilbag::restart_ids_of_style(lmp, style);
  if (comm->me != 0 || (ids.empty() && other.empty())) return;
  std::string text = std::string("Fix ") + kStyle + " " + id + ": ";
  if (!other.empty())
    text += "the restart file holds the state of a fix " + other + " with this ID, not of a fix energy/balance; ";
  if (!ids.empty())
    text += "the restart file holds the accumulated terms of fix energy/balance " + soilbag::quoted_list(ids) +
            ", none for '" + id + "'; ";
  text += "the dissipation and wall work terms of f_" + std::string(id) +
          " count from zero (use the same fix ID to continue them)";
  soilbag::warning(lmp, FLERR, text);
}

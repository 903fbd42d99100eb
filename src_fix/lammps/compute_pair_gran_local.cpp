// compute pair/gran/local for LAMMPS (compute_pair_gran_local.h).
//
// The pairs: those of the pair style's half neighbour list whose atoms are
// both in the group and touch (|x_i - x_j| < r_i + r_j); with newton off a pair
// of an owned and a ghost atom is on both ranks' lists, and only the rank of
// the atom with the larger ID keeps it (LIGGGHTS' rule), so every contact is
// one row in the whole run.  The forces are those of Pair::single() at the
// compute's step (soilbag::PairContactPass), i.e. from the current positions,
// velocities and contact history.

#include "compute_pair_gran_local.h"

#include <cmath>
#include <cstring>
#include <string>

#include "atom.h"
#include "domain.h"
#include "force.h"
#include "pair.h"
#include "neigh_list.h"
#include "pair_contacts.h"
#include "style_args.h"
#include "update.h"

using namespace LAMMPS_NS;

namespace {

constexpr const char *kStyle = "pair/gran/local";

class Receiver : public soilbag::PairContactReceiver {
 public:
  explicit Receiver(ComputePairGranLocalLammps *c) : c_(c) {}
  void add_pair_contact(int i, int j, double fx, double fy, double fz) override { c_->add(i, j, fx, fy, fz); }

 private:
  ComputePairGranLocalLammps *c_;
};

}  // namespace

ComputePairGranLocalLammps::ComputePairGranLocalLammps(LAMMPS *lmp, int narg, char **arg) : Compute(lmp, narg, arg) {
  const soilbag::StyleArgs args(lmp, "Compute", kStyle, id);
  if (narg < 4)
    args.fail("needs at least one keyword (pos, vel, id, force, contactArea, delta); LIGGGHTS' default of all "
              "columns is not offered");
  for (int iarg = 3; iarg < narg; ++iarg) {
    const char *k = arg[iarg];
    if (!std::strcmp(k, "pos")) pos_ = true;
    else if (!std::strcmp(k, "vel")) vel_ = true;
    else if (!std::strcmp(k, "id")) ids_ = true;
    else if (!std::strcmp(k, "force")) force_ = true;
    else if (!std::strcmp(k, "contactArea")) area_ = true;
    else if (!std::strcmp(k, "delta")) delta_ = true;
    else if (!std::strcmp(k, "force_normal") || !std::strcmp(k, "force_tangential") || !std::strcmp(k, "torque") ||
             !std::strcmp(k, "history") || !std::strcmp(k, "heatFlux"))
      args.fail(std::string("keyword '") + k + "' of LIGGGHTS' compute pair/gran/local is not in the LAMMPS build "
                "(offered: pos, vel, id, force, contactArea, delta)");
    else
      args.fail(std::string("unknown keyword '") + k + "'");
  }
  if (!atom->radius_flag) args.fail("needs atoms with a radius (atom_style sphere)");
  ncols_ = 6 * pos_ + 6 * vel_ + 3 * ids_ + 3 * force_ + area_ + delta_;
  local_flag = 1;
  size_local_rows = 0;
  size_local_cols = ncols_;
}

ComputePairGranLocalLammps::~ComputePairGranLocalLammps() = default;

void ComputePairGranLocalLammps::init() {
  const soilbag::StyleArgs args(lmp, "Compute", kStyle, id);
  if (!force->pair) args.fail("needs a granular pair style (pair_style granular), found none");
  if (!pass_ || !pass_->current()) pass_ = soilbag::PairContactPass::create(lmp, args, id);
}

void ComputePairGranLocalLammps::add(int i, int j, double fx, double fy, double fz) {
  const int *mask = atom->mask;
  if (!(mask[i] & groupbit) || !(mask[j] & groupbit)) return;
  const tagint *tag = atom->tag;
  if (force->newton_pair == 0 && j >= atom->nlocal && tag[i] <= tag[j]) return;
  double **x = atom->x, **v = atom->v;
  const double *radius = atom->radius;
  const double d[3] = {x[i][0] - x[j][0], x[i][1] - x[j][1], x[i][2] - x[j][2]};
  const double rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  const double r = std::sqrt(rsq);
  if (pos_) {
    double xi[3] = {x[i][0], x[i][1], x[i][2]}, xj[3] = {x[j][0], x[j][1], x[j][2]};
    domain->remap(xi);
    domain->remap(xj);
    rows_.insert(rows_.end(), {xi[0], xi[1], xi[2], xj[0], xj[1], xj[2]});
  }
  if (vel_) rows_.insert(rows_.end(), {v[i][0], v[i][1], v[i][2], v[j][0], v[j][1], v[j][2]});
  if (ids_) {
    // a ghost j across a periodic boundary sits away from its owned image by a box length
    bool periodic = false;
    if (j >= atom->nlocal) {
      double xj[3] = {x[j][0], x[j][1], x[j][2]};
      domain->remap(xj);
      for (int k = 0; k < 3; ++k) periodic = periodic || xj[k] != x[j][k];
    }
    rows_.insert(rows_.end(), {static_cast<double>(tag[i]), static_cast<double>(tag[j]), periodic ? 1.0 : 0.0});
  }
  if (force_) rows_.insert(rows_.end(), {fx, fy, fz});
  if (area_) {
    const double ri = radius[i], rj = radius[j];
    rows_.push_back(-M_PI / 4 * ((r - ri - rj) * (r + ri - rj) * (r - ri + rj) * (r + ri + rj)) / rsq);
  }
  if (delta_) rows_.push_back(radius[i] + radius[j] - r);
}

void ComputePairGranLocalLammps::compute_local() {
  invoked_local = update->ntimestep;
  const soilbag::StyleArgs args(lmp, "Compute", kStyle, id);
  if (!pass_ || !pass_->current())
    args.fail_one("the pair style changed since the run's setup (define the compute after the pair style)");
  rows_.clear();
  NeighList *list = pass_->list();
  Receiver receiver(this);
  if (list) pass_->run(list->ilist, list->inum, &receiver);
  size_local_rows = ncols_ ? static_cast<int>(rows_.size() / ncols_) : 0;
  // LAMMPS reads a local array through array_local (one pointer per row)
  row_ptrs_.resize(size_local_rows);
  for (int k = 0; k < size_local_rows; ++k) row_ptrs_[k] = rows_.data() + static_cast<size_t>(k) * ncols_;
  array_local = size_local_rows ? row_ptrs_.data() : nullptr;
}

double ComputePairGranLocalLammps::memory_usage() {
  return static_cast<double>(rows_.capacity() * sizeof(double) + row_ptrs_.capacity() * sizeof(double *));
}

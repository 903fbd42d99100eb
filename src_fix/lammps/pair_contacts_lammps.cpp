// The granular pair style's contacts and contact law in LAMMPS
// (src_fix/liggghts/pair_contacts.h).  Compiled into the LAMMPS build only.
//
// Only the library's public headers are installed (no pair_granular.h, no
// fix_neigh_history.h), so both come through the public Pair interface:
//
// Contacts.  Pair::single() of the GRANULAR package's pair styles computes one
// pair's force from the current positions, velocities and stored contact
// history without changing it: the force on i is fforce * (x_i - x_j) plus the
// tangential force in svector[0..2] (pair granular, gran/hooke,
// gran/hooke/history, gran/hertz/history).  Called from a fix's post_force()
// it repeats what the step's compute() applied (tests/styles: the forces equal
// the engine's per-atom stress to round-off).  The pass loops over the pair's
// own half neighbour list, in its order, so single() finds each pair's history
// at once.
//
// Law.  pair_style granular writes its coefficients in its restart record
// (Pair::write_restart, public): per type pair i <= j the flag setflag, the
// models (normal, damping, tangential, rolling, twisting, limit_damping) and
// the coefficients (normal 4, tangential 3, rolling 3, twisting 3, cutoff).
// That layout is LAMMPS 29 Sep 2021's (Debian 12's 20220106 packages); the
// reader checks the record's length against it and refuses anything else.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "atom.h"
#include "force.h"
#include "neigh_list.h"
#include "pair.h"
#include "pair_contacts.h"
#include "style_args.h"

using namespace LAMMPS_NS;

namespace soilbag {
namespace {

// pair granular's enumerations in LAMMPS 29 Sep 2021 (pair_granular.cpp)
enum { kHooke = 0, kHertz, kHertzMaterial, kDmt, kJkr };
enum { kVelocity = 0, kMassVelocity, kViscoelastic, kTsuji };
enum { kTangentialNoHistory = 0, kTangentialHistory };
const char *const kNormalNames[] = {"hooke", "hertz", "hertz/material", "dmt", "jkr"};
const char *const kDampingNames[] = {"velocity", "mass_velocity", "viscoelastic", "tsuji"};

// Pair styles whose single() gives the contact force as fforce * dx + svector[0..2].
bool granular_single(const char *style) {
  static const char *const known[] = {"granular", "gran/hooke", "gran/hooke/history", "gran/hertz/history"};
  for (const char *k : known)
    if (style && !std::strcmp(style, k)) return true;
  return false;
}

class LammpsPairContactPass : public PairContactPass {
 public:
  LammpsPairContactPass(LAMMPS *lmp, Pair *pair) : lmp_(lmp), pair_(pair) {}

  bool current() const override { return lmp_->force->pair == pair_; }
  NeighList *list() const override { return pair_->list; }

  void run(int *ilist, int inum, PairContactReceiver *receiver) override {
    NeighList *list = pair_->list;
    Atom *atom = lmp_->atom;
    double **x = atom->x;
    const double *radius = atom->radius;
    const int *type = atom->type;
    const double *special_lj = lmp_->force->special_lj;
    for (int ii = 0; ii < inum; ++ii) {
      const int i = ilist[ii];
      const int *jlist = list->firstneigh[i];
      const int jnum = list->numneigh[i];
      for (int jj = 0; jj < jnum; ++jj) {
        const double factor_lj = special_lj[(jlist[jj] >> SBBITS) & 3];
        const int j = jlist[jj] & NEIGHMASK;
        if (factor_lj == 0.0) continue;  // as the pair's compute()
        const double d[3] = {x[i][0] - x[j][0], x[i][1] - x[j][1], x[i][2] - x[j][2]};
        const double rsq = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        const double radsum = radius[i] + radius[j];
        if (!(rsq < radsum * radsum)) continue;
        double fforce = 0.0;
        pair_->single(i, j, type[i], type[j], rsq, 1.0, factor_lj, fforce);
        const double *fs = pair_->svector;
        receiver->add_pair_contact(i, j, fforce * d[0] + fs[0], fforce * d[1] + fs[1], fforce * d[2] + fs[2]);
      }
    }
  }

 private:
  LAMMPS *lmp_;
  Pair *pair_;
};

}  // namespace

std::unique_ptr<PairContactPass> PairContactPass::create(LAMMPS *lmp, const StyleArgs &args, const std::string &) {
  Pair *pair = lmp->force->pair;
  const char *style = lmp->force->pair_style;
  if (!pair || !granular_single(style) || !pair->single_enable || !pair->svector || pair->single_extra < 3)
    args.fail(std::string("'pair yes' needs a granular pair style (pair_style granular, gran/hooke, "
                          "gran/hooke/history or gran/hertz/history), found '") +
              (style ? style : "none") + "'; use 'pair no' to count only walls and bonds");
  return std::unique_ptr<PairContactPass>(new LammpsPairContactPass(lmp, pair));
}

PairContactLaw read_pair_contact_law(LAMMPS *lmp, const StyleArgs &args, std::vector<std::string> &ignored) {
  Pair *pair = lmp->force->pair;
  const char *style = lmp->force->pair_style;
  if (!style || std::strcmp(style, "granular") != 0)
    args.fail(std::string("pair style '") + (style ? style : "none") +
              "' is not supported: the package's styles know pair_style granular (normal model hooke) only");
  const int ntypes = lmp->atom->ntypes;
  // the pair style's own restart record (every rank writes its copy)
  char *buf = nullptr;
  size_t len = 0;
  FILE *mem = open_memstream(&buf, &len);
  if (!mem) args.fail("cannot read pair granular's coefficients (no memory stream)");
  pair->write_restart(mem);
  std::fclose(mem);
  std::string record(buf ? buf : "", len);
  std::free(buf);

  constexpr size_t kModels = 6, kCoeffs = 14;  // per set type pair: 6 ints, 14 doubles
  constexpr size_t kSetPair = sizeof(int) + kModels * sizeof(int) + kCoeffs * sizeof(double);
  // length check first: the layout is that of LAMMPS 29 Sep 2021
  size_t expected = 0, at = 0;
  bool layout = true;
  for (int i = 1; i <= ntypes && layout; ++i)
    for (int j = i; j <= ntypes && layout; ++j) {
      int set = 0;
      if (at + sizeof(int) > record.size()) { layout = false; break; }
      std::memcpy(&set, record.data() + at, sizeof(int));
      if (set != 0 && set != 1) { layout = false; break; }
      const size_t n = set ? kSetPair : sizeof(int);
      at += n;
      expected += n;
    }
  if (!layout || expected != record.size())
    args.fail("cannot read pair granular's coefficients: its restart record (" + std::to_string(record.size()) +
              " bytes for " + std::to_string(ntypes) + " atom types) does not have the layout of LAMMPS 29 Sep 2021 "
              "(this LAMMPS is '" + std::string(lmp->version) + "'; docs/lammps.md)");

  PairContactLaw law;
  law.ntypes = ntypes;
  law.table.assign((ntypes + 1) * (ntypes + 1), PairLawEntry());
  at = 0;
  bool roll = false, twist = false;
  for (int i = 1; i <= ntypes; ++i)
    for (int j = i; j <= ntypes; ++j) {
      int set = 0, model[kModels];
      double c[kCoeffs];
      std::memcpy(&set, record.data() + at, sizeof(int));
      at += sizeof(int);
      const std::string pair_name = "types " + std::to_string(i) + "-" + std::to_string(j);
      if (!set)
        args.fail("pair granular: no pair_coeff for " + pair_name +
                  " (mixed coefficients are not read: give a pair_coeff line for every type pair)");
      std::memcpy(model, record.data() + at, sizeof model);
      at += sizeof model;
      std::memcpy(c, record.data() + at, sizeof c);
      at += sizeof c;
      const int normal = model[0], damping = model[1], tangential = model[2];
      if (normal != kHooke)
        args.fail("pair granular: the normal model of " + pair_name + " is '" +
                  (normal >= 0 && normal <= kJkr ? kNormalNames[normal] : "unknown") +
                  "'; the package's styles know the linear spring 'hooke' only");
      if (damping != kVelocity && damping != kMassVelocity)
        args.fail("pair granular: the damping model of " + pair_name + " is '" +
                  (damping >= 0 && damping <= kTsuji ? kDampingNames[damping] : "unknown") +
                  "' (pair granular's default is viscoelastic); the package's styles know the linear dashpots "
                  "'damping mass_velocity' (LIGGGHTS hooke/stiffness's gamman) and 'damping velocity' only");
      if (tangential != kTangentialNoHistory && tangential != kTangentialHistory)
        args.fail("pair granular: the tangential model of " + pair_name +
                  " is a Mindlin model; the package's styles know 'linear_nohistory' and 'linear_history' only");
      roll = roll || model[3] != 0;
      twist = twist || model[4] != 0;
      PairLawEntry e;
      e.kn = c[0];
      e.gn = c[1];
      e.kt = tangential == kTangentialHistory ? c[4] : 0.0;
      e.gt = c[5] * c[1];  // x_gamma_t: the tangential dashpot as a ratio of the normal one
      e.x_gt = c[5];
      e.mu = c[6];
      e.per_mass = damping == kMassVelocity;
      e.limit_damping = model[5] != 0;
      for (double v : {e.kn, e.gn, e.kt, e.gt, e.mu})
        if (!(std::isfinite(v) && v >= 0.0))
          args.fail("pair granular: the coefficients of " + pair_name + " hold " + number_text(v) +
                    " (must be finite numbers >= 0)");
      law.table[i * (ntypes + 1) + j] = law.table[j * (ntypes + 1) + i] = e;
    }
  if (roll) ignored.push_back("the rolling model's springs");
  if (twist) ignored.push_back("the twisting model's springs");
  return law;
}

}  // namespace soilbag

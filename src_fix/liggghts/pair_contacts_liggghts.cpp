// The granular pair style's contacts and contact law in LIGGGHTS 3.8
// (pair_contacts.h): pair_style gran.  Compiled into the LIGGGHTS build only.
//
// Contacts.  LIGGGHTS 3.8's granular pair style keeps no per-contact forces.
// Its `compute pair/gran/local` mechanism re-runs the pair's force loop
// without applying forces or updating the contact history
// (PairGran::compute_pgl) and hands every contact to a registered
// ComputePairGranLocal through the virtual add_pair().  The pass registers its
// own small ComputePairGranLocal subclass (PairContactSink) just for the
// duration of one pass (the pair accepts one such receiver; a user's own
// compute pair/gran/local is unregistered meanwhile and restored).
//
// Law.  pair_style gran model hooke/stiffness reads kn, kt, gamman, gammat,
// coefficientFriction from `fix property/global ... peratomtypepair` tables
// (gamman_abs, gammat_abs with absolute_damping on).

#include <cctype>
#include <cmath>
#include <string>

#include "atom.h"
#include "compute_pair_gran_local.h"
#include "fix_property_global.h"
#include "force.h"
#include "modify.h"
#include "neigh_list.h"
#include "pair_contacts.h"
#include "pair_gran.h"
#include "style_args.h"
#include "update.h"

using namespace LAMMPS_NS;

namespace LAMMPS_NS {

// Receives the contacts of PairGran::compute_pgl() for one pass.
class PairContactSink : public ComputePairGranLocal {
 public:
  PairContactSink(LAMMPS *lmp, int &iarg, int narg, char **arg) : ComputePairGranLocal(lmp, iarg, narg, arg) {}
  void add_pair(int i, int j, double fx, double fy, double fz, double, double, double, double *,
                const double *) override {
    receiver_->add_pair_contact(i, j, fx, fy, fz);
  }
  void pair_finalize() override {}
  soilbag::PairContactReceiver *receiver_ = nullptr;
};

}  // namespace LAMMPS_NS

namespace soilbag {
namespace {

class LiggghtsPairContactPass : public PairContactPass {
 public:
  LiggghtsPairContactPass(LAMMPS *lmp, PairGran *pair, const std::string &owner_id) : lmp_(lmp), pair_(pair) {
    // The base class refuses to be created after the first run (a check for
    // its neighbour-list request, which the sink never makes): create it as
    // if at step 0.
    std::string sid = owner_id + "_pair_contacts";
    for (char &c : sid)
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    char *cargs[3] = {const_cast<char *>(sid.c_str()), const_cast<char *>("all"),
                      const_cast<char *>("pair/gran/local")};
    int carg = 3;
    const bigint step = lmp->update->ntimestep;
    lmp->update->ntimestep = 0;
    sink_.reset(new PairContactSink(lmp, carg, 3, cargs));
    lmp->update->ntimestep = step;
  }

  bool current() const override { return lmp_->force->pair == pair_; }
  NeighList *list() const override { return pair_->list; }

  void run(int *ilist, int inum, PairContactReceiver *receiver) override {
    NeighList *list = pair_->list;
    int *const all = list->ilist;
    const int all_inum = list->inum;
    ComputePairGranLocal *theirs = pair_->cpl();
    if (theirs) pair_->unregister_compute_pair_local(theirs);
    int dnum = 0;
    sink_->receiver_ = receiver;
    pair_->register_compute_pair_local(sink_.get(), dnum);
    const int evflag = pair_->evflag, vflag_fdotr = pair_->vflag_fdotr;
    list->ilist = ilist;
    list->inum = inum;
    pair_->compute_pgl(0, 0);
    list->ilist = all;
    list->inum = all_inum;
    pair_->evflag = evflag;
    pair_->vflag_fdotr = vflag_fdotr;
    pair_->unregister_compute_pair_local(sink_.get());
    if (theirs) pair_->register_compute_pair_local(theirs, dnum);
  }

 private:
  LAMMPS *lmp_;
  PairGran *pair_;
  std::unique_ptr<PairContactSink> sink_;
};

}  // namespace

std::unique_ptr<PairContactPass> PairContactPass::create(LAMMPS *lmp, const StyleArgs &args,
                                                         const std::string &owner_id) {
  auto *pair = lmp->force->pair ? dynamic_cast<PairGran *>(lmp->force->pair) : nullptr;
  if (!pair)
    args.fail(std::string("'pair yes' needs pair_style gran, found '") +
              (lmp->force->pair_style ? lmp->force->pair_style : "none") +
              "'; use 'pair no' to count only walls and bonds");
  return std::unique_ptr<PairContactPass>(new LiggghtsPairContactPass(lmp, pair, owner_id));
}

PairContactLaw read_pair_contact_law(LAMMPS *lmp, const StyleArgs &args, std::vector<std::string> &ignored) {
  PairGran *pg = dynamic_cast<PairGran *>(lmp->force->pair);
  if (!pg)
    args.fail(std::string("pair style '") + lmp->force->pair_style +
              "' is not supported: the package's styles know the granular pair styles (pair_style gran) only");
  if (!pg->contact_match("normal", "hooke/stiffness"))
    args.fail("pair_style gran: only 'model hooke/stiffness' is supported (linear springs kn, kt per type pair)");
  const bool tangential_spring = pg->contact_match("tangential", "history");
  if (!pg->contact_match("rolling_friction", "off")) ignored.push_back("the rolling friction model's springs");
  if (!pg->contact_match("cohesion", "off")) ignored.push_back("the cohesion model's forces");
  PairContactLaw law;
  const int ntypes = lmp->atom->ntypes;
  law.ntypes = ntypes;
  law.table.assign((ntypes + 1) * (ntypes + 1), PairLawEntry());
  Modify *modify = lmp->modify;
  // absolute dashpots when the deck defines them (pair_style gran ... absolute_damping on)
  const bool absolute = modify->find_fix_property("gamman_abs", "property/global", "peratomtypepair", ntypes, ntypes,
                                                  "timestep/critical", false) != nullptr;
  const std::string gn = absolute ? "gamman_abs" : "gamman", gt = absolute ? "gammat_abs" : "gammat";
  auto table = [&](const std::string &name, bool required, double PairLawEntry::*slot) {
    Fix *f = modify->find_fix_property(name.c_str(), "property/global", "peratomtypepair", ntypes, ntypes,
                                       "timestep/critical", false);
    auto *p = dynamic_cast<FixPropertyGlobal *>(f);
    if (!p) {
      if (required)
        args.fail("pair_style gran model hooke/stiffness needs 'fix property/global " + name + " peratomtypepair " +
                  std::to_string(ntypes) + " ...', not found");
      return;
    }
    for (int i = 1; i <= ntypes; ++i)
      for (int j = 1; j <= ntypes; ++j) {
        const double v = p->compute_array(i - 1, j - 1);
        if (!(std::isfinite(v) && v >= 0.0))
          args.fail("fix property/global " + name + " holds " + number_text(v) + " for types " + std::to_string(i) +
                    "-" + std::to_string(j) + " (must be a finite number >= 0)");
        law.table[i * (ntypes + 1) + j].*slot = v;
      }
  };
  table("kn", true, &PairLawEntry::kn);
  table("kt", tangential_spring, &PairLawEntry::kt);
  table(gn, false, &PairLawEntry::gn);
  table(gt, false, &PairLawEntry::gt);
  table("coefficientFriction", false, &PairLawEntry::mu);
  for (PairLawEntry &e : law.table) {
    if (!tangential_spring) e.kt = 0.0;
    e.kn /= lmp->force->nktv2p;
    e.kt /= lmp->force->nktv2p;
    e.per_mass = !absolute;
  }
  return law;
}

}  // namespace soilbag

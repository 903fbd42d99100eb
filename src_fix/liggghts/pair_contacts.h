// The granular pair style's contacts and contact law, for the styles that
// measure them (fix stress/region: the force of every contact) or check them
// (fix timestep/critical: the springs and dashpots of every type pair).
//
// One interface, one implementation per engine, because the engines keep
// both differently:
//   LIGGGHTS 3.8  pair_contacts_liggghts.cpp (this folder): the pair style's
//                 own contact pass (PairGran::compute_pgl, the mechanism of
//                 compute pair/gran/local) and the law's fix property/global
//                 tables (pair_style gran model hooke/stiffness);
//   LAMMPS        src_fix/lammps/pair_contacts_lammps.cpp: Pair::single() over
//                 the pair style's neighbour list, and the law from pair
//                 granular's own restart record (pair_style granular, model
//                 hooke; pair_granular.h is not among the installed headers).
#ifndef SOILBAG_PAIR_CONTACTS_H
#define SOILBAG_PAIR_CONTACTS_H

#include <memory>
#include <string>
#include <vector>

#include "lammps.h"

namespace LAMMPS_NS { class NeighList; }

namespace soilbag {

class StyleArgs;

/// Receives the contacts of a PairContactPass.
class PairContactReceiver {
 public:
  virtual ~PairContactReceiver() = default;
  /// One touching pair of the pass (i owned, j owned or ghost; f = force on i from j).
  virtual void add_pair_contact(int i, int j, double fx, double fy, double fz) = 0;
};

/// One extra pass over the pair style's contacts with the forces of this step:
/// run from a fix's post_force() it sees the positions, velocities and contact
/// history the step's pair computation used, applies no force and changes no
/// history.
class PairContactPass {
 public:
  virtual ~PairContactPass() = default;
  /// The pass of the current pair style; fails through `args` when the pair
  /// style gives no per-contact forces ("'pair yes' needs ...").  `owner_id`
  /// names the helper objects the pass may create.
  static std::unique_ptr<PairContactPass> create(LAMMPS_NS::LAMMPS *lmp, const StyleArgs &args,
                                                 const std::string &owner_id);
  /// Whether the pass still belongs to the current pair style (else create another).
  virtual bool current() const = 0;
  /// The pair style's neighbour list (the pass visits its pairs).
  virtual LAMMPS_NS::NeighList *list() const = 0;
  /// Visits the touching pairs of the list entries ilist[0..inum) (the list's
  /// own ilist, or a subset of it in its order).
  virtual void run(int *ilist, int inum, PairContactReceiver *receiver) = 0;
};

/// The linear contact law of one type pair: springs kn, kt (kt 0 when the
/// tangential model has no spring), dashpots gn, gt and friction mu.  A dashpot's
/// coefficient is g * m_eff of the pair when per_mass, else g.
struct PairLawEntry {
  double kn = 0.0, kt = 0.0, gn = 0.0, gt = 0.0;
  double mu = 0.0;             ///< Coulomb friction coefficient
  double x_gt = 0.0;           ///< LAMMPS: the tangential dashpot's ratio to the normal one as given (gt = x_gt gn)
  bool per_mass = true;
  bool limit_damping = false;  ///< LAMMPS' limit_damping: no attractive normal force
  double normal_dashpot(double meff) const { return per_mass ? gn * meff : gn; }
  double tangential_dashpot(double meff) const { return per_mass ? gt * meff : gt; }
};

struct PairContactLaw {
  int ntypes = 0;
  std::vector<PairLawEntry> table;  ///< index ti * (ntypes + 1) + tj, types 1..ntypes
  const PairLawEntry &of(int ti, int tj) const { return table[ti * (ntypes + 1) + tj]; }
};

/// The current pair style's law (collective: every rank reads the same).
/// Fails through `args` for a pair style or model the package does not know;
/// `ignored` receives the parts of the law it leaves out ("the rolling friction
/// model's springs"), for the caller's warning.
PairContactLaw read_pair_contact_law(LAMMPS_NS::LAMMPS *lmp, const StyleArgs &args,
                                     std::vector<std::string> &ignored);

}  // namespace soilbag

#endif

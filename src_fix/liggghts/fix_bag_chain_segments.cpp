/* fix bag/chain/segments: the segment contacts of fix bag/chain (keyword 'segments').

   What is computed: for every particle P of a touching type near a bond AB of
   the owner's chains (P not in that chain), the term
       w [ C(P, capsule AB) - C(P, A) - C(P, B) ]
   of src_fix/core/segment_contact.h, C the pair contacts' law; with the pair
   style's own contacts of P with the bag particles this is the contact with the
   union of the capsules, nothing counted twice.

   Neighbour search.  LIGGGHTS' granular list holds pairs closer than
   r_i + r_j + skin; a disk touching the middle of a bond stretched to length L
   is sqrt((r_p + r_b)^2 + (L/2)^2) from both bond particles, which exceeds
   r_p + r_b + skin as soon as L > 2 sqrt(2 (r_p + r_b) skin + skin^2) (the
   paper's smallest soil disk, r_p = 1.7 mm, r_b = 2.5 mm, skin 1 mm: L > 6.1 mm,
   a bond strain of 20 %; the bonds stretch 40-65 % at the peaks).  So the fix keeps its own
   candidate list, rebuilt at every neighbour-list build: the particles of the
   touching types (owned and ghost) are binned (core/segment_grid.h) and each
   segment present on the rank collects those within r_p + r_b + skin of it.
   The engine rebuilds its lists before any atom has moved skin/2, and every
   point of a segment moves at most as much as its ends, so the list holds every
   pair that can touch before the next build.

   MPI.  As the bonds are: every rank that owns one of P, A, B computes the pair
   from identical data (positions, velocities and spins of owned and ghost
   atoms are copies) and applies the forces only to its owned atoms; no force is
   sent back (granular decks run with newton off).  The pairs are computed in
   the order of (segment, ID of P), the terms of a segment's two bag particles
   summed over its pairs first, so each atom receives its terms in the same
   order on every rank.  Each rank owning one of them must see the other two:
   at every build the fix checks that the ghost cutoff covers the farthest
   configuration of every segment (a particle of the largest touching radius at
   reach, see rebuild()) and stops with an error naming the bond otherwise; it
   also asks the engine for that cutoff through extend_cut_ghost(), with room
   for every bond to double in length during the run.

   History (only when a law has kt > 0).  The tangential springs of a pair (the
   capsule's and the two node replicas') are a record [ID of P, segment + 1,
   6 values] stored with every owned atom among P, A, B, identical copies that
   migrate with the atoms (exchange callbacks) and go into restart files; a
   record is created when the pair starts to touch and dropped when it stops. */

#include "fix_bag_chain_segments.h"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_bag_chain.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "pair_contacts.h"
#include "restart_record.h"
#include "restart_check.h"
#include "style_args.h"
#include "update.h"
#if SOILBAG_ENGINE_LIGGGHTS
#include "fix_property_global.h"
#include "pair_gran.h"
#endif

using namespace LAMMPS_NS;
using namespace FixConst;
namespace core = soilbag::core;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kRestartVersion = 1;
constexpr double kLengthMargin = 2.0;  // extend_cut_ghost: room for every bond to double in a run
#if SOILBAG_ENGINE_LAMMPS
constexpr const char *kGhostCommand = "comm_modify cutoff ";
#else
constexpr const char *kGhostCommand = "communicate single cutoff ";
#endif

std::string num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

const char *const kLawKeys[] = {"kn", "kt", "mu", "gamman", "gammat"};

}  // namespace

/* ---------------------------------------------------------------------- */

int FixBagChainSegments::count_args(int iarg, int narg, char **arg) {
  int n = 0;
  while (iarg + n < narg) {
    const char *key = arg[iarg + n];
    bool known = !std::strcmp(key, "type");
    for (const char *k : kLawKeys) known = known || !std::strcmp(key, k);
    if (!known) break;
    n += iarg + n + 1 < narg ? 2 : 1;
  }
  return n;
}

FixBagChainSegments::FixBagChainSegments(LAMMPS *lmp, int narg, char **arg)
    : Fix(lmp, narg, arg), owner_(nullptr), history_(false), nchains_(0), cut_extend_(0.0), rmax_touch_(0.0),
      valid_(false), rec_(nullptr), rec_nmax_(0), stats_valid_(false) {
  if (narg >= 4) {
    owner_id_ = arg[3];
    const int k = modify->find_fix(arg[3]);
    owner_ = k >= 0 ? dynamic_cast<FixBagChain *>(modify->fix[k]) : nullptr;
  }
  if (!owner_ || !owner_->creating_segments())
    soilbag::error_all(lmp, FLERR, "Fix bag/chain/segments is created by fix bag/chain's keyword 'segments'; do not "
                                   "define it directly");
  parse_law(4, narg, arg);
  nchains_ = owner_->chain_count();

  vector_flag = 1;
  size_vector = kGlobal + kPerChain * nchains_;
  global_freq = 1;
  extvector = 0;
  vector_.assign(size_vector, 0.0);
  restart_global = 1;
  if (history_) {
    restart_peratom = 1;
    grow_arrays(atom->nmax);
    atom->add_callback(0);
    atom->add_callback(1);
    soilbag::reserve_exchange(this, lmp, kPerAtom + 1);
  }
}

FixBagChainSegments::~FixBagChainSegments() {
  if (history_) {
    atom->delete_callback(id, 0);
    atom->delete_callback(id, 1);
  }
  memory->destroy(rec_);
}

int FixBagChainSegments::setmask() { return PRE_FORCE | PRE_NEIGHBOR; }

void FixBagChainSegments::fail(const std::string &msg) const {
  soilbag::StyleArgs(lmp, "Fix", "bag/chain", owner_id_.c_str()).fail("keyword 'segments': " + msg);
}

// type T kn K [kt K] [mu M] [gamman G] [gammat G] [type ...]
void FixBagChainSegments::parse_law(int iarg, int narg, char **arg) {
  const soilbag::StyleArgs args(lmp, "Fix", "bag/chain", owner_id_.c_str());
  const int ntypes = atom->ntypes;
  law_.assign(ntypes + 1, core::GranularLaw());
  touches_.assign(ntypes + 1, 0);
  elastic_.assign(ntypes + 1, 0);
  std::vector<int> given(ntypes + 1, 0);
  int current = 0;
  while (iarg < narg) {
    const char *key = arg[iarg];
    if (iarg + 1 >= narg) fail(std::string("'") + key + "' needs a value");
    const char *val = arg[iarg + 1];
    if (!std::strcmp(key, "type")) {
      long t = 0;
      if (!soilbag::parse_long(val, t) || t < 1 || t > ntypes)
        fail("'type' needs an atom type in 1.." + std::to_string(ntypes) + ", got '" + val + "'");
      if (touches_[t]) fail("type " + std::to_string(t) + " is given twice");
      touches_[t] = 1;
      current = static_cast<int>(t);
      iarg += 2;
      continue;
    }
    if (!current) fail(std::string("expected 'type T' before '") + key + "'");
    int which = -1;
    for (int k = 0; k < 5; ++k)
      if (!std::strcmp(key, kLawKeys[k])) which = k;
    if (which < 0) fail(std::string("unknown keyword '") + key + "'");
    const std::string name = std::string(key) + " of type " + std::to_string(current);
    const double v = args.number(val, "keyword 'segments': " + name);
    if (!std::isfinite(v)) fail(name + " must be finite, got '" + val + "'");
    if (which == 0 ? !(v > 0.0) : !(v >= 0.0))
      fail(name + " must be " + (which == 0 ? "> 0" : ">= 0") + ", got " + val);
    core::GranularLaw &law = law_[current];
    double *slot[5] = {&law.kn, &law.kt, &law.mu, &law.gamman, &law.gammat};
    *slot[which] = v;
    given[current] |= 1 << which;
    iarg += 2;
  }
  bool any = false;
  for (int t = 1; t <= ntypes; ++t) {
    if (!touches_[t]) continue;
    any = true;
    if (!(given[t] & 1)) fail("type " + std::to_string(t) + " needs 'kn'");
    if (law_[t].has_history()) history_ = true;
    elastic_[t] = !(law_[t].kt > 0.0) && !(law_[t].gammat > 0.0) && !(law_[t].gamman > 0.0);
  }
  if (!any) fail("needs at least one 'type T kn value'");
  given_ = law_;
}

/* ---------------------------------------------------------------------- */

void FixBagChainSegments::init() {
  if (modify->find_fix(owner_id_.c_str()) < 0) fail("fix " + owner_id_ + " no longer exists");
  if (domain->dimension != 2) fail("is for 2D (dimension 2)");
  if (domain->xperiodic || domain->yperiodic) fail("does not support periodic boundaries in x or y");
  check_pair_law();
  for (int k = 0; k < modify->nfix; ++k)
    if (!std::strcmp(modify->fix[k]->style, "energy/balance"))
      fail(std::string("fix energy/balance ") + modify->fix[k]->id +
           " does not count the segment contacts' energy or dissipation, so its balance would be wrong; use one of "
           "them (the segment terms' elastic energy is f_" + id + "[4])");
  build_topology();

  // the ghost cutoff the contacts need (extend_cut_ghost, called by the engine after init)
  const std::vector<double> g = owner_->gather_atoms();
  double lmax = 0.0, rb = 0.0;
  // per chain atom in chain order, chain after chain (the owner's layout)
  int flat = 0;
  for (int c = 0; c < nchains_; ++c) {
    const int n = static_cast<int>(owner_->chain_ids(c).size());
    for (int k = 0; k < n; ++k) {
      const int a = flat + k, e = flat + (k + 1) % n;
      if (k == n - 1 && !owner_->chain_closed(c)) break;
      lmax = std::max(lmax, std::hypot(g[7 * e] - g[7 * a], g[7 * e + 1] - g[7 * a + 1]));
    }
    for (int k = 0; k < n; ++k) rb = std::max(rb, g[7 * (flat + k) + 3]);
    flat += n;
  }
  double rloc = 0.0;
  for (int i = 0; i < atom->nlocal; ++i)
    if (touches(atom->type[i])) rloc = std::max(rloc, atom->radius[i]);
  double rp = 0.0;
  MPI_Allreduce(&rloc, &rp, 1, MPI_DOUBLE, MPI_MAX, world);
  const double l = kLengthMargin * lmax;
  cut_extend_ = history_ ? rp + rb + l : std::hypot(rp + rb, l);
#if SOILBAG_ENGINE_LAMMPS
  // LAMMPS has no extend_cut_ghost(): its Comm::setup(), after init, takes the
  // larger of the neighbour cutoff and the user's (comm_modify cutoff), so the
  // user's is raised to what the contacts need (never lowered)
  if (comm->cutghostuser < cut_extend_) comm->cutghostuser = cut_extend_;
#endif
  valid_ = false;
}

#if SOILBAG_ENGINE_LIGGGHTS
double FixBagChainSegments::extend_cut_ghost() { return cut_extend_; }
#endif

// The rule at the nodes subtracts the pair style's contacts of the bag
// particles, so the segment law must be the pair contacts' law.
void FixBagChainSegments::check_pair_law() {
  const int nt = atom->ntypes;
#if SOILBAG_ENGINE_LIGGGHTS
  PairGran *pg = force->pair ? dynamic_cast<PairGran *>(force->pair) : nullptr;
  const std::string need = "needs pair_style gran model hooke/stiffness tangential history (the rule at the nodes "
                           "accounts for the pair contacts of the bag particles)";
  if (!pg || !pg->contact_match("normal", "hooke/stiffness") || !pg->contact_match("tangential", "history"))
    fail(need + (force->pair ? std::string(", got pair_style ") + force->pair_style : std::string(", no pair style")));
  if (!pg->contact_match("cohesion", "off") || !pg->contact_match("rolling_friction", "off"))
    fail("supports no cohesion and no rolling friction model in the pair style");
  if (modify->find_fix_property("gamman_abs", "property/global", "peratomtypepair", nt, nt, style, false))
    fail("does not support absolute_damping of the pair style");
#else
  const std::string need = "needs pair_style granular with, per type pair, hooke, tangential linear_history and "
                           "damping mass_velocity (the rule at the nodes accounts for the pair contacts of the bag "
                           "particles)";
  if (!force->pair || std::strcmp(force->pair_style, "granular") != 0)
    fail(need + (force->pair ? std::string(", got pair_style ") + force->pair_style : std::string(", no pair style")));
  std::vector<std::string> ignored;
  const soilbag::PairContactLaw pair_law =
      soilbag::read_pair_contact_law(lmp, soilbag::StyleArgs(lmp, "Fix", "bag/chain", owner_id_.c_str()), ignored);
  if (!ignored.empty()) fail("supports no rolling and no twisting model in the pair style");
#endif

  // types of this fix's chain atoms
  std::vector<int> mine(nt + 1, 0), all(nt + 1, 0);
  for (int c = 0; c < nchains_; ++c)
    for (int tag : owner_->chain_ids(c)) {
      const int i = atom->map(tag);
      if (i >= 0 && i < atom->nlocal) mine[atom->type[i]] = 1;
    }
  MPI_Allreduce(mine.data(), all.data(), nt + 1, MPI_INT, MPI_MAX, world);

#if SOILBAG_ENGINE_LIGGGHTS
  const char *names[5] = {"kn", "kt", "coefficientFriction", "gamman", "gammat"};
  FixPropertyGlobal *tables[5];
  for (int k = 0; k < 5; ++k)
    tables[k] = dynamic_cast<FixPropertyGlobal *>(
        modify->find_fix_property(names[k], "property/global", "peratomtypepair", nt, nt, style, false));
  auto pair_value = [&](int k, int c, int t) {
    return tables[k] ? tables[k]->compute_array(c - 1, t - 1) / (k < 2 ? force->nktv2p : 1.0) : 0.0;
  };
  auto where = [&](int k, int, int) { return std::string("fix property/global ") + names[k]; };
#else
  auto pair_value = [&](int k, int c, int t) {
    const soilbag::PairLawEntry &e = pair_law.of(c, t);
    return k == 0 ? e.kn : k == 1 ? e.kt : k == 2 ? e.mu : k == 3 ? e.gn : e.gt;
  };
  auto where = [&](int k, int c, int t) {
    static const char *const coeff[5] = {"hooke kn", "linear_history kt", "linear_history mu", "hooke damping",
                                         "x_gammat times the hooke damping"};
    return "pair_coeff " + std::to_string(std::min(c, t)) + " " + std::to_string(std::max(c, t)) + ": " + coeff[k];
  };
#endif
  law_ = given_;  // every check against the keyword's values, however often init runs
#if SOILBAG_ENGINE_LAMMPS
  bool first = true;  // the first chain type's pair law is the segments' (the others equal it to 1e-12)
#endif
  for (int c = 1; c <= nt; ++c) {
    if (!all[c]) continue;
    for (int t = 1; t <= nt; ++t) {
      if (!touches_[t]) continue;
      const core::GranularLaw &law = given_[t];
      for (int k = 0; k < 5; ++k) {
        const double pair = pair_value(k, c, t);
        const double mine_v = k == 0 ? law.kn : k == 1 ? law.kt : k == 2 ? law.mu : k == 3 ? law.gamman : law.gammat;
        if (std::fabs(mine_v - pair) > 1e-12 * std::max(std::fabs(mine_v), std::fabs(pair)))
          fail("type " + std::to_string(t) + " has " + kLawKeys[k] + " " + num(mine_v) +
               ", the pair contacts of types " + std::to_string(c) + "-" + std::to_string(t) + " have " + num(pair) +
               " (" + where(k, c, t) + "): the segments need the pair contacts' law, since the rule at the nodes "
               "subtracts the pair contacts of the bag particles");
      }
#if SOILBAG_ENGINE_LAMMPS
      const soilbag::PairLawEntry &e = pair_law.of(c, t);
      const std::string pair_name = "types " + std::to_string(c) + "-" + std::to_string(t);
      if ((e.gn > 0.0 || e.gt > 0.0) && !e.per_mass)
        fail("the pair contacts of " + pair_name + " have 'damping velocity'; the segments need 'damping "
             "mass_velocity' (the dashpot per effective mass, their gamman)");
      if (e.limit_damping) fail("the pair contacts of " + pair_name + " have 'limit_damping', which it does not support");
      if (e.gt > 0.0 && !(e.kt > 0.0))
        fail("type " + std::to_string(t) + " has a tangential dashpot without a tangential spring (kt 0), which "
             "LAMMPS' linear_history does not define (the Coulomb limit divides by kt)");
      if (first) {  // the node terms replicate the pair's contacts: its coefficients (arithmetic: below)
        core::GranularLaw &use = law_[t];
        use.kn = e.kn, use.kt = e.kt, use.mu = e.mu, use.gamman = e.gn, use.gammat = e.gt, use.x_gammat = e.x_gt;
      }
#endif
    }
#if SOILBAG_ENGINE_LAMMPS
    first = false;
#endif
  }
#if SOILBAG_ENGINE_LAMMPS
  for (int t = 1; t <= nt; ++t) law_[t].arithmetic = core::Arithmetic::kLammps;
#endif
}

// Segments, chain membership and weights (every rank holds all).
void FixBagChainSegments::build_topology() {
  const int maxtag = static_cast<int>(atom->map_tag_max);
  own_chain_.assign(maxtag + 1, -1);
  nseg_at_.assign(maxtag + 1, 0);
  weight_.assign(maxtag + 1, 1.0);
  in_chain_.assign(maxtag + 1, 0);
  segs_.clear();
  for (int b = 0; b < owner_->bond_count(); ++b) {
    Segment s;
    owner_->bond_atoms(b, s.tag_a, s.tag_b, s.chain);
    segs_.push_back(s);
    ++nseg_at_[s.tag_a];
    ++nseg_at_[s.tag_b];
  }
  for (int c = 0; c < nchains_; ++c)
    for (int tag : owner_->chain_ids(c)) own_chain_[tag] = c;

  // types of the chain atoms of every fix bag/chain (collective)
  const int nt = atom->ntypes;
  auto chain_types = [&](FixBagChain *f) {
    std::vector<int> mine(nt + 1, 0), all(nt + 1, 0);
    for (int c = 0; c < f->chain_count(); ++c)
      for (int tag : f->chain_ids(c)) {
        const int i = atom->map(tag);
        if (i >= 0 && i < atom->nlocal) mine[atom->type[i]] = 1;
      }
    MPI_Allreduce(mine.data(), all.data(), nt + 1, MPI_INT, MPI_MAX, world);
    return all;
  };
  const std::vector<int> my_types = chain_types(owner_);
  for (int k = 0; k < modify->nfix; ++k) {
    auto *other = dynamic_cast<FixBagChain *>(modify->fix[k]);
    if (!other) continue;
    // bag on bag: half weight when the two chains' segments touch each other's particles
    double w = 1.0;
    if (other->segments_enabled()) {
      const int j = modify->find_fix((std::string(other->id) + "_segments").c_str());
      auto *seg = j >= 0 ? dynamic_cast<FixBagChainSegments *>(modify->fix[j]) : nullptr;
      const std::vector<int> their_types = chain_types(other);
      bool mutual = seg != nullptr;
      for (int t = 1; t <= nt && mutual; ++t) {
        if (my_types[t] && !seg->touches(t)) mutual = false;
        if (their_types[t] && !touches(t)) mutual = false;
      }
      if (mutual) w = 0.5;
    }
    for (int c = 0; c < other->chain_count(); ++c)
      for (int tag : other->chain_ids(c)) {
        if (tag > maxtag) continue;
        weight_[tag] = w;
        in_chain_[tag] = 1;
      }
  }
}

/* ---------------------------------------------------------------------- */

void FixBagChainSegments::setup_pre_force(int) {
  if (!valid_) rebuild();
  compute(true);
}

void FixBagChainSegments::pre_neighbor() { valid_ = false; }
void FixBagChainSegments::setup_pre_neighbor() { valid_ = false; }

void FixBagChainSegments::pre_force(int) {
  if (!valid_) rebuild();
  compute(false);
}

std::string FixBagChainSegments::segment_name(int s) const {
  return "bond " + std::to_string(s + 1) + " of chain " + std::to_string(segs_[s].chain + 1) + " (atoms " +
         std::to_string(segs_[s].tag_a) + "-" + std::to_string(segs_[s].tag_b) + ")";
}

// The candidate pairs of this rank (collective: the largest touching radius and
// the ghost-cutoff check are reduced over all ranks).
void FixBagChainSegments::rebuild() {
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  double **x = atom->x;
  const double *radius = atom->radius;
  const int *type = atom->type;
  const auto *tag = atom->tag;
  const double skin = neighbor->skin;

  double rloc = 0.0;
  for (int i = 0; i < nlocal; ++i)
    if (touches(type[i])) rloc = std::max(rloc, radius[i]);
  MPI_Allreduce(&rloc, &rmax_touch_, 1, MPI_DOUBLE, MPI_MAX, world);

  grid_xy_.clear();
  grid_atom_.clear();
  for (int i = 0; i < nall; ++i)
    if (touches(type[i])) {
      grid_xy_.push_back(x[i][0]);
      grid_xy_.push_back(x[i][1]);
      grid_atom_.push_back(i);
    }
  double rs_max = 0.0;
  for (const Segment &s : segs_) {
    const int a = atom->map(s.tag_a), b = atom->map(s.tag_b);
    if (a >= 0 && b >= 0) rs_max = std::max({rs_max, radius[a], radius[b]});
  }
  grid_.build(grid_xy_.data(), 2, static_cast<int>(grid_atom_.size()), rmax_touch_ + rs_max + skin);

  const int maxtag = static_cast<int>(own_chain_.size()) - 1;
  double cut = comm->cutghost[0];
  for (int k = 1; k < domain->dimension; ++k) cut = std::min(cut, comm->cutghost[k]);
  struct {
    double value;
    int index;
  } worst{-kInf, -1}, worst_all;
  work_.clear();
  for (size_t si = 0; si < segs_.size(); ++si) {
    const Segment &s = segs_[si];
    const int a = atom->map(s.tag_a), b = atom->map(s.tag_b);
    if (a < 0 || b < 0) continue;  // the owner's bond check reports a missing partner
    const bool own_a = a < nlocal, own_b = b < nlocal;
    const double ax = x[a][0], ay = x[a][1], bx = x[b][0], by = x[b][1];
    const double rs = std::max(radius[a], radius[b]);
    const double len = std::hypot(bx - ax, by - ay);
    if (own_a || own_b) {
      // farthest partner a rank owning one of the three must see: with history
      // every pair within reach (its records), else every pair that can push
      const double reach = rmax_touch_ + rs + skin;
      const double need = history_ ? reach + len : std::hypot(reach, len);
      if (need - cut > worst.value) worst = {need - cut, static_cast<int>(si)};
    }
    grid_.visit_near_segment(ax, ay, bx, by, rmax_touch_ + rs + skin, [&](int k) {
      const int i = grid_atom_[k];
      const int t = tag[i];
      if (t <= maxtag && own_chain_[t] == s.chain) return;  // a chain never touches its own segments
      const bool own_p = i < nlocal;
      if (!own_p && !own_a && !own_b) return;
      if (!(core::segment_distance(x[i][0], x[i][1], ax, ay, bx, by) < radius[i] + rs + skin)) return;
      Work w;
      w.p = i, w.a = a, w.b = b, w.seg = static_cast<int>(si);
      w.w = t <= maxtag ? weight_[t] : 1.0;
      w.tag_p = t;
      w.own[0] = own_p, w.own[1] = own_a, w.own[2] = own_b;
      w.slot[0] = w.slot[1] = w.slot[2] = -1;
      w.touching = false;
      w.fast = elastic_[type[i]] && radius[a] == radius[b];
      work_.push_back(w);
    });
  }
  MPI_Allreduce(&worst, &worst_all, 1, MPI_DOUBLE_INT, MPI_MAXLOC, world);
  if (worst_all.value > 0.0) {
    const int si = worst_all.index;
    const double need = worst_all.value + cut;
    fail(segment_name(si) + ": a particle of radius " + num(rmax_touch_) + " touching it can be " + num(need) +
         " m from a bond particle, more than the ghost cutoff " + num(cut) + " m, so a rank may miss the contact; "
         "raise the cutoff with '" + kGhostCommand + num(1.05 * need) + " vel yes'");
  }
  std::sort(work_.begin(), work_.end(), [](const Work &l, const Work &r) {
    return l.seg != r.seg ? l.seg < r.seg : l.tag_p < r.tag_p;
  });
  res_.resize(work_.size());

  if (history_) {
    // find each pair's records; drop the records no pair refers to (they cannot touch)
    std::vector<char> used(static_cast<size_t>(nlocal) * kMaxRec, 0);
    for (Work &w : work_) {
      const int idx[3] = {w.p, w.a, w.b};
      for (int m = 0; m < 3; ++m) {
        if (!w.own[m]) continue;
        double *r = find_record(idx[m], w.tag_p, w.seg);
        if (!r) continue;
        w.slot[m] = static_cast<int>((r - rec_[idx[m]]) / kRec);
        used[static_cast<size_t>(idx[m]) * kMaxRec + w.slot[m]] = 1;
        w.touching = true;  // a live record: the pair touched at the last step
      }
    }
    for (int i = 0; i < nlocal; ++i)
      for (int k = 0; k < kMaxRec; ++k)
        if (!used[static_cast<size_t>(i) * kMaxRec + k]) std::fill(rec_[i] + k * kRec, rec_[i] + (k + 1) * kRec, 0.0);
  }
  valid_ = true;
}

double *FixBagChainSegments::find_record(int i, int tag_p, int seg) const {
  double *r = rec_[i];
  const double t = static_cast<double>(tag_p), sg = static_cast<double>(seg + 1);
  for (int k = 0; k < kMaxRec; ++k, r += kRec)
    if (r[1] == sg && r[0] == t) return r;
  return nullptr;
}

// The pair's history, with a record in every owned participant: the existing
// one's copy, or zero when the pair starts to touch.  Returns the first.
double *FixBagChainSegments::history(Work &w) {
  const int idx[3] = {w.p, w.a, w.b};
  const double *found = nullptr;
  for (int m = 0; m < 3 && !found; ++m)
    if (w.own[m] && w.slot[m] >= 0) found = rec_[idx[m]] + w.slot[m] * kRec + 2;
  double *first = nullptr;
  for (int m = 0; m < 3; ++m) {
    if (!w.own[m]) continue;
    if (w.slot[m] < 0) {
      double *r = rec_[idx[m]];
      int k = 0;
      while (k < kMaxRec && r[k * kRec + 1] != 0.0) ++k;
      if (k == kMaxRec)
        soilbag::error_one(lmp, FLERR, "Fix bag/chain " + owner_id_ + ": keyword 'segments': atom ID " +
                                           std::to_string(static_cast<long>(atom->tag[idx[m]])) +
                                           " takes part in more than " + std::to_string(kMaxRec) +
                                           " touching particle-segment pairs with tangential history");
      r += k * kRec;
      r[0] = w.tag_p;
      r[1] = w.seg + 1;
      if (found) std::copy(found, found + core::kSegmentHistory, r + 2);
      else std::fill(r + 2, r + kRec, 0.0);
      w.slot[m] = k;
    }
    if (!first) first = rec_[idx[m]] + w.slot[m] * kRec + 2;
  }
  return first;
}

void FixBagChainSegments::release(Work &w) {
  const int idx[3] = {w.p, w.a, w.b};
  for (int m = 0; m < 3; ++m) {
    if (!w.own[m] || w.slot[m] < 0) continue;
    std::fill(rec_[idx[m]] + w.slot[m] * kRec, rec_[idx[m]] + (w.slot[m] + 1) * kRec, 0.0);
    w.slot[m] = -1;
  }
}

// The pairs are sorted by (bond, ID of P), so the pairs of one bond are
// consecutive: its two bag particles are read once and their forces summed
// over the group, then added (the same order on every rank).
void FixBagChainSegments::compute(bool setup) {
  stats_valid_ = false;
  if (work_.empty()) return;
  // per-atom arrays are contiguous blocks (Memory::create and grow): flat indexing
  const double *x = atom->x[0], *v = atom->v[0], *omega = atom->omega[0];
  double *f = atom->f[0], *torque = atom->torque[0];
  const int last = atom->nlocal + atom->nghost - 1;
  if (last > 0 && (atom->x[last] != x + 3 * last || atom->v[last] != v + 3 * last ||
                   atom->omega[last] != omega + 3 * last || atom->f[last] != f + 3 * last ||
                   atom->torque[last] != torque + 3 * last))
    soilbag::error_one(lmp, FLERR, "Fix bag/chain/segments: per-atom arrays are not contiguous (engine layout changed)");
  const double *radius = atom->radius, *rmass = atom->rmass;
  const int *type = atom->type;
  const double dt = update->dt;
  const bool update_history = !setup;
  auto disk = [&](int i) {
    core::Disk2D d;
    d.x = x[3 * i], d.y = x[3 * i + 1], d.vx = v[3 * i], d.vy = v[3 * i + 1], d.w = omega[3 * i + 2];
    d.r = radius[i], d.m = rmass[i];
    return d;
  };
  const size_t nw = work_.size();
  size_t n = 0;
  while (n < nw) {
    const int seg = work_[n].seg, a = work_[n].a, b = work_[n].b;
    const bool own_a = work_[n].own[1], own_b = work_[n].own[2];
    const double ax = x[3 * a], ay = x[3 * a + 1], bx = x[3 * b], by = x[3 * b + 1];
    const double dx = bx - ax, dy = by - ay, l2 = dx * dx + dy * dy;
    const double ra = radius[a], rb = radius[b], rs = std::max(ra, rb);
    const double inv_l2 = core::segment_inv_l2(ax, ay, bx, by);
    double fa[3] = {0.0, 0.0, 0.0}, fb[3] = {0.0, 0.0, 0.0};  // x, y, torque
    for (; n < nw && work_[n].seg == seg; ++n) {
      Work &w = work_[n];
      const int p = w.p;
      const double px = x[3 * p], py = x[3 * p + 1];
      const core::GranularLaw &law = law_[type[p]];
      if (w.fast) {  // the paper's contacts: the fast kernel, nothing stored (result() recomputes)
        core::SegmentContact2D c;
        if (!core::segment_contact_elastic_2d(law.kn, w.w, px, py, radius[p], ax, ay, bx, by, ra, inv_l2, c)) continue;
        if (w.own[0]) f[3 * p] += c.fp[0], f[3 * p + 1] += c.fp[1];
        fa[0] += c.fa[0], fa[1] += c.fa[1];
        fb[0] += c.fb[0], fb[1] += c.fb[1];
        continue;
      }
      core::SegmentContact2D &c = res_[n];
      {
        // quick test against the capsule of the larger radius, without a division:
        // |u|^2 l^2 - (u.d)^2 is the squared distance to the axis line times l^2
        const double ux = px - ax, uy = py - ay;
        const double reach = radius[p] + rs, r2 = reach * reach;
        const double dot = ux * dx + uy * dy, u2 = ux * ux + uy * uy;
        const bool near = dot <= 0.0 ? u2 < r2
                          : dot >= l2 ? (ux - dx) * (ux - dx) + (uy - dy) * (uy - dy) < r2
                                      : u2 * l2 - dot * dot < r2 * l2;
        if (!near) {
          if (w.touching && history_) release(w);
          w.touching = false;
          continue;
        }
        const bool records = law.has_history();
        double *h = records ? history(w) : nullptr;
        w.touching = core::segment_contact_2d(law, disk(p), disk(a), disk(b), w.w, dt, update_history, h, c);
        if (records && !w.touching) release(w);
        if (records && w.touching) {  // the other owned holders' copies
          const int idx[3] = {p, a, b};
          for (int m = 0; m < 3; ++m) {
            if (!w.own[m]) continue;
            double *r = rec_[idx[m]] + w.slot[m] * kRec + 2;
            if (r != h) std::copy(h, h + core::kSegmentHistory, r);
          }
        }
      }
      if (!w.touching) continue;
      if (w.own[0]) f[3 * p] += c.fp[0], f[3 * p + 1] += c.fp[1], torque[3 * p + 2] += c.tp;
      fa[0] += c.fa[0], fa[1] += c.fa[1], fa[2] += c.ta;
      fb[0] += c.fb[0], fb[1] += c.fb[1], fb[2] += c.tb;
    }
    if (own_a) f[3 * a] += fa[0], f[3 * a + 1] += fa[1], torque[3 * a + 2] += fa[2];
    if (own_b) f[3 * b] += fb[0], f[3 * b + 1] += fb[1], torque[3 * b + 2] += fb[2];
  }
}

// The last force computation's result of pair n, if it touched: stored for the
// general law; recomputed for the fast kernel's pairs (elastic: a function of the
// positions, which have not moved since the forces were computed when outputs
// and other styles ask).
bool FixBagChainSegments::result(size_t n, core::SegmentContact2D &c) const {
  const Work &w = work_[n];
  if (!w.fast) {
    if (!w.touching) return false;
    c = res_[n];
    return true;
  }
  const double *x = atom->x[0], *radius = atom->radius;
  const int a = w.a, b = w.b, p = w.p;
  return core::segment_contact_elastic_2d(law_[atom->type[p]].kn, w.w, x[3 * p], x[3 * p + 1], radius[p], x[3 * a],
                                          x[3 * a + 1], x[3 * b], x[3 * b + 1], radius[a],
                                          core::segment_inv_l2(x[3 * a], x[3 * a + 1], x[3 * b], x[3 * b + 1]), c);
}

/* ---------------------------------------------------------------------- */
// Outputs (collective): each touching pair counted once, by the owner of its particle.

void FixBagChainSegments::ensure_stats() {
  if (stats_valid_) return;
  std::vector<double> sums(2 + 1 + kPerChain * nchains_, 0.0), all(sums.size(), 0.0);
  double omax = 0.0, omax_all = 0.0;
  const int maxtag = static_cast<int>(own_chain_.size()) - 1;
  core::SegmentContact2D r;
  for (size_t n = 0; n < work_.size(); ++n) {
    const Work &w = work_[n];
    if (!w.own[0] || !result(n, r)) continue;
    const Segment &s = segs_[w.seg];
    const bool chain_p = w.tag_p <= maxtag && in_chain_[w.tag_p];
    sums[0] += 1.0;
    if (chain_p) sums[1] += 1.0;
    sums[2] += r.energy;
    omax = std::max(omax, r.overlap);
    // the pair style's contacts of P with A and B, each shared by the segments meeting there
    const double ka = w.w / std::max(1, nseg_at_[s.tag_a]), kb = w.w / std::max(1, nseg_at_[s.tag_b]);
    double *on_seg = &sums[3 + kPerChain * s.chain + (chain_p ? 2 : 0)];
    on_seg[0] += r.fa[0] + r.fb[0] - ka * r.fna[0] - kb * r.fnb[0];
    on_seg[1] += r.fa[1] + r.fb[1] - ka * r.fna[1] - kb * r.fnb[1];
    const int cp = w.tag_p <= maxtag ? own_chain_[w.tag_p] : -1;
    if (cp >= 0) {  // P is a particle of another chain of this fix: the force on its chain
      double *on_p = &sums[3 + kPerChain * cp + 2];
      on_p[0] += r.fp[0] + ka * r.fna[0] + kb * r.fnb[0];
      on_p[1] += r.fp[1] + ka * r.fna[1] + kb * r.fnb[1];
    }
  }
  MPI_Allreduce(sums.data(), all.data(), static_cast<int>(sums.size()), MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(&omax, &omax_all, 1, MPI_DOUBLE, MPI_MAX, world);
  vector_[0] = all[0];
  vector_[1] = all[1];
  vector_[2] = omax_all;
  vector_[3] = all[2];
  for (int k = 0; k < kPerChain * nchains_; ++k) vector_[kGlobal + k] = all[3 + k];
  stats_valid_ = true;
}

double FixBagChainSegments::compute_vector(int n) {
  ensure_stats();
  return vector_[n];
}

void FixBagChainSegments::for_each_interaction(const std::function<void(const soilbag::Interaction &)> &visit) {
  double **x = atom->x;
  core::SegmentContact2D r;
  for (size_t n = 0; n < work_.size(); ++n) {
    const Work &w = work_[n];
    if (!w.own[0] || !result(n, r)) continue;
    for (int m = 1; m <= 2; ++m) {
      soilbag::Interaction it;
      it.kind = soilbag::InteractionKind::kPairContact;
      it.a = w.p;
      it.b = m == 1 ? w.a : w.b;
      const double *fm = m == 1 ? r.fa : r.fb;
      for (int k = 0; k < 3; ++k) {
        it.xa[k] = x[w.p][k];
        it.xb[k] = x[it.b][k];
      }
      it.xc[0] = r.xc[0], it.xc[1] = r.xc[1], it.xc[2] = x[w.p][2];
      it.f[0] = -fm[0], it.f[1] = -fm[1], it.f[2] = 0.0;
      visit(it);
    }
  }
}

void FixBagChainSegments::add_stiffness(std::vector<core::ParticleRows> &rows, double reach, int source,
                                        core::SpringCounts &counts) {
  if (!valid_) rebuild();
  double **x = atom->x;
  const double *radius = atom->radius, *rmass = atom->rmass;
  const int *type = atom->type;
  const auto *tag = atom->tag;
  for (const Work &w : work_) {
    const int idx[3] = {w.p, w.a, w.b};
    const core::CapsulePoint at = core::capsule_nearest(x[w.p][0], x[w.p][1], x[w.a][0], x[w.a][1], x[w.b][0],
                                                        x[w.b][1], radius[w.a], radius[w.b]);
    if (!(at.gap - radius[w.p] < reach)) continue;
    const core::GranularLaw &law = law_[type[w.p]];
    double m[3], in[3];
    for (int k = 0; k < 3; ++k) m[k] = rmass[idx[k]], in[k] = 0.5 * m[k] * radius[idx[k]] * radius[idx[k]];
    const double mc = 1.0 / ((1.0 - at.s) * (1.0 - at.s) / m[1] + at.s * at.s / m[2]);
    const double meff = m[0] * mc / (m[0] + mc);
    const core::LinkBlocks k = core::link_blocks(w.w * law.kn, w.w * law.kt, radius[w.p], at.rc);
    const core::LinkBlocks c = core::link_blocks(w.w * law.gamman * meff, w.w * law.gammat * meff, radius[w.p], at.rc);
    const bool damped = law.gamman > 0.0 || law.gammat > 0.0;
    for (int j = 0; j < 3; ++j) {
      if (!w.own[j]) continue;
      const long partner = j == 0 ? (at.s < 0.5 ? tag[w.a] : tag[w.b]) : tag[w.p];
      core::add_segment_rows(rows[idx[j]], j, k, damped ? &c : nullptr, at.s, m, in,
                             {core::SpringKind::kContact, source, partner});
    }
    if (w.own[0]) counts.add(core::SpringKind::kContact);
  }
}

/* ---------------------------------------------------------------------- */
// Per-atom history records: allocation, migration, restart.  Only used
// records travel: [number of records, records ...].

void FixBagChainSegments::grow_arrays(int nmax) {
  memory->grow(rec_, nmax, kPerAtom, "bag/chain/segments:records");
  for (int i = rec_nmax_; i < nmax; ++i) set_arrays(i);
  rec_nmax_ = nmax;
}

void FixBagChainSegments::copy_arrays(int i, int j, int) {
  std::memcpy(rec_[j], rec_[i], kPerAtom * sizeof(double));
}

void FixBagChainSegments::set_arrays(int i) { std::fill(rec_[i], rec_[i] + kPerAtom, 0.0); }

int FixBagChainSegments::pack_exchange(int i, double *buf) {
  int m = 1, used = 0;
  for (int k = 0; k < kMaxRec; ++k) {
    const double *r = rec_[i] + k * kRec;
    if (r[1] == 0.0) continue;
    std::memcpy(buf + m, r, kRec * sizeof(double));
    m += kRec;
    ++used;
  }
  buf[0] = used;
  return m;
}

int FixBagChainSegments::unpack_exchange(int nlocal, double *buf) {
  const int used = static_cast<int>(buf[0]);
  set_arrays(nlocal);
  std::memcpy(rec_[nlocal], buf + 1, used * kRec * sizeof(double));
  return 1 + used * kRec;
}

// Per-atom record: [length, tag, number of records, record data ..., checksum]
// (the package's per-atom format, src_fix/core/restart_record.h).
int FixBagChainSegments::pack_restart(int i, double *buf) {
  const int m = pack_exchange(i, buf + 2);
  return core::peratom_seal(buf, m, core::RecordStyle::kBagChainSegments, kRestartVersion,
                            static_cast<long>(atom->tag[i]));
}

// Checks the record before it becomes contact history: its length, tag and
// checksum, and finite values (rank-local: an error on the rank reading it).
void FixBagChainSegments::unpack_restart(int nlocal, int nth) {
  if (!history_) return;  // the run before had tangential springs, this one has none
  double **extra = atom->extra;
  const int store = atom->nextra_store;
  const int m = core::peratom_offset(extra[nlocal], store, nth);
  const int tag = atom->tag[nlocal];
  const double *r = m + 4 <= store ? &extra[nlocal][m] : nullptr;
  const double used = r ? r[2] : -1.0;
  bool sound = r && used >= 0.0 && used <= kMaxRec && used == std::floor(used);
  const int n = sound ? 1 + static_cast<int>(used) * kRec : 0;  // values under the checksum
  sound = sound && core::peratom_sound(r, store - m, core::RecordStyle::kBagChainSegments, kRestartVersion, n,
                                       static_cast<long>(tag));
  for (int k = 0; sound && k < n; ++k) sound = std::isfinite(r[2 + k]);
  if (!sound)
    soilbag::StyleArgs(lmp, "Fix", "bag/chain/segments", id)
        .fail_one("the restart file's per-atom record of atom ID " + std::to_string(tag) +
                  " is not segment contact history of format version " + std::to_string(kRestartVersion) +
                  " for this atom (damaged or cut short, or written by an older version of the package)");
  unpack_exchange(nlocal, const_cast<double *>(r + 2));
}

int FixBagChainSegments::size_restart(int i) {
  int used = 0;
  for (int k = 0; k < kMaxRec; ++k)
    if (rec_[i][k * kRec + 1] != 0.0) ++used;
  return 4 + used * kRec;
}

int FixBagChainSegments::maxsize_restart() { return 4 + kPerAtom; }

// Global record: whether the run had tangential histories, in the package's
// record format (magic, style, version, count, checksum).
void FixBagChainSegments::write_restart(FILE *fp) {
  if (comm->me != 0) return;
  const std::vector<double> list =
      core::pack_record(core::RecordStyle::kBagChainSegments, kRestartVersion, {history_ ? 1.0 : 0.0});
  const int size = static_cast<int>(list.size() * sizeof(double));
  fwrite(&size, sizeof(int), 1, fp);
  fwrite(list.data(), sizeof(double), list.size(), fp);
}

void FixBagChainSegments::restart(char *buf) {
  std::vector<double> list;
  const std::string problem = core::unpack_record(buf, soilbag::restart_bytes(buf),
                                                  core::RecordStyle::kBagChainSegments, kRestartVersion, list);
  if (!problem.empty()) fail("the restart file's record of this fix " + problem);
  if (list.size() != 1 || !(list[0] == 0.0 || list[0] == 1.0))
    fail("the restart file's record of this fix holds " + std::to_string(list.size()) +
         " values that are not segment contact settings (damaged)");
}

double FixBagChainSegments::memory_usage() {
  return static_cast<double>(rec_nmax_) * kPerAtom * sizeof(double) +
         static_cast<double>(work_.capacity()) * (sizeof(Work) + sizeof(core::SegmentContact2D)) +
         static_cast<double>(grid_xy_.capacity()) * sizeof(double);
}

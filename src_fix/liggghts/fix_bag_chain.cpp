/* fix bag/chain: chains of parallel-bonded particles for LIGGGHTS 3.8.

   MPI design.  Each bond is computed from identical data by every rank that owns
   one of its atoms, always with A the atom of lower ID and B the other, so the
   arithmetic (and its result, to the last bit) does not depend on which rank
   computes it; each rank applies the force and torque to the atoms it owns.  A
   bond inside one rank is computed once, a bond spanning two ranks on both, and
   no force ever has to be sent back to the owner of a ghost atom (granular decks
   run with `newton off`, where the engine would not do it).  The bond's state
   (shear force, moment, direction, broken flag) lives in per-atom slots of both
   its atoms, identical copies that migrate with them (grow/copy/exchange/restart
   callbacks); the reference lengths are global (every rank holds all, they never
   change).  Outputs count each bond once, on the rank owning its lower-ID atom.
   Bond forces are added in pre_force(), before the pair forces and before every
   post_force fix, so fixes such as damping/cundall always see them.  */

#include "fix_bag_chain.h"

#include <mpi.h>


#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <unordered_map>

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix_bag_chain_segments.h"
#include "group.h"
#include "memory.h"
#include "modify.h"
#include "neighbor.h"
#include "restart_check.h"
#include "restart_record.h"
#include "style_args.h"
#include "update.h"

using namespace LAMMPS_NS;
using namespace FixConst;
namespace core = soilbag::core;

// (inside LAMMPS_NS, so that fmt() below is found before the namespace fmt
// that LAMMPS' headers bring into the global scope)
namespace LAMMPS_NS {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kRecordVersion = 1;  // format of the global and per-atom restart records
// A bond longer than this many times its atoms' contact distance (or its given
// reference length) when the fix is defined joins atoms that are not neighbours.
constexpr double kNeighbourFactor = 2.0;

// Moment-of-inertia prefactor of fix nve/sphere: disk in 2D, sphere in 3D.
double inertia_factor(bool three_d) { return three_d ? 0.4 : 0.5; }

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

// Entries of one block of the global vector (see the doc page).
enum Entry {
  kTMean, kTMin, kTMax, kLength, kLength0, kDeltaL, kWidth, kHeight, kArea, kXc, kYc, kBrokenCount, kSlackCount,
  kEnergy
};

}  // namespace
}  // namespace LAMMPS_NS

/* ---------------------------------------------------------------------- */

FixBagChain::FixBagChain(LAMMPS *lmp, int narg, char **arg)
    : soilbag::StyleFix(lmp, narg, arg), lambda_(1.0), thickness_(1.0), dt_warn_(0.5), local_every_(0), leak_every_(0),
      leak_groupbit_(0), leak_stretch_(-1.0), leak_error_(false), leak_fp_(nullptr),
      three_d_(domain->dimension == 3), creating_segments_(false), slots_(nullptr), slots_nmax_(0),
      periodic_(domain->xperiodic || domain->yperiodic || (three_d_ && domain->zperiodic)), stats_valid_(false),
      dt_limit_(kInf), local_rows_max_(0) {
  const soilbag::StyleArgs args(lmp, "Fix", "bag/chain", id);
  if (narg < 6)
    fail("expected 'fix ID group bag/chain kn ks chain ids|file ... [keyword value ...]', got " +
         std::to_string(narg - 3) + " argument(s) after the style name");
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    fail("needs per-atom radius, mass, omega and torque (atom_style granular or sphere)");
  if (!atom->tag_enable || atom->map_style == 0)
    fail("needs atom IDs and an atom map: put 'atom_modify map array' before the box is created");

  law_.kn = args.number(arg[3], "kn");
  if (!(law_.kn > 0.0)) fail(std::string("kn must be > 0, got ") + arg[3]);
  law_.ks = args.number(arg[4], "ks");
  if (!(law_.ks >= 0.0)) fail(std::string("ks must be >= 0, got ") + arg[4]);

  std::vector<std::vector<long>> chain_ids;
  int iarg = 5;
  auto yes_no = [&](const char *key) {
    args.need(iarg, narg, 1, key, "'yes' or 'no'");
    const char *v = arg[iarg + 1];
    if (!std::strcmp(v, "yes")) return true;
    if (!std::strcmp(v, "no")) return false;
    fail(std::string("keyword '") + key + "' needs 'yes' or 'no', got '" + v + "'");
  };
  auto positive = [&](const char *key, const char *s) {
    const double v = args.number(s, std::string("keyword '") + key + "'");
    if (!(v > 0.0)) fail(std::string("keyword '") + key + "' must be > 0, got " + s);
    return v;
  };
  while (iarg < narg) {
    const char *key = arg[iarg];
    if (!std::strcmp(key, "chain")) {
      parse_chain(iarg, narg, arg, chain_ids);
    } else if (!std::strcmp(key, "lambda")) {
      args.need(iarg, narg, 1, key, "a value");
      lambda_ = positive(key, arg[iarg + 1]);
      iarg += 2;
    } else if (!std::strcmp(key, "thickness")) {
      args.need(iarg, narg, 1, key, "a value");
      if (three_d_) fail("keyword 'thickness' applies only in 2D (dimension 2)");
      thickness_ = positive(key, arg[iarg + 1]);
      iarg += 2;
    } else if (!std::strcmp(key, "tension_only")) {
      law_.tension_only = yes_no(key);
      iarg += 2;
    } else if (!std::strcmp(key, "strength")) {
      args.need(iarg, narg, 2, key, "'sigma_c tau_c'");
      // 'none': no limit of that kind (a fabric that tears in tension only); inf is not a value
      law_.sigma_c = std::strcmp(arg[iarg + 1], "none") ? positive("strength sigma_c", arg[iarg + 1]) : kInf;
      law_.tau_c = std::strcmp(arg[iarg + 2], "none") ? positive("strength tau_c", arg[iarg + 2]) : kInf;
      if (!law_.breakable()) fail("keyword 'strength none none' gives no strength: drop the keyword for unbreakable bonds");
      iarg += 3;
    } else if (!std::strcmp(key, "damping")) {
      args.need(iarg, narg, 1, key, "a value");
      law_.beta = args.number(arg[iarg + 1], "keyword 'damping'");
      if (!(law_.beta >= 0.0)) fail(std::string("keyword 'damping' must be >= 0, got ") + arg[iarg + 1]);
      iarg += 2;
    } else if (!std::strcmp(key, "dtcheck")) {
      args.need(iarg, narg, 1, key, "a fraction in (0,1] or 'off'");
      const char *v = arg[iarg + 1];
      if (!std::strcmp(v, "off")) {
        dt_warn_ = 0.0;
      } else {
        double f = 0.0;
        if (!soilbag::parse_double(v, f) || !(f > 0.0 && f <= 1.0))
          fail(std::string("keyword 'dtcheck' needs a fraction in (0,1] or 'off', got '") + v + "'");
        dt_warn_ = f;
      }
      iarg += 2;
    } else if (!std::strcmp(key, "local")) {
      args.need(iarg, narg, 1, key, "a number of steps");
      local_every_ = static_cast<int>(args.integer(arg[iarg + 1], "keyword 'local'", 0, soilbag::kMaxInt));
      iarg += 2;
    } else if (!std::strcmp(key, "leak")) {
      args.need(iarg, narg, 2, key, "'N group-ID' (group-ID 'none': bonds only)");
      const long n = args.integer(arg[iarg + 1], "keyword 'leak'", LONG_MIN, soilbag::kMaxInt);
      if (n < 1) fail(std::string("keyword 'leak' needs N >= 1 steps, got ") + arg[iarg + 1]);
      leak_every_ = static_cast<int>(n);
      leak_group_ = std::strcmp(arg[iarg + 2], "none") ? arg[iarg + 2] : "";
      if (!leak_group_.empty() && group->find(arg[iarg + 2]) < 0)
        fail(std::string("keyword 'leak': group '") + arg[iarg + 2] + "' does not exist");
      if (!leak_group_.empty() && three_d_)
        fail("keyword 'leak' with a group is for 2D (the test is inside the polygon of a closed chain)");
      iarg += 3;
    } else if (!std::strcmp(key, "leak_stretch")) {
      args.need(iarg, narg, 1, key, "a bond strain > 0");
      leak_stretch_ = positive(key, arg[iarg + 1]);
      iarg += 2;
    } else if (!std::strcmp(key, "leak_file")) {
      args.need(iarg, narg, 1, key, "a file path");
      leak_file_ = arg[iarg + 1];
      iarg += 2;
    } else if (!std::strcmp(key, "lengths")) {
      args.need(iarg, narg, 1, key, "the path of a file of reference lengths, one per bond");
      lengths_file_ = arg[iarg + 1];
      const std::string text = read_text(lengths_file_, "keyword 'lengths': cannot read the reference lengths file");
      std::string error;
      lengths_given_.clear();
      if (!core::parse_length_list(text, lengths_given_, error))
        fail("keyword 'lengths': reference lengths file '" + lengths_file_ + "', " + error);
      iarg += 2;
    } else if (!std::strcmp(key, "chains_file")) {
      args.need(iarg, narg, 2, key, "'N path' (a row per chain every N steps)");
      chains_every_ = static_cast<int>(args.integer(arg[iarg + 1], "keyword 'chains_file'", 1, soilbag::kMaxInt));
      chains_file_ = arg[iarg + 2];
      iarg += 3;
    } else if (!std::strcmp(key, "leak_action")) {
      args.need(iarg, narg, 1, key, "'warn' or 'error'");
      const char *v = arg[iarg + 1];
      if (!std::strcmp(v, "warn")) leak_error_ = false;
      else if (!std::strcmp(v, "error")) leak_error_ = true;
      else fail(std::string("keyword 'leak_action' needs 'warn' or 'error', got '") + v + "'");
      iarg += 2;
    } else if (!std::strcmp(key, "segments")) {
      // the law is parsed and checked by fix bag/chain/segments (created in post_create)
      const int n = FixBagChainSegments::count_args(iarg + 1, narg, arg);
      if (n == 0) fail("keyword 'segments' needs 'type T kn value [kt value] [mu value] [gamman value] [gammat value]'");
      segment_args_.assign(arg + iarg + 1, arg + iarg + 1 + n);
      iarg += 1 + n;
    } else {
      fail(std::string("unknown keyword '") + key + "'");
    }
  }
  if (!segment_args_.empty()) {
    if (three_d_) fail("keyword 'segments' is for 2D (dimension 2)");
    if (law_.breakable())
      fail("keyword 'segments' needs unbreakable bonds (a broken bond's segment would stay): drop 'strength'");
    if (periodic_)
      fail("keyword 'segments' does not support periodic boundaries in x or y (use 'boundary f f p' or 'f f f')");
  }
  if (leak_every_ > 0 && leak_group_.empty() && !(leak_stretch_ > 0.0))
    fail("keyword 'leak N none' checks the bonds only and needs 'leak_stretch' (the strain limit)");
  if (chain_ids.empty()) fail("needs at least one 'chain ids first last closed|open' or 'chain file path closed|open'");
  if (!leak_file_.empty() && leak_every_ == 0) fail("keyword 'leak_file' needs the leak check (keyword 'leak N group-ID')");

  if (!lengths_file_.empty())
    for (size_t c = 0; c < chains_.size(); ++c)
      if (chains_[c].length > 0.0)
        fail("chain " + std::to_string(c + 1) + " has 'length' and keyword 'lengths' gives every bond's: give one");
  // topology: flat atom list, bonds in chain order
  std::unordered_map<long, int> chain_of;
  for (size_t c = 0; c < chain_ids.size(); ++c) {
    Chain &ch = chains_[c];
    ch.first_atom = static_cast<int>(atoms_.size());
    ch.natoms = static_cast<int>(chain_ids[c].size());
    ch.first_bond = static_cast<int>(bonds_.size());
    ch.nbonds = ch.closed ? ch.natoms : ch.natoms - 1;
    for (long tag : chain_ids[c]) {
      if (tag > std::numeric_limits<int>::max()) fail("atom ID " + std::to_string(tag) + " is too large");
      auto seen = chain_of.emplace(tag, static_cast<int>(c));
      if (!seen.second)
        fail("atom ID " + std::to_string(tag) + " is in chain " + std::to_string(seen.first->second + 1) +
             " and chain " + std::to_string(c + 1) + "; a particle may belong to one chain only");
      atoms_.push_back(static_cast<int>(tag));
    }
    for (int k = 0; k < ch.nbonds; ++k) {
      Bond b;
      b.pa = ch.first_atom + k;
      b.pb = ch.first_atom + (k + 1) % ch.natoms;
      b.lo = std::min(atoms_[b.pa], atoms_[b.pb]);
      b.hi = std::max(atoms_[b.pa], atoms_[b.pb]);
      b.lo_first = atoms_[b.pa] == b.lo;
      b.chain = static_cast<int>(c);
      bonds_.push_back(b);
    }
  }

  check_other_chains();
  if (!lengths_file_.empty() && lengths_given_.size() != bonds_.size())
    fail("keyword 'lengths': the file '" + lengths_file_ + "' gives " + std::to_string(lengths_given_.size()) +
         " reference length(s), but the chains have " + std::to_string(bonds_.size()) +
         " bonds (one length per bond, in bond order: chain by chain as given, atoms 1-2, 2-3, ..., and the "
         "closing bond of a closed chain)");

  // every chain atom must exist once and be in the group; reference lengths
  const std::vector<double> g = gather_atoms();
  for (size_t c = 0; c < chains_.size(); ++c)
    for (int k = chains_[c].first_atom; k < chains_[c].first_atom + chains_[c].natoms; ++k) {
      const std::string renumbered = " (if atoms were deleted with 'delete_atoms ... compress yes' after the "
                                     "chain's IDs were chosen, the IDs now name other particles)";
      if (g[7 * k + 5] < 0.5)
        fail("chain " + std::to_string(c + 1) + ": atom ID " + std::to_string(atoms_[k]) + " does not exist" +
             renumbered);
      if (g[7 * k + 6] < 0.5)
        fail("chain " + std::to_string(c + 1) + ": atom ID " + std::to_string(atoms_[k]) + " is not in group '" +
             group->names[igroup] + "'" + renumbered);
    }
  r0_.resize(bonds_.size());
  std::vector<double> dirs(3 * bonds_.size()), lengths(bonds_.size());
  for (size_t b = 0; b < bonds_.size(); ++b) {
    double d[3];
    for (int k = 0; k < 3; ++k) d[k] = g[7 * bonds_[b].pb + k] - g[7 * bonds_[b].pa + k];
    min_image(d);
    const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    const double given = lengths_given_.empty() ? chains_[bonds_[b].chain].length : lengths_given_[b];
    r0_[b] = given > 0.0 ? given : r;
    lengths[b] = r;
    if (!(r > 0.0)) fail(bond_name(b) + ": the two atoms are at the same position");
    const double sign = bonds_[b].lo_first ? 1.0 : -1.0;  // direction from lo to hi
    for (int k = 0; k < 3; ++k) dirs[3 * b + k] = sign * d[k] / r;
  }

  // consecutive IDs that are not neighbours: a numbering that changed since the
  // IDs were chosen.  A bond is suspect when it is longer than kNeighbourFactor
  // times the largest of its atoms' contact distance, the chain's reference length
  // and the chain's median bond length (a chain of widely spaced particles, as a
  // coarse bag with segment contacts, is not renumbered).
  std::vector<double> median(chains_.size(), 0.0);
  for (size_t c = 0; c < chains_.size(); ++c) {
    std::vector<double> l(lengths.begin() + chains_[c].first_bond,
                          lengths.begin() + chains_[c].first_bond + chains_[c].nbonds);
    if (l.empty()) continue;
    std::nth_element(l.begin(), l.begin() + l.size() / 2, l.end());
    median[c] = l[l.size() / 2];
  }
  for (size_t b = 0; b < bonds_.size(); ++b) {
    const double r = lengths[b];
    const double given = lengths_given_.empty() ? chains_[bonds_[b].chain].length : lengths_given_[b];
    const double contact = g[7 * bonds_[b].pa + 3] + g[7 * bonds_[b].pb + 3];
    const double typical = std::max(median[bonds_[b].chain], given);
    const double limit = kNeighbourFactor * std::max(contact, typical);
    if (contact > 0.0 && !(r <= limit))  // (radius 0 is init()'s error)
      fail("chain " + std::to_string(bonds_[b].chain + 1) + ": atoms " + std::to_string(atoms_[bonds_[b].pa]) +
           " and " + std::to_string(atoms_[bonds_[b].pb]) + ", consecutive in the chain, are " + fmt(r) +
           " m apart, more than " + fmt(kNeighbourFactor) + " times " +
           (typical > contact ? (given >= median[bonds_[b].chain] ? "the chain's reference length "
                                                                  : "the chain's median bond length ")
                              : "their contact distance r_a + r_b = ") +
           fmt(std::max(contact, typical)) + " m, so they are not neighbours: were atoms renumbered "
           "(delete_atoms ... compress yes) or deleted after the chain's IDs were chosen? Give the chain the "
           "current IDs of its particles, in order");
  }

  // state slots, initialised on the owners of both atoms of each bond
  grow_arrays(atom->nmax);
  atom->add_callback(0);  // grow/copy/exchange
  atom->add_callback(1);  // restart
  for (int i = 0; i < atom->nlocal; ++i) set_arrays(i);
  for (size_t b = 0; b < bonds_.size(); ++b)
    for (int tag : {bonds_[b].lo, bonds_[b].hi}) {
      const int i = local_index(tag);
      if (i < 0 || i >= atom->nlocal) continue;
      double *s = slots_[i][kIndex] == 0.0 ? slots_[i] : slots_[i] + kSlot;
      std::fill(s, s + kSlot, 0.0);
      s[kIndex] = static_cast<double>(b + 1);
      for (int k = 0; k < 3; ++k) s[kDir3D + k] = dirs[3 * b + k];
      s[kLastLength] = lengths[b];
    }
  soilbag::reserve_exchange(this, lmp, kPerAtom + 1);

  scalar_flag = 1;
  vector_flag = 1;
  size_vector = kBlock * (1 + (chains_.size() > 1 ? static_cast<int>(chains_.size()) : 0)) + kLeakEntries;
  std::fill(leak_count_, leak_count_ + kLeakEntries, 0.0);
  if (!leak_file_.empty())
    leak_fp_ = open_table(leak_file_, "leak_file",
                          "# fix bag/chain " + std::string(id) +
                              ": leak events (the first detection of each particle or bond)\n"
                              "# kind 1: a particle of group '" + leak_group_ +
                              "' whose centre is outside every closed chain (id: its atom ID; x y: its centre); kind "
                              "2: a bond beyond its leak limit (id: bond index; id1 id2: its atoms in chain order; x "
                              "y: its midpoint; strain and limit: (r - r0)/r0); kind 3: a bond broke (id: bond index; "
                              "id1 id2: its atoms; x y: its midpoint; strain: (r - r0)/r0 at the break; limit: "
                              "sigma/sigma_c at the break, below 1 when it broke in shear)\n"
                              "# step[-] kind[-] id[-] id1[-] id2[-] x[m] y[m] strain[-] limit[-]\n");
  if (!chains_file_.empty())
    chains_fp_ = open_table(chains_file_, "chains_file",
                            "# fix bag/chain " + std::string(id) + ": every chain (bag) every " +
                                std::to_string(chains_every_) +
                                " steps; tension over its intact bonds; L, L0: its length and reference length; "
                                "strain (L - L0)/L0; width, height, area, centre: of the polygon of its particle "
                                "centres; broken, slack: bond counts\n"
                                "# step[-] chain[-] T_mean[N/m] T_min[N/m] T_max[N/m] L[m] L0[m] strain[-] width[m] "
                                "height[m] area[m^2] xc[m] yc[m] broken[-] slack[-]\n");
  if (leak_every_ > 0 || chains_every_ > 0) {
    // end_of_step every gcd of the two intervals; each output checks its own
    int a = leak_every_ > 0 ? leak_every_ : chains_every_, b = chains_every_ > 0 ? chains_every_ : leak_every_;
    while (b) { const int t = a % b; a = b; b = t; }
    nevery = a;
  }
  if (leak_every_ > 0) {
    in_chain_.assign(*std::max_element(atoms_.begin(), atoms_.end()) + 1, 0);
    for (int tag : atoms_) in_chain_[tag] = 1;
  }
  vector_.assign(size_vector, 0.0);
  global_freq = 1;
  extscalar = 0;
  extvector = 0;
  restart_global = 1;
  restart_peratom = 1;
  if (local_every_ > 0) {
    local_flag = 1;
    size_local_cols = 13;
    size_local_rows = 0;
    local_freq = local_every_;
  }
}

// The segment contacts live in their own fix (its own callbacks and restart
// record), created here, after this fix is in the list, with the ID <ID>_segments.
void FixBagChain::post_create() {
  check_restart_ids();
  create_segments();
}

void FixBagChain::create_segments() {
  if (segment_args_.empty()) return;
  const std::string sid = std::string(id) + "_segments";
  std::vector<std::string> words = {sid, group->names[igroup], "bag/chain/segments", id};
  words.insert(words.end(), segment_args_.begin(), segment_args_.end());
  std::vector<char *> argv;
  for (std::string &w : words) argv.push_back(&w[0]);
  creating_segments_ = true;
  modify->add_fix(static_cast<int>(argv.size()), argv.data());
  creating_segments_ = false;
}

// The companion goes with this fix: LIGGGHTS calls pre_delete() before it
// deletes a fix (unfix, a redefinition, the end); LAMMPS has no such hook, so
// the destructor deletes it there.  Modify::delete_fix() may be re-entered from
// a fix's destructor: the companion is later in the fix list than this fix
// (created after it), so deleting it moves no entry at or before this fix's.
void FixBagChain::delete_segments() {
  if (segment_args_.empty()) return;
  const std::string sid = std::string(id) + "_segments";
  if (modify->find_fix(sid.c_str()) >= 0) modify->delete_fix(sid.c_str());
}

#if SOILBAG_ENGINE_LIGGGHTS
void FixBagChain::pre_delete(bool) { delete_segments(); }
#endif

FixBagChain::~FixBagChain() {
#if SOILBAG_ENGINE_LAMMPS
  delete_segments();
#endif
  atom->delete_callback(id, 0);
  atom->delete_callback(id, 1);
  memory->destroy(slots_);
  if (array_local) memory->destroy(array_local);
  if (leak_fp_) std::fclose(leak_fp_);
  if (chains_fp_) std::fclose(chains_fp_);
}

int FixBagChain::setmask() { return PRE_FORCE | (leak_every_ > 0 || chains_every_ > 0 ? END_OF_STEP : 0); }

void FixBagChain::fail(const std::string &msg) const {
  soilbag::StyleArgs(lmp, "Fix", "bag/chain", id).fail(msg);
}

// `chain ids first last closed|open [length L]` or `chain file path closed|open [length L]`
// An output table opened on rank 0 with its header (nullptr elsewhere); fails (collectively)
// naming the keyword and the path when it cannot be opened.
FILE *FixBagChain::open_table(const std::string &path, const char *keyword, const std::string &header) const {
  FILE *fp = nullptr;
  int ok = 1;
  if (comm->me == 0) {
    fp = std::fopen(path.c_str(), "w");
    if (!fp) ok = 0;
    else {
      std::fputs(header.c_str(), fp);
      std::fflush(fp);
    }
  }
  MPI_Bcast(&ok, 1, MPI_INT, 0, world);
  if (!ok) fail(std::string("keyword '") + keyword + "': cannot open '" + path + "' for writing");
  return fp;
}

// The text of a file read on rank 0 and broadcast; fails (collectively) with
// `what` and the path when it cannot be read.
std::string FixBagChain::read_text(const std::string &path, const std::string &what) const {
  std::string text;
  int ok = 1;
  if (comm->me == 0) {
    std::ifstream in(path);
    if (!in) ok = 0;
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  MPI_Bcast(&ok, 1, MPI_INT, 0, world);
  if (!ok) fail(what + " '" + path + "'");
  long size = static_cast<long>(text.size());
  MPI_Bcast(&size, 1, MPI_LONG, 0, world);
  text.resize(size);
  if (size > 0) MPI_Bcast(&text[0], static_cast<int>(size), MPI_CHAR, 0, world);
  return text;
}

void FixBagChain::parse_chain(int &iarg, int narg, char **arg, std::vector<std::vector<long>> &ids) {
  const soilbag::StyleArgs args(lmp, "Fix", "bag/chain", id);
  const std::string usage = "'ids first last closed|open' or 'file path closed|open'";
  args.need(iarg, narg, 1, "chain", usage);
  const std::string label = "chain " + std::to_string(ids.size() + 1);
  std::vector<long> list;
  int next;
  if (!std::strcmp(arg[iarg + 1], "ids")) {
    args.need(iarg, narg, 4, "chain", usage);
    long first = 0, last = 0;
    for (int k = 0; k < 2; ++k) {
      long &v = k == 0 ? first : last;
      if (!soilbag::parse_long(arg[iarg + 2 + k], v) || v < 1)
        fail(label + ": atom IDs must be integers >= 1, got '" + arg[iarg + 2 + k] + "'");
      if (v > soilbag::kMaxInt)
        fail(label + ": atom ID " + arg[iarg + 2 + k] + " is beyond the largest atom ID " +
             std::to_string(soilbag::kMaxInt));
    }
    if (std::labs(last - first) + 1 > atom->natoms)
      fail(label + ": the ID range " + arg[iarg + 2] + ".." + arg[iarg + 3] + " is longer than the number of atoms (" +
           std::to_string(atom->natoms) + ")");
    const long step = last >= first ? 1 : -1;
    for (long t = first;; t += step) {
      list.push_back(t);
      if (t == last) break;
    }
    next = iarg + 4;
  } else if (!std::strcmp(arg[iarg + 1], "file")) {
    args.need(iarg, narg, 3, "chain", usage);
    const char *path = arg[iarg + 2];
    const std::string text = read_text(path, label + ": cannot read the ID file");
    std::string error;
    if (!core::parse_id_list(text, list, error)) fail(label + ": ID file '" + std::string(path) + "', " + error);
    next = iarg + 3;
  } else {
    fail("keyword 'chain' needs " + usage + ", got '" + arg[iarg + 1] + "'");
  }
  const char *mode = arg[next];
  Chain ch{};
  if (!std::strcmp(mode, "closed")) ch.closed = true;
  else if (!std::strcmp(mode, "open")) ch.closed = false;
  else fail(label + ": expected 'closed' or 'open', got '" + mode + "'");
  ++next;
  ch.length = -1.0;
  if (next < narg && !std::strcmp(arg[next], "length")) {
    if (next + 1 >= narg) fail(label + ": 'length' needs a value");
    const double v = args.number(arg[next + 1], label + ": length");
    if (!(v > 0.0)) fail(label + ": length must be > 0, got " + arg[next + 1]);
    ch.length = v;
    next += 2;
  }
  const std::string problem = core::chain_problem(list, ch.closed);
  if (!problem.empty()) fail(label + ": " + problem);
  ids.push_back(list);
  chains_.push_back(ch);
  iarg = next;
}

// Two fixes bag/chain on the same atoms would bond them twice (each checks its
// own springs only): a particle may belong to one chain of one fix.
void FixBagChain::check_other_chains() const {
  std::unordered_map<int, int> mine;  // atom ID -> chain (1-based)
  for (int c = 0; c < chain_count(); ++c)
    for (int k = chains_[c].first_atom; k < chains_[c].first_atom + chains_[c].natoms; ++k) mine[atoms_[k]] = c + 1;
  for (int f = 0; f < modify->nfix; ++f) {
    auto *other = modify->fix[f] ? dynamic_cast<FixBagChain *>(modify->fix[f]) : nullptr;
    if (!other || other == this) continue;
    for (int c = 0; c < other->chain_count(); ++c)
      for (int tag : other->chain_ids(c)) {
        auto it = mine.find(tag);
        if (it == mine.end()) continue;
        fail("atom ID " + std::to_string(tag) + " is in chain " + std::to_string(it->second) +
             " of this fix and in chain " + std::to_string(c + 1) + " of fix bag/chain " + other->id +
             "; a particle may belong to one chain of one fix bag/chain only (two fixes on the same atoms "
             "bond them twice)");
      }
  }
}

int FixBagChain::local_index(int tag) const {
  if (tag < 1 || tag > atom->map_tag_max) return -1;
  return atom->map(tag);
}

// Slot of owned atom i that holds bond `bond`, -1 if none.
int FixBagChain::find_slot(int i, int bond) const {
  for (int s = 0; s < kSlots; ++s)
    if (slots_[i][s * kSlot + kIndex] == static_cast<double>(bond + 1)) return s;
  return -1;
}

// Per chain atom, summed over ranks: x y z radius mass owned ingroup.
std::vector<double> FixBagChain::gather_atoms() const {
  const int n = static_cast<int>(atoms_.size());
  std::vector<double> mine(7 * n, 0.0), all(7 * n, 0.0);
  for (int k = 0; k < n; ++k) {
    const int i = local_index(atoms_[k]);
    if (i < 0 || i >= atom->nlocal) continue;
    double *p = &mine[7 * k];
    p[0] = atom->x[i][0];
    p[1] = atom->x[i][1];
    p[2] = atom->x[i][2];
    p[3] = atom->radius[i];
    p[4] = atom->rmass[i];
    p[5] = 1.0;
    p[6] = (atom->mask[i] & groupbit) ? 1.0 : 0.0;
  }
  MPI_Allreduce(mine.data(), all.data(), 7 * n, MPI_DOUBLE, MPI_SUM, world);
  return all;
}

void FixBagChain::min_image(double *d) const {
  if (periodic_) domain->minimum_image(d);
}

// Contiguous centres of one chain (x y z per atom) from gathered data: each
// next atom is placed at the minimum image of its offset from the previous one.
void FixBagChain::unwrap_chain(const std::vector<double> &g, int c, std::vector<double> &p) const {
  const Chain &ch = chains_[c];
  p.resize(3 * ch.natoms);
  for (int k = 0; k < ch.natoms; ++k) {
    const double *x = &g[7 * (ch.first_atom + k)];
    if (k == 0) {
      for (int m = 0; m < 3; ++m) p[m] = x[m];
      continue;
    }
    double d[3];
    for (int m = 0; m < 3; ++m) d[m] = x[m] - g[7 * (ch.first_atom + k - 1) + m];
    min_image(d);
    for (int m = 0; m < 3; ++m) p[3 * k + m] = p[3 * (k - 1) + m] + d[m];
  }
}

std::string FixBagChain::bond_name(int b) const {
  return "bond " + std::to_string(b + 1) + " of chain " + std::to_string(bonds_[b].chain + 1) + " (atoms " +
         std::to_string(atoms_[bonds_[b].pa]) + "-" + std::to_string(atoms_[bonds_[b].pb]) + ")";
}

/* ---------------------------------------------------------------------- */

void FixBagChain::init() {
  if (std::strncmp(update->integrate_style, "respa", 5) == 0) fail("run_style respa is not supported");
  if (!comm->ghost_velocity)
    fail("needs the velocities of ghost atoms: add 'communicate single vel yes' before the run");
  check_timestep();
  if (leak_every_ > 0) init_leak_check();
}

// Critical time step of the bond springs (translation and rotation, with the
// particles' real masses and moments of inertia), by the block Gershgorin
// bound of core/timestep.h; warns above dt_warn_ of it, stops at or above it.
void FixBagChain::check_timestep() {
  const std::vector<double> g = gather_atoms();
  const int n = static_cast<int>(atoms_.size());
  for (int k = 0; k < n; ++k)
    if (g[7 * k + 5] < 0.5)
      fail("atom ID " + std::to_string(atoms_[k]) + " of a chain no longer exists (deleted, e.g. by delete_atoms, "
           "or lost: left the box); the bag cannot continue without it");
  for (int k = 0; k < n; ++k)
    if (!(g[7 * k + 3] > 0.0 && g[7 * k + 4] > 0.0 && std::isfinite(g[7 * k + 3]) && std::isfinite(g[7 * k + 4])))
      fail("atom ID " + std::to_string(atoms_[k]) + " of a chain needs radius > 0 and mass > 0");
  const double c = inertia_factor(three_d_);
  std::vector<core::DofRow> trans, rot;
  trans.reserve(n);
  rot.reserve(n);
  for (int k = 0; k < n; ++k) {
    trans.emplace_back(g[7 * k + 4]);
    rot.emplace_back(c * g[7 * k + 4] * g[7 * k + 3] * g[7 * k + 3]);
  }
  for (size_t b = 0; b < bonds_.size(); ++b) {
    const int a = bonds_[b].pa, e = bonds_[b].pb;
    double d[3];
    for (int m = 0; m < 3; ++m) d[m] = g[7 * e + m] - g[7 * a + m];
    min_image(d);
    const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    const double ra = g[7 * a + 3], rb = g[7 * e + 3];
    const core::BondSection s = three_d_ ? core::bond_section_3d(ra, rb, lambda_)
                                         : core::bond_section_2d(ra, rb, lambda_, thickness_);
    double la, lb;
    core::bond_lever_arms(r, ra, rb, la, lb);
    core::add_bond_rows(core::bond_blocks(law_, s, la, lb), trans[a], rot[a], trans[e], rot[e]);
  }
  core::TimestepLimit limit;
  for (int k = 0; k < n; ++k) {
    limit.consider(core::verlet_limit(trans[k].omega2_bound(), law_.beta),
                   "translation of atom ID " + std::to_string(atoms_[k]));
    limit.consider(core::verlet_limit(rot[k].omega2_bound(), law_.beta),
                   "rotation of atom ID " + std::to_string(atoms_[k]));
  }
  dt_limit_ = limit.dt;
  dt_what_ = limit.what;
  // a scene-wide check (fix timestep/critical) covers the bonds with all other springs on the same particles
  for (int k = 0; k < modify->nfix; ++k)
    if (!std::strcmp(modify->fix[k]->style, soilbag::kSceneTimestepStyle)) return;
  const double dt = update->dt;
  if (comm->me == 0) {
    const std::string text = "Fix bag/chain " + std::string(id) + ": critical time step of the bonds " +
                             fmt(dt_limit_) + " s (" + dt_what_ + "); the time step " + fmt(dt) + " s is " +
                             fmt(dt / dt_limit_) + " of it\n";
    if (screen) fputs(text.c_str(), screen);
    if (logfile) fputs(text.c_str(), logfile);
  }
  if (!(dt_warn_ > 0.0)) return;
  const core::TimestepVerdict v = core::judge_timestep(dt, dt_limit_, dt_warn_);
  if (v == core::TimestepVerdict::kUnstable)
    fail("the time step " + fmt(dt) + " s is at or above the stable limit " + fmt(dt_limit_) +
         " s of the bond springs (" + dt_what_ + "); reduce the time step");
  if (v == core::TimestepVerdict::kWarn && comm->me == 0) {
    const std::string text = "Fix bag/chain " + std::string(id) + ": the time step " + fmt(dt) + " s is above " +
                             fmt(dt_warn_) + " of the stable limit " + fmt(dt_limit_) + " s of the bond springs (" +
                             dt_what_ + ")";
    soilbag::warning(lmp, FLERR, text);
  }
}

/* ---------------------------------------------------------------------- */
// Leak check: atoms of the leak group whose centre is outside every closed
// chain's centre polygon, and bonds longer than their limit length.

// Limit lengths (at every run: the particles may have grown between runs).
void FixBagChain::init_leak_check() {
  leak_groupbit_ = 0;
  double dmin = kInf;
  if (!leak_group_.empty()) {
    const int g = group->find(leak_group_.c_str());
    if (g < 0) fail("keyword 'leak': group '" + leak_group_ + "' does not exist");
    leak_groupbit_ = group->bitmask[g];
    if (std::none_of(chains_.begin(), chains_.end(), [](const Chain &c) { return c.closed; }))
      fail("keyword 'leak' with group '" + leak_group_ + "' needs a closed chain (a bag) to stay in");
    double mine = kInf;
    for (int i = 0; i < atom->nlocal; ++i)
      if ((atom->mask[i] & leak_groupbit_) && !(atom->tag[i] < static_cast<int>(in_chain_.size()) && in_chain_[atom->tag[i]]))
        mine = std::min(mine, 2.0 * atom->radius[i]);
    MPI_Allreduce(&mine, &dmin, 1, MPI_DOUBLE, MPI_MIN, world);
    if (!std::isfinite(dmin) && !(leak_stretch_ > 0.0))
      fail("keyword 'leak': group '" + leak_group_ + "' has no particle outside the chains, so no default 'leak_stretch'");
  }
  const std::vector<double> g = gather_atoms();
  leak_length_.resize(bonds_.size());
  // with the segment contacts a stretched bond opens no gap: the gap rule does not apply
  for (size_t b = 0; b < bonds_.size(); ++b)
    leak_length_[b] = leak_stretch_ > 0.0        ? r0_[b] * (1.0 + leak_stretch_)
                      : !segment_args_.empty() ? kInf
                                               : g[7 * bonds_[b].pa + 3] + g[7 * bonds_[b].pb + 3] + dmin;
}

void FixBagChain::end_of_step() {
  const bigint step = update->ntimestep;
  if (leak_every_ > 0 && step % leak_every_ == 0) check_leaks();
  if (chains_every_ > 0 && step % chains_every_ == 0) write_chains();
}

// One row per chain (collective: the statistics gather the chains).
void FixBagChain::write_chains() {
  ensure_stats();
  if (comm->me != 0 || !chains_fp_) return;
  for (int c = 0; c < chain_count(); ++c) {
    const double *v = &vector_[chain_count() > 1 ? kBlock * (c + 1) : 0];
    std::fprintf(chains_fp_, "%ld %d %.10g %.10g %.10g %.12g %.12g %.10g %.10g %.10g %.10g %.10g %.10g %d %d\n",
                 static_cast<long>(update->ntimestep), c + 1, v[kTMean], v[kTMin], v[kTMax], v[kLength], v[kLength0],
                 v[kLength0] > 0.0 ? v[kDeltaL] / v[kLength0] : 0.0, v[kWidth], v[kHeight], v[kArea], v[kXc],
                 v[kYc], static_cast<int>(v[kBrokenCount]), static_cast<int>(v[kSlackCount]));
  }
  std::fflush(chains_fp_);
}

void FixBagChain::check_leaks() {
  // this rank's findings: atoms (ID, x, y) and bonds (index, length, midpoint x, y); the largest strain
  std::vector<double> atoms_out, bonds_out;
  double **x = atom->x;
  double strain_max = -kInf;
  for (const Work &w : work_) {
    if (!w.reports() || (w.flags & kFlagBroken)) continue;
    double d[3] = {x[w.j][0] - x[w.i][0], x[w.j][1] - x[w.i][1], x[w.j][2] - x[w.i][2]};
    min_image(d);
    const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    strain_max = std::max(strain_max, r / r0_[w.bond] - 1.0);
    if (r > leak_length_[w.bond])
      bonds_out.insert(bonds_out.end(),
                       {static_cast<double>(w.bond), r, x[w.i][0] + 0.5 * d[0], x[w.i][1] + 0.5 * d[1]});
  }
  double strain_all = -kInf;
  MPI_Allreduce(&strain_max, &strain_all, 1, MPI_DOUBLE, MPI_MAX, world);
  leak_count_[2] = std::isfinite(strain_all) ? strain_all : 0.0;  // no intact bond: 0
  if (leak_groupbit_) {
    const std::vector<double> g = gather_atoms();
    std::vector<std::vector<double>> polygons;
    std::vector<core::ChainShape> boxes;  // each polygon's bounding box: a structure of many bags tests
                                          // each particle against the one or two bags around it, not all
    for (int c = 0; c < chain_count(); ++c) {
      if (!chains_[c].closed) continue;
      polygons.emplace_back();
      unwrap_chain(g, c, polygons.back());
      boxes.push_back(core::chain_shape(polygons.back().data(), chains_[c].natoms, 3, true));
    }
    for (int i = 0; i < atom->nlocal; ++i) {
      const int tag = atom->tag[i];
      if (!(atom->mask[i] & leak_groupbit_) || (tag < static_cast<int>(in_chain_.size()) && in_chain_[tag])) continue;
      bool inside = false;
      for (size_t k = 0; k < polygons.size(); ++k) {
        const std::vector<double> &p = polygons[k];
        double d[3] = {x[i][0] - p[0], x[i][1] - p[1], 0.0};  // the atom's image nearest the polygon
        min_image(d);
        const double px = p[0] + d[0], py = p[1] + d[1];
        if (px < boxes[k].xmin || px > boxes[k].xmax || py < boxes[k].ymin || py > boxes[k].ymax) continue;
        if (core::inside_polygon(p.data(), static_cast<int>(p.size() / 3), 3, px, py)) {
          inside = true;
          break;
        }
      }
      if (!inside) atoms_out.insert(atoms_out.end(), {static_cast<double>(tag), x[i][0], x[i][1]});
    }
  }
  // every rank gets every finding (the lists are short: a leak is an event)
  auto gather = [&](const std::vector<double> &mine) {
    int n = static_cast<int>(mine.size());
    std::vector<int> counts(comm->nprocs), offsets(comm->nprocs, 0);
    MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, world);
    for (int r = 1; r < comm->nprocs; ++r) offsets[r] = offsets[r - 1] + counts[r - 1];
    std::vector<double> all(offsets.back() + counts.back());
    MPI_Allgatherv(mine.data(), n, MPI_DOUBLE, all.data(), counts.data(), offsets.data(), MPI_DOUBLE, world);
    return all;
  };
  const std::vector<double> atoms_all = gather(atoms_out), bonds_all = gather(bonds_out);
  leak_count_[0] = static_cast<double>(atoms_all.size() / 3);
  leak_count_[1] = static_cast<double>(bonds_all.size() / 4);
  report_breaks(gather(breaks_));
  breaks_.clear();
  if (atoms_all.empty() && bonds_all.empty()) return;

  // the new findings, in ID / bond order (identical on every rank)
  std::vector<std::pair<int, std::string>> news_atoms, news_bonds;
  std::vector<double> new_atoms, new_bonds;  // their records for the leak file
  for (size_t k = 0; k < atoms_all.size(); k += 3) {
    const int tag = static_cast<int>(atoms_all[k]);
    if (std::binary_search(leaked_.begin(), leaked_.end(), tag)) continue;
    news_atoms.emplace_back(tag, "atom ID " + std::to_string(tag) + " of group '" + leak_group_ + "' at (" +
                                     fmt(atoms_all[k + 1]) + ", " + fmt(atoms_all[k + 2]) + ")");
    new_atoms.insert(new_atoms.end(), atoms_all.begin() + k, atoms_all.begin() + k + 3);
  }
  for (size_t k = 0; k < bonds_all.size(); k += 4) {
    const int b = static_cast<int>(bonds_all[k]);
    if (std::binary_search(stretched_.begin(), stretched_.end(), b)) continue;
    news_bonds.emplace_back(b, bond_name(b) + " at strain " + fmt(bonds_all[k + 1] / r0_[b] - 1.0) + " (limit " +
                                   fmt(leak_length_[b] / r0_[b] - 1.0) + ")");
    new_bonds.insert(new_bonds.end(), bonds_all.begin() + k, bonds_all.begin() + k + 4);
  }
  if (news_atoms.empty() && news_bonds.empty()) return;
  record_leaks(new_atoms, new_bonds);
  std::sort(news_atoms.begin(), news_atoms.end());
  std::sort(news_bonds.begin(), news_bonds.end());
  auto listing = [](const std::vector<std::pair<int, std::string>> &items) {
    std::string s;
    const size_t shown = std::min<size_t>(items.size(), 5);
    for (size_t k = 0; k < shown; ++k) s += (k ? "; " : "") + items[k].second;
    if (items.size() > shown) s += "; and " + std::to_string(items.size() - shown) + " more";
    return s;
  };
  std::string text = "at step " + std::to_string(static_cast<long>(update->ntimestep)) + ": ";
  if (!news_atoms.empty())
    text += std::to_string(news_atoms.size()) + " particle(s) left the bag (centre outside every closed chain): " +
            listing(news_atoms);
  if (!news_bonds.empty())
    text += std::string(news_atoms.empty() ? "" : "; ") + std::to_string(news_bonds.size()) +
            " bond(s) stretched beyond the leak limit: " + listing(news_bonds);
  if (leak_error_) fail(text);
  if (comm->me == 0) soilbag::warning(lmp, FLERR, "Fix bag/chain " + std::string(id) + ": " + text);
  for (const auto &a : news_atoms) leaked_.push_back(a.first);
  for (const auto &b : news_bonds) stretched_.push_back(b.first);
  std::sort(leaked_.begin(), leaked_.end());
  std::sort(stretched_.begin(), stretched_.end());
}

// The bonds that broke since the last check (every rank holds all): a record each
// in the leak file (kind 3, in step and bond order) and a warning naming them.  A
// break is the modelled tearing of the fabric, not a fault: never an error.
void FixBagChain::report_breaks(const std::vector<double> &all) {
  if (all.empty()) return;
  std::vector<std::pair<std::pair<double, int>, size_t>> order;  // ((step, bond), offset)
  for (size_t k = 0; k < all.size(); k += 7) order.push_back({{all[k + 1], static_cast<int>(all[k])}, k});
  std::sort(order.begin(), order.end());
  std::string text;
  for (size_t n = 0; n < order.size(); ++n) {
    const double *e = &all[order[n].second];
    const int b = static_cast<int>(e[0]);
    const double ratio = law_.sigma_c < kInf ? e[5] / law_.sigma_c : 0.0;
    if (leak_fp_)
      std::fprintf(leak_fp_, "%ld 3 %d %d %d %.12g %.12g %.12g %.12g\n", static_cast<long>(e[1]), b + 1,
                   atoms_[bonds_[b].pa], atoms_[bonds_[b].pb], e[2], e[3], e[4], ratio);
    if (n < 5)
      text += std::string(n ? "; " : "") + bond_name(b) + " at step " + std::to_string(static_cast<long>(e[1])) +
              " (strain " + fmt(e[4]) + ", " + (e[5] >= law_.sigma_c ? "tension" : "shear") + ")";
  }
  if (order.size() > 5) text += "; and " + std::to_string(order.size() - 5) + " more";
  if (leak_fp_) std::fflush(leak_fp_);
  if (comm->me == 0)
    soilbag::warning(lmp, FLERR, "Fix bag/chain " + std::string(id) + ": " + std::to_string(order.size()) +
                                     " bond(s) broke: " + text);
}

// One line per new finding in the leak file (rank 0), sorted by kind and ID.
void FixBagChain::record_leaks(const std::vector<double> &atoms, const std::vector<double> &bonds) {
  if (!leak_fp_) return;
  const long step = static_cast<long>(update->ntimestep);
  std::vector<std::pair<int, size_t>> order;
  for (size_t k = 0; k < atoms.size(); k += 3) order.emplace_back(static_cast<int>(atoms[k]), k);
  std::sort(order.begin(), order.end());
  for (const auto &o : order)
    std::fprintf(leak_fp_, "%ld 1 %d 0 0 %.12g %.12g nan nan\n", step, o.first, atoms[o.second + 1], atoms[o.second + 2]);
  order.clear();
  for (size_t k = 0; k < bonds.size(); k += 4) order.emplace_back(static_cast<int>(bonds[k]), k);
  std::sort(order.begin(), order.end());
  for (const auto &o : order) {
    const int b = o.first;
    std::fprintf(leak_fp_, "%ld 2 %d %d %d %.12g %.12g %.12g %.12g\n", step, b + 1, atoms_[bonds_[b].pa],
                 atoms_[bonds_[b].pb], bonds[o.second + 2], bonds[o.second + 3], bonds[o.second + 1] / r0_[b] - 1.0,
                 leak_length_[b] / r0_[b] - 1.0);
  }
  std::fflush(leak_fp_);
}

/* ---------------------------------------------------------------------- */

// At the start of every run (collective): every chain atom still exists, and
// the atoms that carry bond state are the atoms the chains name.  Atoms are
// deleted, and renumbered (delete_atoms ... compress yes), only between runs.
void FixBagChain::check_chain_ids() {
  const int nlocal = atom->nlocal;
  const int nb = static_cast<int>(bonds_.size());
  int missing = INT_MAX;
  std::vector<int> seen(atoms_.size(), 0), seen_all(atoms_.size(), 0);
  for (size_t k = 0; k < atoms_.size(); ++k) {
    const int i = local_index(atoms_[k]);
    seen[k] = i >= 0 && i < nlocal;
  }
  MPI_Allreduce(seen.data(), seen_all.data(), static_cast<int>(seen.size()), MPI_INT, MPI_MAX, world);
  for (size_t k = 0; k < atoms_.size(); ++k)
    if (!seen_all[k]) missing = std::min(missing, atoms_[k]);
  int missing_all = INT_MAX;
  MPI_Allreduce(&missing, &missing_all, 1, MPI_INT, MPI_MIN, world);
  if (missing_all != INT_MAX)
    fail("atom ID " + std::to_string(missing_all) + " of a chain no longer exists (deleted, e.g. by delete_atoms, "
         "or lost: left the box); the bag cannot continue without it");
  int holder = INT_MAX, lacking = INT_MAX;  // an atom holding another ID's bond state; a chain atom holding none
  for (int i = 0; i < nlocal; ++i) {
    const int tag = atom->tag[i];
    for (int sl = 0; sl < kSlots; ++sl) {
      const double index = slots_[i][sl * kSlot + kIndex];
      if (index == 0.0) continue;
      const int b = static_cast<int>(index) - 1;
      if (b < 0 || b >= nb || (bonds_[b].lo != tag && bonds_[b].hi != tag)) holder = std::min(holder, tag);
    }
  }
  for (int b = 0; b < nb; ++b)
    for (int tag : {bonds_[b].lo, bonds_[b].hi}) {
      const int i = local_index(tag);
      if (i >= 0 && i < nlocal && find_slot(i, b) < 0) lacking = std::min(lacking, tag);
    }
  int found[2] = {holder, lacking}, found_all[2];
  MPI_Allreduce(found, found_all, 2, MPI_INT, MPI_MIN, world);
  if (found_all[0] == INT_MAX && found_all[1] == INT_MAX) return;
  std::string what;
  if (found_all[0] != INT_MAX)
    what = "atom ID " + std::to_string(found_all[0]) + " holds the state of a bond between other atom IDs";
  if (found_all[1] != INT_MAX)
    what += std::string(what.empty() ? "" : ", and ") + "chain atom ID " + std::to_string(found_all[1]) +
            " holds no state of its bonds";
  fail("the atoms were renumbered since the fix was defined (delete_atoms ... compress yes gives new IDs): " + what +
       ", so the chains now name other particles; delete atoms with 'compress no', or define the fix again with "
       "the new IDs");
}

// The list of bonds this rank computes; valid until the next exchange of atoms,
// so rebuilt in setup and on every reneighbouring step.  Also the place where
// the decomposition is checked, collectively: every chain atom owned somewhere,
// partners present, bonds shorter than the ghost cutoff.
void FixBagChain::rebuild_work() {
  work_.clear();
  const int nlocal = atom->nlocal;
  double **x = atom->x;
  double cut = comm->cutghost[0];
  for (int k = 1; k < domain->dimension; ++k) cut = std::min(cut, comm->cutghost[k]);
  int owned = 0, missing = 0;
  struct {
    double value;
    int index;
  } worst{-kInf, -1}, worst_all;
  for (size_t b = 0; b < bonds_.size(); ++b) {
    const Bond &bd = bonds_[b];
    const int i = local_index(bd.lo), j = local_index(bd.hi);
    const bool own_i = i >= 0 && i < nlocal, own_j = j >= 0 && j < nlocal;
    if (!own_i && !own_j) continue;
    owned += own_i + own_j;
    const int slot_i = own_i ? find_slot(i, b) : -1, slot_j = own_j ? find_slot(j, b) : -1;
    if ((own_i && slot_i < 0) || (own_j && slot_j < 0))
      soilbag::error_one(lmp, FLERR, "Fix bag/chain " + std::string(id) + ": " + bond_name(b) +
                                     " has lost its state (internal error)");
    // A broken bond constrains nothing: its atoms may drift apart, beyond the
    // ghost cutoff and onto ranks that do not see each other (a torn bag opens).
    // It stays in the work list of the ranks owning its atoms, so that the owner
    // of the lower ID still reports it (counts, per-bond rows), partner or not.
    const bool broken = (own_i ? slots_[i][slot_i * kSlot + kBrokenFlag] : slots_[j][slot_j * kSlot + kBrokenFlag]) != 0.0;
    if (!broken) {
      double r;
      if (i >= 0 && j >= 0) {
        double d[3] = {x[j][0] - x[i][0], x[j][1] - x[i][1], x[j][2] - x[i][2]};
        min_image(d);
        r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      } else {  // the partner is out of reach: judge by the length at the last update
        r = own_i ? slots_[i][slot_i * kSlot + kLastLength] : slots_[j][slot_j * kSlot + kLastLength];
      }
      if (r - cut > worst.value) worst = {r - cut, static_cast<int>(b)};
      if (i < 0 || j < 0) {
        missing = std::max(missing, static_cast<int>(b) + 1);
        continue;
      }
    }
    Work w{};
    w.flags = broken ? kFlagBroken : 0;
    w.i = i;
    w.j = j;
    w.slot_i = slot_i;
    w.slot_j = slot_j;
    w.bond = static_cast<int>(b);
    // the owned copies of the state are identical: the loop reads one, writes both
    w.state = slot_i >= 0 ? slots_[i] + slot_i * kSlot : slots_[j] + slot_j * kSlot;
    w.twin = (slot_i >= 0 && slot_j >= 0) ? slots_[j] + slot_j * kSlot : nullptr;
    w.r0 = r0_[b];
    work_.push_back(w);
  }
  // The bond loop in the order of the atoms holding the state (the lower-ID atom
  // where it is owned), not in bond order: the engine sorts its atoms by space,
  // so a chain's atoms lie scattered in the per-atom arrays, and in bond order
  // every bond-step missed the cache (4 times the cost per bond in a structure of
  // 150 bags).  Ties (an atom holding the state of two bonds) go by bond index.
  std::sort(work_.begin(), work_.end(), [](const Work &l, const Work &r) {
    const int kl = l.slot_i >= 0 ? l.i : l.j, kr = r.slot_i >= 0 ? r.i : r.j;
    return kl != kr ? kl < kr : l.bond < r.bond;
  });
  int owned_all = 0, missing_all = 0;
  MPI_Allreduce(&owned, &owned_all, 1, MPI_INT, MPI_SUM, world);
  MPI_Allreduce(&missing, &missing_all, 1, MPI_INT, MPI_MAX, world);
  MPI_Allreduce(&worst, &worst_all, 1, MPI_DOUBLE_INT, MPI_MAXLOC, world);
  const std::string raise = "raise the ghost cutoff with 'communicate single cutoff <length> vel yes'";
  if (worst_all.value > 0.0)
    fail(bond_name(worst_all.index) + " is " + fmt(worst_all.value + cut) + " m long, longer than the ghost cutoff " +
         fmt(cut) + " m, so its atoms may not see each other across MPI ranks; " + raise);
  if (missing_all > 0) {
    const int b = missing_all - 1;
    for (int tag : {bonds_[b].lo, bonds_[b].hi}) {  // an atom that is gone is not a ghost-cutoff matter
      const int i = local_index(tag);
      int here = i >= 0 && i < nlocal, anywhere = 0;
      MPI_Allreduce(&here, &anywhere, 1, MPI_INT, MPI_MAX, world);
      if (!anywhere)
        fail(bond_name(b) + ": atom ID " + std::to_string(tag) + " no longer exists (lost: left the box?)");
    }
    fail(bond_name(b) + ": the ranks owning atoms " + std::to_string(bonds_[b].lo) + " and " +
         std::to_string(bonds_[b].hi) + " do not both see them (an atom was lost, or the bond is too long for the "
         "ghost cutoff " + fmt(cut) + " m); " + raise);
  }
  if (owned_all != 2 * static_cast<int>(bonds_.size())) {
    // some chain atom has no owner: name the first
    std::vector<int> seen(atoms_.size(), 0), seen_all(atoms_.size(), 0);
    for (size_t k = 0; k < atoms_.size(); ++k) {
      const int i = local_index(atoms_[k]);
      seen[k] = i >= 0 && i < nlocal;
    }
    MPI_Allreduce(seen.data(), seen_all.data(), static_cast<int>(seen.size()), MPI_INT, MPI_MAX, world);
    const size_t k = std::find(seen_all.begin(), seen_all.end(), 0) - seen_all.begin();
    fail("atom ID " + std::to_string(k < atoms_.size() ? atoms_[k] : 0) + " of a chain no longer exists (lost: left "
         "the box?)");
  }
}

void FixBagChain::setup_pre_force(int) {
  check_chain_ids();
  rebuild_work();
  compute_bonds(0.0);  // forces of the current state: no increment in a setup
}

void FixBagChain::pre_force(int) {
  if (neighbor->ago == 0) rebuild_work();
  compute_bonds(update->dt);
}

// A bond broke in this step (rank-local, on the rank reporting it): kept until the
// next leak check, which writes it to the leak file and names it (collective).
void FixBagChain::note_break(int bond, double xm, double ym, const core::BondReport &rep) {
  breaks_.insert(breaks_.end(), {static_cast<double>(bond), static_cast<double>(update->ntimestep), xm, ym,
                                 rep.length / r0_[bond] - 1.0, rep.sigma, rep.tau});
}

void FixBagChain::compute_bonds(double dt) {
  stats_valid_ = false;
  if (three_d_) bond_loop<true>(dt);
  else bond_loop<false>(dt);
  if (local_every_ > 0 && update->ntimestep % local_every_ == 0) fill_local();
}

template <bool ThreeD>
void FixBagChain::bond_loop(double dt) {
  // per-atom arrays are contiguous blocks (Memory::create and grow): flat indexing
  const double *x = atom->x[0], *v = atom->v[0], *omega = atom->omega[0];
  double *f = atom->f[0], *torque = atom->torque[0];
  const int last = atom->nlocal + atom->nghost - 1;
  if (last > 0 && (atom->x[last] != x + 3 * last || atom->v[last] != v + 3 * last ||
                   atom->omega[last] != omega + 3 * last || atom->f[last] != f + 3 * last ||
                   atom->torque[last] != torque + 3 * last))
    soilbag::error_one(lmp, FLERR, "Fix bag/chain: per-atom arrays are not contiguous (engine layout changed)");
  const double *radius = atom->radius, *rmass = atom->rmass;
  // Local copies: the loop's stores (forces, state, work) cannot alias them, so
  // the compiler keeps the law in registers instead of reloading it per bond.
  const core::BondLaw law = law_;
  const double lambda = lambda_, thickness = thickness_;
  const bool damped = law.beta > 0.0, periodic = periodic_, breakable = law.breakable();
  const double c_inertia = inertia_factor(ThreeD);
  for (Work &w : work_) {
    const int i = w.i, j = w.j;
    // the owned copies of the state are identical: read one, write both
    // (slot addresses cached by rebuild_work: per-atom arrays move only when atoms do)
    double *s = w.state;
    double *twin = w.twin;
    if (s[kBrokenFlag] != 0.0) {
      w.flags = kFlagBroken;
      w.tension = w.shear = w.moment = w.twist = w.f[0] = w.f[1] = w.f[2] = 0.0;
      continue;
    }
    const double ra = radius[i], rb = radius[j];
    const core::BondSection sec = ThreeD ? core::bond_section_3d(ra, rb, lambda)
                                         : core::bond_section_2d(ra, rb, lambda, thickness);
    const double *xi = x + 3 * i, *xj = x + 3 * j, *vi = v + 3 * i, *vj = v + 3 * j;
    const double *wi = omega + 3 * i, *wj = omega + 3 * j;
    double *fi = f + 3 * i, *fj = f + 3 * j, *ti = torque + 3 * i, *tj = torque + 3 * j;
    core::BondReport rep;
    if (ThreeD) {
      core::BondDashpots dp;
      if (damped)
        dp = core::bond_dashpots(law, sec, rmass[i], rmass[j], c_inertia * rmass[i] * ra * ra,
                                 c_inertia * rmass[j] * rb * rb);
      core::BondMotion3D q;
      for (int k = 0; k < 3; ++k) {
        q.d[k] = xj[k] - xi[k];
        q.v[k] = vj[k] - vi[k];
        q.wa[k] = wi[k];
        q.wb[k] = wj[k];
      }
      min_image(q.d);
      q.ra = ra;
      q.rb = rb;
      core::BondState3D st;
      for (int k = 0; k < 3; ++k) st.fs[k] = s[kShear3D + k], st.m[k] = s[kMoment3D + k], st.n[k] = s[kDir3D + k];
      const core::BondForce3D out = core::bond_step_3d(law, sec, w.r0, q, dt, damped ? &dp : nullptr, st);
      for (int k = 0; k < 3; ++k) s[kShear3D + k] = st.fs[k], s[kMoment3D + k] = st.m[k], s[kDir3D + k] = st.n[k];
      rep = out.report;
      if (rep.broke && w.slot_i >= 0)
        note_break(w.bond, xi[0] + 0.5 * q.d[0], xi[1] + 0.5 * q.d[1], rep);
      s[kBrokenFlag] = rep.broke ? 1.0 : 0.0;
      s[kLastLength] = rep.length;
      if (twin) std::memcpy(twin + 1, s + 1, (kSlot - 1) * sizeof(double));
      for (int k = 0; k < 3; ++k) w.f[k] = out.f[k];
      if (w.slot_i >= 0)
        for (int k = 0; k < 3; ++k) fi[k] += out.f[k], ti[k] += out.ta[k];
      if (w.slot_j >= 0)
        for (int k = 0; k < 3; ++k) fj[k] -= out.f[k], tj[k] += out.tb[k];
    } else {
      core::BondMotion2D q;
      q.dx = xj[0] - xi[0];
      q.dy = xj[1] - xi[1];
      if (periodic) {
        double d[3] = {q.dx, q.dy, 0.0};
        domain->minimum_image(d);
        q.dx = d[0];
        q.dy = d[1];
      }
      q.vx = vj[0] - vi[0];
      q.vy = vj[1] - vi[1];
      q.wa = wi[2];
      q.wb = wj[2];
      q.ra = ra;
      q.rb = rb;
      core::BondState2D st{s[kShear2D], s[kMoment2D]};
      core::BondForce2D out;
      if (breakable) core::bond_elastic_2d(law, sec, w.r0, q, dt, st, out);
      else core::bond_elastic_2d<false>(law, sec, w.r0, q, dt, st, out);
      if (damped) {
        const core::BondDashpots dp = core::bond_dashpots(law, sec, rmass[i], rmass[j], c_inertia * rmass[i] * ra * ra,
                                                          c_inertia * rmass[j] * rb * rb);
        core::bond_damping_2d(law, dp, q, out);
      }
      rep = out.report;
      // a break is rare (once per bond at most) and never happens to an unbreakable
      // bag: its bookkeeping (the flag, the event record) stays off the bond loop's
      // straight path (the flag was 0, or the loop would have skipped the bond)
      if (__builtin_expect(rep.broke, 0)) {
        if (w.slot_i >= 0) note_break(w.bond, xi[0] + 0.5 * q.dx, xi[1] + 0.5 * q.dy, rep);
        s[kBrokenFlag] = 1.0;
        if (twin) twin[kBrokenFlag] = 1.0;
      }
      s[kLastLength] = rep.length;
      s[kShear2D] = st.fs;
      s[kMoment2D] = st.m;
      if (twin) {  // (three stores, not a call to memmove)
        twin[kLastLength] = rep.length;
        twin[kShear2D] = st.fs;
        twin[kMoment2D] = st.m;
      }
      w.f[0] = out.fx;
      w.f[1] = out.fy;
      w.f[2] = 0.0;
      if (w.slot_i >= 0) fi[0] += out.fx, fi[1] += out.fy, ti[2] += out.ta;
      if (w.slot_j >= 0) fj[0] -= out.fx, fj[1] -= out.fy, tj[2] += out.tb;
    }
    w.flags = (rep.slack ? kFlagSlack : 0) | (rep.broke ? kFlagBroken : 0);
    w.tension = rep.tension;
    w.shear = rep.shear;
    w.moment = rep.moment;
    w.twist = rep.twist;
  }
}

/* ---------------------------------------------------------------------- */

// Global statistics of the last force computation (collective).
void FixBagChain::ensure_stats() {
  if (stats_valid_) return;
  const int nb = static_cast<int>(bonds_.size());
  std::vector<double> mine(4 * nb, 0.0), all(4 * nb, 0.0);
  const double *radius = atom->radius;
  for (const Work &w : work_) {
    if (!w.reports()) continue;
    double *p = &mine[4 * w.bond];
    core::BondReport rep;
    rep.tension = w.tension;
    rep.shear = w.shear;
    rep.moment = w.moment;
    rep.twist = w.twist;
    if (w.flags & kFlagBroken) {  // carries nothing; its partner may be out of reach
      p[2] = 1.0;
      continue;
    }
    const double ra = radius[w.i], rb = radius[w.j];
    p[0] = w.tension;
    p[1] = core::bond_energy(law_, three_d_ ? core::bond_section_3d(ra, rb, lambda_)
                                            : core::bond_section_2d(ra, rb, lambda_, thickness_), rep);
    p[2] = (w.flags & kFlagBroken) ? 1.0 : 0.0;
    p[3] = (w.flags & kFlagSlack) ? 1.0 : 0.0;
  }
  MPI_Allreduce(mine.data(), all.data(), 4 * nb, MPI_DOUBLE, MPI_SUM, world);
  gathered_ = gather_atoms();
  const std::vector<double> &g = gathered_;

  struct Acc {
    double tsum = 0.0, tmin = kInf, tmax = -kInf, intact = 0.0, length = 0.0, length0 = 0.0, area = 0.0,
           xmin = kInf, xmax = -kInf, ymin = kInf, ymax = -kInf, xs = 0.0, ys = 0.0, natoms = 0.0,
           broken = 0.0, slack = 0.0, energy = 0.0;
    void write(double *out) const {
      out[kTMean] = intact > 0.0 ? tsum / intact : 0.0;
      out[kTMin] = intact > 0.0 ? tmin : 0.0;
      out[kTMax] = intact > 0.0 ? tmax : 0.0;
      out[kLength] = length;
      out[kLength0] = length0;
      out[kDeltaL] = length - length0;
      out[kWidth] = xmax - xmin;
      out[kHeight] = ymax - ymin;
      out[kArea] = area;
      out[kXc] = xs / natoms;
      out[kYc] = ys / natoms;
      out[kBrokenCount] = broken;
      out[kSlackCount] = slack;
      out[kEnergy] = energy;
    }
  } total;
  std::vector<double> p;
  for (int c = 0; c < chain_count(); ++c) {
    const Chain &ch = chains_[c];
    Acc acc;
    for (int b = ch.first_bond; b < ch.first_bond + ch.nbonds; ++b) {
      const double *q = &all[4 * b];
      acc.length0 += r0_[b];
      acc.broken += q[2];
      acc.slack += q[3];
      acc.energy += q[1];
      if (q[2] != 0.0) continue;
      acc.tsum += q[0];
      acc.tmin = std::min(acc.tmin, q[0]);
      acc.tmax = std::max(acc.tmax, q[0]);
      acc.intact += 1.0;
    }
    unwrap_chain(g, c, p);
    const core::ChainShape shape = core::chain_shape(p.data(), ch.natoms, 3, ch.closed);
    acc.length = shape.length;
    acc.area = shape.area;
    acc.xmin = shape.xmin;
    acc.xmax = shape.xmax;
    acc.ymin = shape.ymin;
    acc.ymax = shape.ymax;
    acc.xs = shape.xc * ch.natoms;
    acc.ys = shape.yc * ch.natoms;
    acc.natoms = ch.natoms;
    if (chain_count() > 1) acc.write(&vector_[kBlock * (c + 1)]);
    total.tsum += acc.tsum;
    total.tmin = std::min(total.tmin, acc.tmin);
    total.tmax = std::max(total.tmax, acc.tmax);
    total.intact += acc.intact;
    total.length += acc.length;
    total.length0 += acc.length0;
    total.area += acc.area;
    total.xmin = std::min(total.xmin, acc.xmin);
    total.xmax = std::max(total.xmax, acc.xmax);
    total.ymin = std::min(total.ymin, acc.ymin);
    total.ymax = std::max(total.ymax, acc.ymax);
    total.xs += acc.xs;
    total.ys += acc.ys;
    total.natoms += acc.natoms;
    total.broken += acc.broken;
    total.slack += acc.slack;
    total.energy += acc.energy;
  }
  total.write(&vector_[0]);
  stats_valid_ = true;
}

double FixBagChain::compute_scalar() {
  ensure_stats();
  return vector_[kTMean];
}

double FixBagChain::compute_vector(int n) {
  if (n >= size_vector - kLeakEntries) return leak_count_[n - (size_vector - kLeakEntries)];
  ensure_stats();
  return vector_[n];
}

core::ChainShape FixBagChain::chain_shape(int c) {
  const std::vector<double> g = gather_atoms();
  std::vector<double> p;
  unwrap_chain(g, c, p);
  return core::chain_shape(p.data(), chains_[c].natoms, 3, chains_[c].closed);
}

std::vector<int> FixBagChain::chain_ids(int c) const {
  const Chain &ch = chains_[c];
  return std::vector<int>(atoms_.begin() + ch.first_atom, atoms_.begin() + ch.first_atom + ch.natoms);
}

// Per-bond rows of this rank's bonds (collective: needs the chain centres).
void FixBagChain::fill_local() {
  ensure_stats();
  const int rows = static_cast<int>(std::count_if(work_.begin(), work_.end(), [](const Work &w) { return w.reports(); }));
  if (rows > local_rows_max_) {
    local_rows_max_ = rows;
    memory->destroy(array_local);
    memory->create(array_local, local_rows_max_, size_local_cols, "bag/chain:array_local");
  }
  size_local_rows = rows;
  double **x = atom->x;
  // rows in bond order (the work list is in atom order)
  local_order_.clear();
  for (size_t n = 0; n < work_.size(); ++n)
    if (work_[n].reports()) local_order_.push_back(static_cast<int>(n));
  std::sort(local_order_.begin(), local_order_.end(),
            [this](int l, int r) { return work_[l].bond < work_[r].bond; });
  int r = 0;
  for (const int n : local_order_) {
    const Work &w = work_[n];
    const Bond &b = bonds_[w.bond];
    // a broken bond's partner may be out of this rank's reach: the gathered centres
    const double *xi = w.i >= 0 ? x[w.i] : &gathered_[7 * (bonds_[w.bond].lo_first ? b.pa : b.pb)];
    const double *xj = w.j >= 0 ? x[w.j] : &gathered_[7 * (bonds_[w.bond].lo_first ? b.pb : b.pa)];
    double d[3] = {xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]};
    min_image(d);
    const double mid[3] = {xi[0] + 0.5 * d[0], xi[1] + 0.5 * d[1], xi[2] + 0.5 * d[2]};
    const double *centre = &vector_[chain_count() > 1 ? kBlock * (b.chain + 1) : 0];
    double *row = array_local[r++];
    row[0] = w.bond + 1;
    row[1] = b.chain + 1;
    row[2] = atoms_[b.pa];
    row[3] = atoms_[b.pb];
    row[4] = mid[0];
    row[5] = mid[1];
    row[6] = mid[2];
    row[7] = std::atan2(mid[1] - centre[kYc], mid[0] - centre[kXc]);
    row[8] = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    row[9] = w.tension;
    // Signs relative to the chain-order first atom ID1: in 2D the shear along
    // t = z x n(ID1->ID2) is the same seen from either end; the moment flips.
    row[10] = w.shear;
    row[11] = (!three_d_ && !b.lo_first) ? -w.moment : w.moment;
    row[12] = (w.flags & kFlagBroken) ? 1.0 : 0.0;
  }
}

void FixBagChain::for_each_interaction(const std::function<void(const soilbag::Interaction &)> &visit) {
  double **x = atom->x;
  const double *radius = atom->radius;
  for (const Work &w : work_) {
    if (!w.reports() || w.flags) continue;  // reported by another rank; broken or slack: no force
    soilbag::Interaction it;
    it.kind = soilbag::InteractionKind::kBond;
    it.a = w.i;
    it.b = w.j;
    double d[3] = {x[w.j][0] - x[w.i][0], x[w.j][1] - x[w.i][1], x[w.j][2] - x[w.i][2]};
    min_image(d);
    const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    double la, lb;
    core::bond_lever_arms(r, radius[w.i], radius[w.j], la, lb);
    for (int k = 0; k < 3; ++k) {
      it.xa[k] = x[w.i][k];
      it.xb[k] = x[w.i][k] + d[k];
      it.xc[k] = x[w.i][k] + la * d[k] / r;
      it.f[k] = w.f[k];
    }
    visit(it);
  }
}

void FixBagChain::add_stiffness(std::vector<core::ParticleRows> &rows, double, int source,
                                core::SpringCounts &counts) {
  const int nlocal = atom->nlocal;
  double **x = atom->x;
  const double *radius = atom->radius, *rmass = atom->rmass;
  const double c = inertia_factor(three_d_);
  for (size_t b = 0; b < bonds_.size(); ++b) {
    const int i = local_index(bonds_[b].lo), j = local_index(bonds_[b].hi);
    const bool own_i = i >= 0 && i < nlocal, own_j = j >= 0 && j < nlocal;
    if (!own_i && !own_j) continue;
    const int o = own_i ? i : j;  // an owned atom holds the bond's state
    const int slot = find_slot(o, static_cast<int>(b));
    if (slot >= 0 && slots_[o][slot * kSlot + kBrokenFlag] != 0.0) continue;
    // a partner out of reach (an error for the bond loop) stands in with the owned atom's size
    const int a = i >= 0 ? i : o, e = j >= 0 ? j : o;
    double r;
    if (i >= 0 && j >= 0) {
      double d[3] = {x[j][0] - x[i][0], x[j][1] - x[i][1], x[j][2] - x[i][2]};
      min_image(d);
      r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    } else {
      r = slot >= 0 ? slots_[o][slot * kSlot + kLastLength] : radius[a] + radius[e];
    }
    const double ra = radius[a], rb = radius[e], ma = rmass[a], mb = rmass[e];
    const double ia = c * ma * ra * ra, ib = c * mb * rb * rb;
    const core::BondSection sec = three_d_ ? core::bond_section_3d(ra, rb, lambda_)
                                           : core::bond_section_2d(ra, rb, lambda_, thickness_);
    double la, lb;
    core::bond_lever_arms(r, ra, rb, la, lb);
    const core::BondBlocks k = core::bond_blocks(law_, sec, la, lb);
    core::BondBlocks damp;
    if (law_.beta > 0.0) damp = core::bond_dashpot_blocks(core::bond_dashpots(law_, sec, ma, mb, ia, ib), la, lb);
    const core::BondBlocks *dp = law_.beta > 0.0 ? &damp : nullptr;
    if (own_i) rows[i].add(k, dp, false, mb, ib, {core::SpringKind::kBond, source, bonds_[b].hi});
    if (own_j) rows[j].add(k, dp, true, ma, ia, {core::SpringKind::kBond, source, bonds_[b].lo});
    if (own_i) counts.add(core::SpringKind::kBond);
  }
}

void *FixBagChain::extract(const char *name, int &dim) {
  dim = 0;
  if (!std::strcmp(name, "dt_limit")) return &dt_limit_;
  return nullptr;
}

/* ---------------------------------------------------------------------- */
// Per-atom state: allocation, migration, restart.  Only non-empty slots travel:
// [number of slots, slot data ...].

void FixBagChain::grow_arrays(int nmax) {
  double *const before = slots_ ? slots_[0] : nullptr;
  memory->grow(slots_, nmax, kPerAtom, "bag/chain:slots");
  if (slots_[0] != before) {  // moved: the work list's state addresses follow (local, no collective)
    for (Work &w : work_) {
      w.state = w.slot_i >= 0 ? slots_[w.i] + w.slot_i * kSlot : slots_[w.j] + w.slot_j * kSlot;
      w.twin = (w.slot_i >= 0 && w.slot_j >= 0) ? slots_[w.j] + w.slot_j * kSlot : nullptr;
    }
  }
  for (int i = slots_nmax_; i < nmax; ++i) set_arrays(i);
  slots_nmax_ = nmax;
}

void FixBagChain::copy_arrays(int i, int j, int) { std::memcpy(slots_[j], slots_[i], kPerAtom * sizeof(double)); }

void FixBagChain::set_arrays(int i) { std::fill(slots_[i], slots_[i] + kPerAtom, 0.0); }

int FixBagChain::pack_exchange(int i, double *buf) {
  int m = 1, used = 0;
  for (int s = 0; s < kSlots; ++s) {
    const double *slot = slots_[i] + s * kSlot;
    if (slot[kIndex] == 0.0) continue;
    std::memcpy(buf + m, slot, kSlot * sizeof(double));
    m += kSlot;
    ++used;
  }
  buf[0] = used;
  return m;
}

int FixBagChain::unpack_exchange(int nlocal, double *buf) {
  const int used = static_cast<int>(buf[0]);
  set_arrays(nlocal);
  std::memcpy(slots_[nlocal], buf + 1, used * kSlot * sizeof(double));
  return 1 + used * kSlot;
}

// Per-atom record: [length, tag, number of slots, slot data ..., checksum].
int FixBagChain::pack_restart(int i, double *buf) {
  const int m = pack_exchange(i, buf + 2);
  return core::peratom_seal(buf, m, core::RecordStyle::kBagChain, kRecordVersion, static_cast<long>(atom->tag[i]));
}

// Checks the record before it becomes bond state: its length, tag and
// checksum, and that every slot names a bond of this atom's ID with a broken
// flag of 0 or 1 and finite values (rank-local: an error on the rank reading it).
void FixBagChain::unpack_restart(int nlocal, int nth) {
  double **extra = atom->extra;
  const int store = atom->nextra_store;
  const int m = core::peratom_offset(extra[nlocal], store, nth);
  const int tag = atom->tag[nlocal];
  const double *r = m + 4 <= store ? &extra[nlocal][m] : nullptr;
  const double used = r ? r[2] : -1.0;
  const int n = 1 + static_cast<int>(used) * kSlot;  // values under the checksum
  bool sound = r && (used == 0.0 || used == 1.0 || used == 2.0) &&
               core::peratom_sound(r, store - m, core::RecordStyle::kBagChain, kRecordVersion, n, static_cast<long>(tag));
  for (int sl = 0; sound && sl < static_cast<int>(used); ++sl) {
    const double *q = r + 3 + sl * kSlot;
    for (int k = 0; sound && k < kSlot; ++k) sound = std::isfinite(q[k]);
    const double index = q[kIndex];
    sound = sound && index >= 1.0 && index <= static_cast<double>(bonds_.size()) && index == std::floor(index) &&
            (q[kBrokenFlag] == 0.0 || q[kBrokenFlag] == 1.0);
    if (sound) {
      const Bond &b = bonds_[static_cast<int>(index) - 1];
      sound = b.lo == tag || b.hi == tag;
    }
  }
  if (!sound)
    soilbag::StyleArgs(lmp, "Fix", "bag/chain", id)
        .fail_one("the restart file's per-atom record of atom ID " + std::to_string(tag) +
                  " is not bag/chain bond state of format version " + std::to_string(kRecordVersion) +
                  " for this atom (damaged or cut short, or written by an older version of the package)");
  unpack_exchange(nlocal, &extra[nlocal][m + 2]);
}

int FixBagChain::size_restart(int i) {
  int used = 0;
  for (int s = 0; s < kSlots; ++s)
    if (slots_[i][s * kSlot + kIndex] != 0.0) ++used;
  return 4 + used * kSlot;
}

int FixBagChain::maxsize_restart() { return 4 + kPerAtom; }

// Global restart data: the topology (to check the fix is redefined with the
// same chains) and the reference lengths, in the package's record format.
void FixBagChain::write_restart(FILE *fp) {
  if (comm->me != 0) return;
  std::vector<double> list;
  list.push_back(static_cast<double>(chains_.size()));
  list.push_back(static_cast<double>(bonds_.size()));
  for (size_t b = 0; b < bonds_.size(); ++b) {
    list.push_back(bonds_[b].lo);
    list.push_back(bonds_[b].hi);
    list.push_back(r0_[b]);
  }
  list = core::pack_record(core::RecordStyle::kBagChain, kRecordVersion, list);
  const int size = static_cast<int>(list.size() * sizeof(double));
  fwrite(&size, sizeof(int), 1, fp);
  fwrite(list.data(), sizeof(double), list.size(), fp);
}

void FixBagChain::restart(char *buf) {
  std::vector<double> list;
  const std::string problem =
      core::unpack_record(buf, soilbag::restart_bytes(buf), core::RecordStyle::kBagChain, kRecordVersion, list);
  if (!problem.empty()) fail("the restart file's record of this fix " + problem);
  const double nchains = list.size() >= 2 ? list[0] : -1.0, nbonds = list.size() >= 2 ? list[1] : -1.0;
  bool sound = nchains >= 1.0 && nbonds >= 1.0 && nchains == std::floor(nchains) && nbonds == std::floor(nbonds) &&
               list.size() == 2 + 3 * static_cast<size_t>(nbonds);
  for (size_t b = 0; sound && b < static_cast<size_t>(nbonds); ++b)
    sound = std::isfinite(list[4 + 3 * b]) && list[4 + 3 * b] > 0.0;
  if (!sound)
    fail("the restart file's record of this fix holds " + std::to_string(list.size()) +
         " values that are not chains with bonds and reference lengths > 0 (damaged)");
  bool same = static_cast<int>(nchains) == chain_count() && static_cast<size_t>(nbonds) == bonds_.size();
  for (size_t b = 0; same && b < bonds_.size(); ++b)
    same = list[2 + 3 * b] == bonds_[b].lo && list[3 + 3 * b] == bonds_[b].hi;
  if (!same)
    fail("the chains differ from those stored in the restart file (" + std::to_string(static_cast<long>(nchains)) +
         " chain(s), " + std::to_string(static_cast<long>(nbonds)) +
         " bonds): define the fix with the same chains as before the restart");
  for (size_t b = 0; b < bonds_.size(); ++b) r0_[b] = list[4 + 3 * b];
}

// The restart file held bag state under other IDs only: continuing with
// another ID would restart the bonds unloaded, at the current distances, with
// no record of broken bonds (the silent reset).  An error.
void FixBagChain::check_restart_ids() {
  if (recent_restart) return;
  const std::string other = soilbag::restart_style_under_id(lmp, this);
  if (!other.empty() && comm->me == 0) {
    const std::string text = std::string("Fix bag/chain ") + id + ": the restart file holds the state of a fix " +
                             other + " with this ID, not of a fix bag/chain; that state is not restored";
    soilbag::warning(lmp, FLERR, text);
  }
  const std::vector<std::string> ids = soilbag::restart_ids_of_style(lmp, style);
  if (ids.empty()) return;
  fail("the restart file holds the bond state (reference lengths, shear forces and moments, broken bonds) of fix "
       "bag/chain " + soilbag::quoted_list(ids) + ", none for '" + id + "': with this ID the bonds would restart "
       "unloaded at their current lengths; define the fix with ID " + soilbag::quoted_list(ids) +
       " to continue the bag, or define it after a 'run 0' to start a new bag on purpose");
}

double FixBagChain::memory_usage() {
  return static_cast<double>(slots_nmax_) * kPerAtom * sizeof(double) +
         static_cast<double>(work_.capacity()) * sizeof(Work) + static_cast<double>(local_order_.capacity()) * sizeof(int) +
         static_cast<double>(local_rows_max_) * size_local_cols * sizeof(double);
}

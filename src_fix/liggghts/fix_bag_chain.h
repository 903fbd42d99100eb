/* fix bag/chain: chains of particles joined by parallel bonds (Potyondy &
   Cundall 2004) for LIGGGHTS 3.8 -- the woven bag of a soilbag, closed, or an
   open strip.  Part of the soilbag package; the bond law lives in
   src_fix/core/parallel_bond.h, the chain geometry in src_fix/core/chain_shape.h.
   Drops into a LIGGGHTS src/ tree unchanged (with core/ on the include path). */

#ifdef FIX_CLASS

FixStyle(bag/chain,FixBagChain)

#else

#ifndef SOILBAG_FIX_BAG_CHAIN_H
#define SOILBAG_FIX_BAG_CHAIN_H

#include <string>
#include <vector>

#include "chain_shape.h"
#include "fix.h"
#include "parallel_bond.h"
#include "soilbag_interactions.h"
#include "soilbag_engine.h"

namespace LAMMPS_NS {

class FixBagChain : public soilbag::StyleFix, public soilbag::InteractionSource, public soilbag::StiffnessSource {
 public:
  FixBagChain(class LAMMPS *, int, char **);
  ~FixBagChain() override;
  int setmask() override;
  void init() override;
  void setup_pre_force(int) override;
  void pre_force(int) override;
  void end_of_step() override;
  double compute_scalar() override;
  double compute_vector(int) override;
  void write_restart(FILE *) override;
  void restart(char *) override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  void *extract(const char *, int &) override;
  double memory_usage() override;
  void post_create() override;        // checks the restart's IDs, creates the segment contacts' fix (keyword 'segments')
#if SOILBAG_ENGINE_LIGGGHTS
  void pre_delete(bool) override;     // and deletes it with this one
#endif

  /// Bonds computed by this rank at the last force computation (kBond; A is
  /// the atom of lower ID, owned here; f is the force on A, dashpots included).
  void for_each_interaction(const std::function<void(const soilbag::Interaction &)> &visit) override;

  /// soilbag::StiffnessSource: every intact bond (slack ones too: they carry
  /// again once stretched), translation and rotation, with its dashpots.
  void add_stiffness(std::vector<soilbag::core::ParticleRows> &rows, double reach, int source,
                     soilbag::core::SpringCounts &counts) override;

  // Chain geometry for other styles.  chain_shape() is collective (every rank calls it).
  int chain_count() const { return static_cast<int>(chains_.size()); }
  std::vector<int> chain_ids(int chain) const;
  bool chain_closed(int chain) const { return chains_[chain].closed; }
  soilbag::core::ChainShape chain_shape(int chain);
  double critical_timestep() const { return dt_limit_; }
  /// Per chain atom (flat index, chain after chain): x y z radius mass owned ingroup (collective).
  std::vector<double> gather_atoms() const;

  // Topology for the segment contacts (fix_bag_chain_segments.h): bond b joins
  // the chain-order atoms `first` and `second` of chain `chain`.
  int bond_count() const { return static_cast<int>(bonds_.size()); }
  void bond_atoms(int b, int &first, int &second, int &chain) const {
    first = atoms_[bonds_[b].pa], second = atoms_[bonds_[b].pb], chain = bonds_[b].chain;
  }
  bool segments_enabled() const { return !segment_args_.empty(); }
  bool creating_segments() const { return creating_segments_; }

  static constexpr int kBlock = 14;  // global vector entries per block (fix-wide, then per chain)
  // then, at the last leak check: atoms outside every bag, over-stretched bonds, the largest bond strain
  static constexpr int kLeakEntries = 3;

 private:
  void check_restart_ids();           // post_create: bond state in the restart under another ID is an error
  void create_segments();             // post_create: the companion fix bag/chain/segments
  void delete_segments();             // with this fix (LIGGGHTS: pre_delete, LAMMPS: the destructor)
  struct Chain {
    int first_atom, natoms, first_bond, nbonds;
    bool closed;
    double length;  // given reference length, < 0: distance at creation
  };
  struct Bond {
    int pa, pb;        // flat chain-atom indices, in chain order (pa first)
    int lo, hi;        // atom IDs, lo < hi: lo owns the state and computes
    int chain;
    bool lo_first;     // lo is the chain-order first atom (pa)
  };
  // One bond this rank computes: local indices of its lower-ID atom i and of
  // its partner j (owned or ghost), their state slots (-1 for a ghost), last result.
  struct Work {
    int i, j, slot_i, slot_j, bond;
    double *state, *twin;  // the slot the loop reads and writes, its owned copy (or null); valid as i, j
    double r0;             // reference length
    double f[3];
    double tension, shear, moment, twist;
    int flags;  // kFlagSlack, kFlagBroken
    bool reports() const { return slot_i >= 0; }  // lower-ID atom owned here: this rank reports the bond
  };
  static constexpr int kFlagSlack = 1, kFlagBroken = 2;
  // Per-atom state: two slots, one per bond of the atom (both atoms of a bond
  // hold identical copies).  Slot layout (doubles): bond index + 1 (0: empty),
  // broken flag, centre distance at the last update (for the ghost-cutoff check
  // when the partner is out of reach), then in 2D the shear force and the moment
  // (all five in one cache line), in 3D the shear force, moment and bond
  // direction vectors.
  static constexpr int kIndex = 0, kBrokenFlag = 1, kLastLength = 2;
  static constexpr int kShear2D = 3, kMoment2D = 4;
  static constexpr int kShear3D = 3, kMoment3D = 6, kDir3D = 9;
  static constexpr int kSlot = 12, kSlots = 2, kPerAtom = kSlot * kSlots;

  std::vector<Chain> chains_;
  std::vector<int> atoms_;  // chain atom IDs, chain after chain, in chain order
  std::vector<Bond> bonds_;
  std::vector<double> r0_;  // reference length of each bond (every rank holds all)

  soilbag::core::BondLaw law_;
  double lambda_, thickness_;
  double dt_warn_;     // warn above this fraction of the limit; <= 0: no check
  int local_every_;    // per-bond local data every N steps, 0: none
  // leak check (keywords leak, leak_stretch, leak_action): every leak_every_ steps
  int leak_every_;                 // 0: off
  std::string leak_group_;         // atoms that must stay inside a closed chain ("": bonds only)
  int leak_groupbit_;
  double leak_stretch_;            // bond strain limit; < 0: the gap admits the group's smallest particle
  bool leak_error_;                // error (true) or warning
  std::vector<double> leak_length_;  // per bond: length above which it counts as over-stretched
  std::vector<char> in_chain_;     // by atom ID: belongs to a chain (not tested against the polygons)
  std::vector<int> leaked_, stretched_;  // already reported (atom IDs, bond indices; sorted)
  // bonds broken since the last leak check, this rank's: 7 doubles each (bond index,
  // step, midpoint x y, strain, sigma, tau at the break)
  std::vector<double> breaks_;
  std::vector<double> gathered_;  // chain atoms' centres etc. of the last statistics (gather_atoms)
  // out of line and cold: called at most once per bond and run, from the bond loop
  __attribute__((noinline, cold)) void note_break(int bond, double xm, double ym, const soilbag::core::BondReport &rep);
  double leak_count_[kLeakEntries];
  std::string leak_file_;          // per-event records (keyword leak_file; "": none)
  FILE *leak_fp_;                  // open on rank 0
  std::string lengths_file_;          // keyword 'lengths': every bond's reference length from a file
  std::vector<double> lengths_given_;  // (bond order), empty: none
  int chains_every_ = 0;           // keyword 'chains_file N path': per-chain table every N steps (0: none)
  std::string chains_file_;
  FILE *chains_fp_ = nullptr;      // open on rank 0
  void write_chains();
  bool three_d_;
  std::vector<std::string> segment_args_;  // keyword 'segments': its law, for fix bag/chain/segments
  bool creating_segments_;

  double **slots_;
  int slots_nmax_;
  std::vector<Work> work_;
  std::vector<int> local_order_;  // fill_local's rows: work_ entries in bond order
  bool periodic_;      // some periodic dimension in the bond plane: minimum images needed

  std::vector<double> vector_;
  bool stats_valid_;
  double dt_limit_;
  std::string dt_what_;
  int local_rows_max_;

  [[noreturn]] void fail(const std::string &msg) const;
  int local_index(int tag) const;
  int find_slot(int i, int bond) const;
  void parse_chain(int &iarg, int narg, char **arg, std::vector<std::vector<long>> &ids);
  std::string read_text(const std::string &path, const std::string &what) const;
  FILE *open_table(const std::string &path, const char *keyword, const std::string &header) const;
  void unwrap_chain(const std::vector<double> &g, int chain, std::vector<double> &p) const;
  void min_image(double *d) const;
  std::string bond_name(int b) const;
  void rebuild_work();
  void compute_bonds(double dt);
  template <bool ThreeD> void bond_loop(double dt);
  void ensure_stats();
  void fill_local();
  void check_timestep();
  void check_other_chains() const;
  void check_chain_ids();
  void init_leak_check();
  void check_leaks();
  void report_breaks(const std::vector<double> &all);
  void record_leaks(const std::vector<double> &atoms, const std::vector<double> &bonds);
};

}  // namespace LAMMPS_NS

#endif
#endif

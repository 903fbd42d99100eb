/* fix bag/chain/segments: contact of particles with the bond segments of the
   chains of a fix bag/chain (2D): each bond is a capsule, the convex hull of
   its two bag particles, touched by the particles of chosen types with the law
   of the pair contacts.  Created by fix bag/chain's keyword 'segments' (ID
   <ID>_segments); not meant to be defined directly.  The physics lives in
   src_fix/core/segment_contact.h, the search grid in src_fix/core/segment_grid.h.
   One source for LIGGGHTS and LAMMPS (src_fix/liggghts/soilbag_engine.h); drops
   into either engine's src/ tree with core/ on the include path. */

#ifdef FIX_CLASS

FixStyle(bag/chain/segments,FixBagChainSegments)

#else

#ifndef SOILBAG_FIX_BAG_CHAIN_SEGMENTS_H
#define SOILBAG_FIX_BAG_CHAIN_SEGMENTS_H

#include <string>
#include <vector>

#include "fix.h"
#include "segment_contact.h"
#include "segment_grid.h"
#include "soilbag_engine.h"
#include "soilbag_interactions.h"

namespace LAMMPS_NS {

class FixBagChain;

class FixBagChainSegments : public Fix, public soilbag::InteractionSource, public soilbag::StiffnessSource {
 public:
  /// fix ID group bag/chain/segments OWNER-ID type T kn K [kt K] [mu M] [gamman G] [gammat G] [type ...]
  FixBagChainSegments(class LAMMPS *, int, char **);
  ~FixBagChainSegments() override;
  int setmask() override;
  void init() override;
  void setup_pre_force(int) override;
  void setup_pre_neighbor() override;
  void pre_neighbor() override;
  void pre_force(int) override;
  double compute_vector(int) override;
#if SOILBAG_ENGINE_LIGGGHTS
  double extend_cut_ghost() override;  // LAMMPS: init() raises comm->cutghostuser instead
#endif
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
  double memory_usage() override;

  /// soilbag::InteractionSource: each touching (particle, segment) pair, by the
  /// particle's owner, as two kPairContact interactions, particle A = the
  /// particle, B = each bag particle of the segment, f = the force on the
  /// particle from that bag particle's lever-rule share (node terms of the
  /// rule included), xc = the contact point on the capsule.
  void for_each_interaction(const std::function<void(const soilbag::Interaction &)> &visit) override;
  /// soilbag::StiffnessSource: the capsule springs (weight included) of every
  /// pair whose capsule gap is below `reach`, on the particle and the two bag
  /// particles by the lever rule (counted as contacts).
  void add_stiffness(std::vector<soilbag::core::ParticleRows> &rows, double reach, int source,
                     soilbag::core::SpringCounts &counts) override;

  /// Tokens after fix bag/chain's 'segments' that belong to it.
  static int count_args(int iarg, int narg, char **arg);
  /// True if particles of type t touch the segments.
  bool touches(int t) const { return t >= 1 && t < static_cast<int>(touches_.size()) && touches_[t]; }

  // global vector: counts, then a block per chain
  static constexpr int kGlobal = 4, kPerChain = 4;

 private:
  struct Segment {
    int tag_a, tag_b, chain;  // chain-order atom IDs, this fix's chain index
  };
  // one (particle, segment) pair this rank computes (it owns at least one of the three)
  struct Work {
    int p, a, b;     // local indices (owned or ghost)
    int seg;
    double w;        // weight: 1, or 1/2 for a particle of another chain (bag on bag)
    int tag_p;
    int slot[3];     // history record of P, A, B (owned and holding one), -1 none
    bool own[3];
    bool touching;   // at the last force computation (general law; the fast kernel's pairs recompute)
    bool fast;       // the elastic kernel applies (elastic law of P's type, equal end radii)
  };
  static constexpr int kRec = 2 + soilbag::core::kSegmentHistory;  // tag of P, segment + 1, history
  static constexpr int kMaxRec = 16;
  static constexpr int kPerAtom = kRec * kMaxRec;

  FixBagChain *owner_;
  std::string owner_id_;
  std::vector<soilbag::core::GranularLaw> given_;  // by atom type: the keyword's law
  std::vector<soilbag::core::GranularLaw> law_;    // by atom type: the law computed (LAMMPS: the pair's
                                                   // coefficients and arithmetic, set by check_pair_law)
  std::vector<char> touches_;                    // by atom type
  std::vector<char> elastic_;                    // by atom type: kt = gammat = gamman = 0 (the fast kernel)
  bool history_;                                 // some law has a tangential spring

  std::vector<Segment> segs_;
  std::vector<int> nseg_at_;        // by atom ID: segments meeting at this chain atom (this fix)
  std::vector<int> own_chain_;      // by atom ID: chain index in this fix, -1 none
  std::vector<double> weight_;      // by atom ID: weight of this particle against this fix's segments
  std::vector<char> in_chain_;      // by atom ID: a particle of some fix bag/chain's chain
  int nchains_;
  double cut_extend_;               // the ghost cutoff the contacts need (extend_cut_ghost(), or LAMMPS' cutghostuser)
  double rmax_touch_;               // largest radius of the touching particles (all ranks)
  bool valid_;                      // work_ matches the atoms' current local indices

  std::vector<Work> work_;
  std::vector<soilbag::core::SegmentContact2D> res_;  // last results of the general law's touching pairs
  soilbag::core::PointGrid grid_;
  std::vector<double> grid_xy_;
  std::vector<int> grid_atom_;

  double **rec_;                    // per-atom history records (only with history_)
  int rec_nmax_;

  std::vector<double> vector_;
  bool stats_valid_;

  [[noreturn]] void fail(const std::string &msg) const;
  void parse_law(int iarg, int narg, char **arg);
  void check_pair_law();
  void build_topology();
  void rebuild();
  void compute(bool setup);
  bool result(size_t n, soilbag::core::SegmentContact2D &c) const;
  double *find_record(int i, int tag_p, int seg) const;
  double *history(Work &w);
  void release(Work &w);
  void ensure_stats();
  std::string segment_name(int s) const;
};

}  // namespace LAMMPS_NS

#endif
#endif

/* fix stress/region: Love-Weber average stress, fabric, coordination number and
   solid fraction of the particles of a group in one or more LIGGGHTS regions
   (paper Eq. 17), for LIGGGHTS 3.8 and LAMMPS.  Part of the soilbag package; the physics
   lives in src_fix/core/love_weber.h and src_fix/core/region_geometry.h.
   Drops into a LIGGGHTS src/ tree unchanged (with core/ on the include path). */

#ifdef FIX_CLASS

FixStyle(stress/region,FixStressRegion)

#else

#ifndef SOILBAG_FIX_STRESS_REGION_H
#define SOILBAG_FIX_STRESS_REGION_H

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fix.h"
#include "love_weber.h"
#include "pair_contacts.h"
#include "region_geometry.h"
#include "soilbag_engine.h"

namespace soilbag { class InteractionSource; }

namespace LAMMPS_NS {

class FixStressRegion : public soilbag::StyleFix, public soilbag::PairContactReceiver {
 public:
  FixStressRegion(class LAMMPS *, int, char **);
  ~FixStressRegion();
  int setmask();
  void init();
  void setup(int);
  void post_force(int);
  double compute_array(int, int);
  double memory_usage();

  /// One particle-particle contact of the pair style's force pass (i owned,
  /// j owned or ghost; f = force on i from j).  Called by the pass that
  /// sample() starts; not for other use.
  void add_pair_contact(int i, int j, double fx, double fy, double fz) override;

 private:
  struct Domain {
    std::string region_id;
    class Region *region = nullptr;
    bool known_shape = false;          // shape holds the region's geometry
    soilbag::core::Shape shape;        // for the particles' overlap (see classify())
    double shape_volume = 0.0;         // V of a known shape
    bool prefilter = false;            // points outside [bb_lo, bb_hi] (region frame) are outside the region
    bool moves = false;                // the region translates: its frame is shifted by `shift`
    double shift[3] = {0, 0, 0};       // the region's displacement at the current sample
    double bb_lo[3] = {0, 0, 0}, bb_hi[3] = {0, 0, 0};
    double volume_given = 0.0;         // keyword volume with a number (> 0), else 0
    std::string volume_var;            // keyword volume with v_name
    int volume_var_index = -1;
    double volume = 0.0;               // V of the current sample
    soilbag::core::StressSums sums;    // this rank's sums of the current sample
    soilbag::core::Window window;
  };

  std::vector<Domain> domains_;
  soilbag::core::StraddleRule rule_;
  int period_;                          // N: output every N steps
  int sample_every_, repeat_;           // keyword average: Nevery, Nrepeat
  bool use_pair_, use_walls_, use_bonds_;
  bool reference_;                      // keyword reference: the unoptimised computation (tests)
  bool scheduled_;
  bigint next_output_, next_sample_;
  int ncols_;
  std::vector<double> output_;          // rows: domains, columns: core::columns()

  std::unique_ptr<soilbag::PairContactPass> pair_;  // the pair style's contact pass ('pair yes')
  std::vector<soilbag::InteractionSource *> sources_;
  std::vector<std::uint64_t> inside_;   // per local+ghost atom: bit k = centre inside domain k
  std::vector<std::uint64_t> near_;     // per local+ghost atom of the group: bit k = centre near domain k
  std::vector<double> reduce_;          // MPI buffers of the sums
  std::vector<int> subset_;             // owned atoms near a domain (pair pass)

  void schedule(bigint from);
  void sample();
  void pair_pass();
  void source_pass();
  void particle_pass();
  bool point_in(const Domain &d, const double *p) const;
  bool near_domain(const Domain &d, const double *p, double margin) const;
  void classify(Domain &d);
  double box_volume() const;
  void follow(Domain &d);
  [[noreturn]] void fail(const std::string &msg) const;
};

}  // namespace LAMMPS_NS

#endif
#endif

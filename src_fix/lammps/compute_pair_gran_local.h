// compute pair/gran/local for LAMMPS: the touching pairs of the granular pair
// style with LIGGGHTS 3.8's columns, so that one deck (the paper's sample
// preparation and its snapshots of the force chains) writes the same files in
// both engines.  LIGGGHTS has the compute itself; LAMMPS 29 Sep 2021 has none
// (its compute pair/local gives no positions).  Built into lmp-soilbag only.
//
//   compute ID group pair/gran/local keyword ...
//   keywords (at least one; columns in this order, as LIGGGHTS writes them):
//     pos    x1 y1 z1 x2 y2 z2   centres of atoms i and j (remapped into the box)
//     vel    vx1 vy1 vz1 vx2 vy2 vz2
//     id     ID1 ID2 periodic    atom IDs; 1 if the contact crosses a periodic boundary
//     force  fx fy fz            force on i from j
//     contactArea                pi a^2 of the overlap's chord (as LIGGGHTS)
//     delta                      overlap r_i + r_j - |x_i - x_j|
// (LIGGGHTS' force_normal, force_tangential, torque, history and heatFlux are
// not offered: the error names them.)  docs/lammps.md.
#ifdef COMPUTE_CLASS
ComputeStyle(pair/gran/local,ComputePairGranLocalLammps)
#else

#ifndef SOILBAG_COMPUTE_PAIR_GRAN_LOCAL_LAMMPS_H
#define SOILBAG_COMPUTE_PAIR_GRAN_LOCAL_LAMMPS_H

#include <memory>
#include <vector>

#include "compute.h"

namespace soilbag { class PairContactPass; }

namespace LAMMPS_NS {

class ComputePairGranLocalLammps : public Compute {
 public:
  ComputePairGranLocalLammps(class LAMMPS *, int, char **);
  ~ComputePairGranLocalLammps() override;
  void init() override;
  void compute_local() override;
  double memory_usage() override;

  // one touching pair (from the pass); public for the pass's receiver
  void add(int i, int j, double fx, double fy, double fz);

 private:
  bool pos_ = false, vel_ = false, ids_ = false, force_ = false, area_ = false, delta_ = false;
  int ncols_ = 0;
  std::vector<double> rows_;  // ncols_ values per contact
  std::vector<double *> row_ptrs_;  // array_local: one pointer per row
  std::unique_ptr<soilbag::PairContactPass> pass_;
};

}  // namespace LAMMPS_NS

#endif
#endif

// Interfaces through which the package's force-producing styles (fix wall/servo:
// wall contacts; fix bag/chain: bonds) report to the styles that measure or
// check: InteractionSource gives the forces (fix stress/region: Love-Weber
// stress, fabric), StiffnessSource the springs (fix timestep/critical: one
// critical time step over every spring of the scene).  A style implements them
// next to its Fix base:
//     class FixWallServo : public Fix, public soilbag::InteractionSource, public soilbag::StiffnessSource { ... };
// and a consumer finds them with dynamic_cast over modify->fix[].
#ifndef SOILBAG_INTERACTIONS_H
#define SOILBAG_INTERACTIONS_H

#include <functional>
#include <vector>

#include "timestep.h"

namespace soilbag {

enum class InteractionKind { kPairContact = 0, kWallContact = 1, kBond = 2 };

/// One force between body A (always a particle) and body B (a particle or a wall).
struct Interaction {
  InteractionKind kind;
  int a;             ///< local index of particle A (owned by this rank)
  int b;             ///< local index of particle B (owned or ghost), -1 for a wall
  double xa[3];      ///< centre of A
  double xb[3];      ///< centre of B; for a wall the contact point
  double xc[3];      ///< point where the force acts (contact point; bond: its centre)
  double f[3];       ///< force on A from B (B feels -f); per metre of thickness in 2D
};

class InteractionSource {
 public:
  virtual ~InteractionSource() = default;
  /// Calls `visit` for every current interaction this rank reports.  Across
  /// ranks each interaction is reported exactly once (a pair or bond by the rank
  /// that owns the atom of lower tag, a wall contact by the particle's owner),
  /// with A the reporting rank's owned atom.  Values are those of the last force
  /// computation.
  virtual void for_each_interaction(const std::function<void(const Interaction &)> &visit) = 0;
};

class StiffnessSource {
 public:
  virtual ~StiffnessSource() = default;
  /// Adds the springs and dashpots this style puts on this rank's owned atoms
  /// (local index i < nlocal) to rows[i] (core/timestep.h: ParticleRows, one
  /// per owned atom, mass and moment of inertia already set): every spring
  /// acting now and every one that may act before the next check, i.e. contacts
  /// whose gap is below `reach` (a distance).  Each link is added with
  /// SpringRef{kind, source, partner atom ID (0: a wall)}, and counted in
  /// `counts` once over all ranks (by the owner of the link's atom A).  Called
  /// on every rank (it may be collective).
  virtual void add_stiffness(std::vector<core::ParticleRows> &rows, double reach, int source,
                             core::SpringCounts &counts) = 0;
};

/// Name of the scene-wide check: a style whose own time-step check covers only
/// its springs skips that check when a fix of this style is defined.
constexpr const char *kSceneTimestepStyle = "timestep/critical";

}  // namespace soilbag

#endif

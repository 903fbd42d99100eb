// Interface through which the package's force-producing styles (fix wall/servo:
// wall contacts; fix bag/chain: bonds) report their interactions to the ones
// that measure (fix stress/region: Love-Weber stress, fabric; the time-step
// check).  A style implements it next to its Fix base:
//     class FixWallServo : public Fix, public soilbag::InteractionSource { ... };
// and a consumer finds it with dynamic_cast over modify->fix[].
#ifndef SOILBAG_INTERACTIONS_H
#define SOILBAG_INTERACTIONS_H

#include <functional>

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

}  // namespace soilbag

#endif

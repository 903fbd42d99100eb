// Force control of a rigid wall (PFC's wall servo) and a built-in cyclic load
// program, engine-free.
//
// Servo law (the soilbag paper's section 3.3: Itasca PFC's servo-control of walls):
//     u = G (F_target - F_measured),   G = alpha / (K_c dt + C_c),   |u| <= v_max
// with u the wall speed towards the particles (negative: away from them), K_c
// the summed normal stiffness and C_c the summed normal dashpot coefficient of
// the wall's current contacts.  The wall speed enters the force of its
// contacts twice: through the distance it moves in a step (K_c u dt) and
// through the dashpots, which answer the speed at once (C_c u).  With this G a
// wall speed u changes the force of rigidly held contacts by alpha (F_target -
// F) in the next step: a fraction alpha of the error is corrected per step,
// whatever the stiffness or the number of contacts, so alpha in (0, 1] is
// stable without tuning and the gain follows contacts as they come and go.
// (PFC's G = alpha / (K_c dt) is the undamped case; with damped contacts it
// over-drives the dashpots: the error alternates in sign and grows once
// G C_c > 1.)  Against a softer sample (stiffness K_s < K_c behind the
// contacts, no dashpots) the error decays by (1 - alpha K_s / K_c) per step and
// a target ramp of rate R is followed with the lag R K_c dt / (alpha K_s).  No
// division by the target: a zero or near-zero target is as well defined as any
// other.  Without contacts the wall approaches at a fixed speed while the
// target is positive and stands still otherwise.
#ifndef SOILBAG_CORE_SERVO_CONTROLLER_H
#define SOILBAG_CORE_SERVO_CONTROLLER_H

#include <string>
#include <vector>

namespace soilbag {
namespace core {

struct ServoGains {
  double alpha = 0.5;     ///< fraction of the force error corrected per step, (0, 1]
  double vmax = 0.1;      ///< speed limit (m/s)
  double approach = 0.1;  ///< speed towards the particles while there is no contact (m/s)
};

inline bool servo_alpha_valid(double alpha) { return alpha > 0.0 && alpha <= 1.0; }

/// Wall speed towards the particles for the next step (see the header comment):
/// kc, cc the summed stiffness and dashpot coefficient of the current contacts.
double servo_speed(double measured, double target, double kc, double cc, double dt, const ServoGains &gains);

/// Phase codes of the load program (also the fix's output values).
enum class LoadPhase : int {
  kNone = 0,        ///< no program (another motion mode)
  kPreload = 1,     ///< approaching and settling at the preload
  kLoading = 2,     ///< ramp up to F_max
  kHoldPeak = 3,    ///< hold at F_max
  kUnloading = 4,   ///< ramp down to F_min
  kHoldTrough = 5,  ///< hold at F_min
  kDone = 6,        ///< program finished; the target stays at F_min
};

struct LoadProgramParams {
  double preload = 0.0;       ///< preload force; 0 = no preload phase
  double fmin = 0.0;          ///< trough force of every cycle
  double fmax = 0.0;          ///< peak force of every cycle
  int cycles = 1;
  double rate = 2.4e4;        ///< loading and unloading rate (force per time)
  double smooth = 0.02;       ///< time over which each ramp's rate rises from 0 to `rate` (and falls back)
  double hold_peak = 0.0;     ///< time held at F_max in every cycle
  double hold_trough = 0.0;   ///< time held at F_min at the end of every cycle
  double hold_preload = 0.05; ///< time the force must stay within tolerance of the preload
  double tolerance = 0.01;    ///< relative band around the preload that counts as reached
  // Equilibrium control (off unless eq_ratio or eq_speed is set): the holds at
  // the turning points, and after every load increment when stages > 1, end
  // when the sample is in equilibrium (judged by the adapter, which measures
  // every eq_every steps) and lasted at least hold_peak / hold_trough (0 for a
  // stage hold), or at eq_max without equilibrium.
  double eq_ratio = 0.0;      ///< force-ratio tolerance (mean unbalanced / mean contact force), 0 = not used
  double eq_speed = 0.0;      ///< plate-speed tolerance (m/s), 0 = not used
  double eq_max = 0.0;        ///< maximum time of an equilibrium hold (s), > 0 when the control is on
  int eq_every = 100;         ///< steps between two measurements (the adapter's interval)
  int stages = 1;             ///< load increments per ramp, each held to equilibrium (needs the control)
  bool equilibrium() const { return eq_ratio > 0.0 || eq_speed > 0.0; }
};

/// Empty if the parameters are usable, else what is wrong (for an error message).
std::string validate(const LoadProgramParams &p);

/// Preload, then `cycles` cycles: ramp from the current level (the preload in
/// the first cycle, F_min later) to F_max at `rate`, hold, ramp down to F_min,
/// hold.  Each ramp's rate rises linearly from 0 to `rate` in the time
/// `smooth`, stays, and falls back to 0 in the same time before the level is
/// reached (a trapezoidal rate, so the target has no kinks: a proportional
/// servo lags a ramp by a force proportional to the rate, and a rate that ends
/// smoothly lets that lag die out before the hold).  A ramp of height dF lasts
/// dF / rate + smooth.  The preload phase waits for the measured force (it ends once the
/// force has stayed within `tolerance` of the preload for `hold_preload`), so
/// it has no fixed length; from then on the program runs on time alone and
/// lasts cycles_duration().
///
/// With equilibrium control (LoadProgramParams::equilibrium()) the program
/// is a list of segments instead of a timeline: per cycle the loading ramp in
/// `stages` equal increments with an equilibrium hold after each but the last,
/// the hold at the peak, the unloading ramp likewise, the hold at the trough.
/// Each increment is a ramp of its own (trapezoidal rate, duration dF/rate +
/// smooth).  A hold ends in conclude(): at a step with a measurement whose
/// criteria hold, once its minimum time has passed (hold_peak, hold_trough, 0
/// for a stage hold), or at eq_max without equilibrium.  Without equilibrium
/// control none of this is used and the program runs on time exactly as before.
class LoadProgram {
 public:
  /// What a restart needs to continue the program exactly.
  struct State {
    bool preloaded = false;  ///< the cycles have started
    double settle = -1.0;    ///< time spent in the preload band so far, < 0 while outside
    double t = 0.0;          ///< time since the cycles started
    // equilibrium control only
    int segment = 0;         ///< current segment (segments().size(): done)
    double s = 0.0;          ///< time in the current segment
    int settled = 0;         ///< equilibrium holds that ended in equilibrium so far
    int unsettled = 0;       ///< equilibrium holds that ended at eq_max without it
  };

  /// One piece of the program with equilibrium control.
  struct Segment {
    LoadPhase phase;  ///< the output phase (a stage hold has its ramp's phase)
    int cycle;        ///< 1..cycles
    int stage;        ///< increment of its ramp, 1..stages (0 for the holds at peak and trough)
    bool hold;        ///< an equilibrium hold (else a ramp)
    double from, to;  ///< levels (a hold: from == to)
    double duration;  ///< a ramp's duration; a hold's minimum time
  };

  /// How conclude() ended a hold.
  enum class HoldEnd { kNone, kSettled, kMaxTime };

  explicit LoadProgram(const LoadProgramParams &p = LoadProgramParams());

  /// One step of length dt: advances the clock of the cycles.  Call before the
  /// step's force is known; then observe() the force.
  void advance(double dt);
  /// Books the measured force of the step (preload detection).  dt: step length.
  void observe(double measured, double dt);

  /// Equilibrium control, after the forces of a step (and before observe()):
  /// `measured` whether the adapter measured at this step, `met` whether the
  /// criteria hold there.  Ends the current equilibrium hold if it may; says how.
  HoldEnd conclude(bool measured, bool met);
  /// Equilibrium control: in an equilibrium hold, its segment and time so far.
  bool holding() const;
  double hold_time() const { return holding() ? state_.s : 0.0; }
  int stage() const;          ///< increment of the current ramp or stage hold, 0 otherwise
  const std::vector<Segment> &segments() const { return segments_; }
  /// Equilibrium control: the state of a program without it at time t since the
  /// cycles started (a restart record of an older version): the segment at t when
  /// every hold lasts its minimum time.
  void set_time(double t);

  double target() const;
  LoadPhase phase() const;
  int cycle() const;          ///< 0 during the preload, 1..N in the cycles, N when done
  double progress() const;    ///< 0 during the preload, time fraction of the cycles, 1 when done
  bool done() const;
  /// The cycles' duration (with equilibrium control: their ramps and minimum hold times).
  double cycles_duration() const { return total_; }
  /// Time left in the cycles (the whole cycles_duration() while preloading; with
  /// equilibrium control the ramps and minimum hold times left, a lower bound).
  double remaining() const;

  const State &state() const { return state_; }
  void set_state(const State &s) { state_ = s; }
  const LoadProgramParams &params() const { return p_; }

 private:
  struct Position {
    int cycle;
    LoadPhase phase;
    double target;
  };
  Position locate(double t) const;
  double ramp_duration(double height) const { return height / p_.rate + p_.smooth; }
  /// Level at time s into a ramp from `from` to `to` (either direction).
  double ramp_level(double from, double to, double s) const;

  void next_segment();
  const Segment *current() const;

  LoadProgramParams p_;
  State state_;
  std::vector<Segment> segments_;  // equilibrium control only
  double first_cycle_;  // length of cycle 1 (starts from the preload)
  double cycle_;        // length of each later cycle
  double total_;
};

}  // namespace core
}  // namespace soilbag

#endif

#include "servo_controller.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace soilbag {
namespace core {

double servo_speed(double measured, double target, double kc, double cc, double dt, const ServoGains &g) {
  if (!(kc > 0.0)) return target > 0.0 ? g.approach : 0.0;
  const double u = g.alpha / (kc * dt + cc) * (target - measured);
  return std::max(-g.vmax, std::min(g.vmax, u));
}

std::string validate(const LoadProgramParams &p) {
  std::ostringstream s;
  if (!(p.fmax > 0.0)) s << "max must be > 0, got " << p.fmax;
  else if (!(p.fmin >= 0.0)) s << "min must be >= 0, got " << p.fmin;
  else if (!(p.fmin < p.fmax)) s << "min " << p.fmin << " must be below max " << p.fmax;
  else if (!(p.preload >= 0.0 && p.preload <= p.fmax))
    s << "preload must be in [0, max = " << p.fmax << "], got " << p.preload;
  else if (p.cycles < 1) s << "cycles must be >= 1, got " << p.cycles;
  else if (!(p.rate > 0.0) || !std::isfinite(p.rate)) s << "rate must be > 0, got " << p.rate;
  else if (!(p.smooth >= 0.0)) s << "smooth must be >= 0, got " << p.smooth;
  else if (p.smooth > (p.fmax - p.fmin) / p.rate || (p.preload < p.fmax && p.smooth > (p.fmax - p.preload) / p.rate))
    s << "smooth " << p.smooth << " must not exceed the shortest ramp's time at full rate, "
      << std::min(p.fmax - p.fmin, p.fmax - p.preload) / p.rate;
  else if (!(p.hold_peak >= 0.0)) s << "hold_peak must be >= 0, got " << p.hold_peak;
  else if (!(p.hold_trough >= 0.0)) s << "hold_trough must be >= 0, got " << p.hold_trough;
  else if (!(p.hold_preload >= 0.0)) s << "hold_preload must be >= 0, got " << p.hold_preload;
  else if (!(p.tolerance > 0.0 && p.tolerance < 1.0)) s << "tolerance must be in (0, 1), got " << p.tolerance;
  return s.str();
}

LoadProgram::LoadProgram(const LoadProgramParams &p) : p_(p) {
  const double unload = ramp_duration(p_.fmax - p_.fmin);
  first_cycle_ = ramp_duration(p_.fmax - p_.preload) + p_.hold_peak + unload + p_.hold_trough;
  cycle_ = 2.0 * unload + p_.hold_peak + p_.hold_trough;
  total_ = first_cycle_ + (p_.cycles - 1) * cycle_;
  // No preload phase without a preload: the first ramp starts from zero force.
  if (!(p_.preload > 0.0)) state_.preloaded = true;
}

void LoadProgram::advance(double dt) {
  if (state_.preloaded) state_.t += dt;
}

void LoadProgram::observe(double measured, double dt) {
  if (state_.preloaded) return;
  if (std::fabs(measured - p_.preload) <= p_.tolerance * p_.preload) {
    state_.settle = state_.settle < 0.0 ? 0.0 : state_.settle + dt;
    if (state_.settle >= p_.hold_preload) {
      state_.preloaded = true;
      state_.t = 0.0;
    }
  } else {
    state_.settle = -1.0;
  }
}

LoadProgram::Position LoadProgram::locate(double t) const {
  if (t >= total_) return {p_.cycles, LoadPhase::kDone, p_.fmin};
  int cycle = 1;
  double start_level = p_.preload;
  if (t >= first_cycle_) {
    const double later = t - first_cycle_;
    const int k = std::min(p_.cycles - 2, static_cast<int>(std::floor(later / cycle_)));
    cycle = 2 + k;
    t = later - k * cycle_;
    start_level = p_.fmin;
  }
  const double load = ramp_duration(p_.fmax - start_level);
  const double unload = ramp_duration(p_.fmax - p_.fmin);
  if (t < load) return {cycle, LoadPhase::kLoading, ramp_level(start_level, p_.fmax, t)};
  t -= load;
  if (t < p_.hold_peak) return {cycle, LoadPhase::kHoldPeak, p_.fmax};
  t -= p_.hold_peak;
  if (t < unload) return {cycle, LoadPhase::kUnloading, ramp_level(p_.fmax, p_.fmin, t)};
  return {cycle, LoadPhase::kHoldTrough, p_.fmin};
}

// Trapezoidal rate of peak R and blend time b over the duration T = |dF|/R + b:
// F0 + R s^2/(2b) while it rises, F0 + R (s - b/2) at full rate, F1 - R (T-s)^2/(2b)
// while it falls (b = 0: the linear ramp F0 + R s).
double LoadProgram::ramp_level(double from, double to, double s) const {
  const double sign = to > from ? 1.0 : -1.0;
  const double rate = p_.rate, b = p_.smooth;
  const double duration = ramp_duration(std::fabs(to - from));
  if (s >= duration) return to;
  if (b > 0.0 && s < b) return from + sign * rate * s * s / (2.0 * b);
  if (b > 0.0 && s > duration - b) return to - sign * rate * (duration - s) * (duration - s) / (2.0 * b);
  return from + sign * rate * (s - 0.5 * b);
}

double LoadProgram::target() const { return state_.preloaded ? locate(state_.t).target : p_.preload; }

LoadPhase LoadProgram::phase() const { return state_.preloaded ? locate(state_.t).phase : LoadPhase::kPreload; }

int LoadProgram::cycle() const { return state_.preloaded ? locate(state_.t).cycle : 0; }

double LoadProgram::progress() const {
  if (!state_.preloaded) return 0.0;
  return total_ > 0.0 ? std::min(1.0, state_.t / total_) : 1.0;
}

double LoadProgram::remaining() const {
  if (!state_.preloaded) return total_;
  return std::max(0.0, total_ - state_.t);
}

}  // namespace core
}  // namespace soilbag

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
  else if (!(p.eq_ratio == 0.0 || (p.eq_ratio > 0.0 && p.eq_ratio < 1.0)))
    s << "eq_ratio must be in (0, 1), got " << p.eq_ratio;
  else if (!(p.eq_speed >= 0.0) || !std::isfinite(p.eq_speed)) s << "eq_speed must be > 0, got " << p.eq_speed;
  else if (p.eq_every < 1) s << "eq_every must be >= 1, got " << p.eq_every;
  else if (p.stages < 1) s << "stages must be >= 1, got " << p.stages;
  else if (p.stages > 1 && !p.equilibrium())
    s << "stages " << p.stages << " needs equilibrium control (eq_ratio and/or eq_speed): each increment is held "
      << "to equilibrium";
  else if (p.equilibrium() && !(p.eq_max > 0.0 && std::isfinite(p.eq_max)))
    s << "equilibrium control (eq_ratio, eq_speed) needs eq_max > 0, the maximum time of a hold; got " << p.eq_max;
  else if (!p.equilibrium() && p.eq_max != 0.0) s << "eq_max needs equilibrium control (eq_ratio and/or eq_speed)";
  else if (p.equilibrium() && !(p.eq_max >= p.hold_peak && p.eq_max >= p.hold_trough))
    s << "eq_max " << p.eq_max << " must not be below hold_peak " << p.hold_peak << " or hold_trough "
      << p.hold_trough << " (the minimum hold times)";
  else if (p.stages > 1) {
    double shortest = p.fmax - p.fmin;
    if (p.preload < p.fmax) shortest = std::min(shortest, p.fmax - p.preload);
    if (p.smooth > shortest / p.stages / p.rate)
      s << "smooth " << p.smooth << " must not exceed the shortest load increment's time at full rate, "
        << shortest / p.stages / p.rate << " (stages " << p.stages << ")";
  }
  return s.str();
}

LoadProgram::LoadProgram(const LoadProgramParams &p) : p_(p) {
  const double unload = ramp_duration(p_.fmax - p_.fmin);
  first_cycle_ = ramp_duration(p_.fmax - p_.preload) + p_.hold_peak + unload + p_.hold_trough;
  cycle_ = 2.0 * unload + p_.hold_peak + p_.hold_trough;
  total_ = first_cycle_ + (p_.cycles - 1) * cycle_;
  // No preload phase without a preload: the first ramp starts from zero force.
  if (!(p_.preload > 0.0)) state_.preloaded = true;
  if (!p_.equilibrium()) return;
  const int n = std::max(1, p_.stages);
  auto ramp = [&](LoadPhase phase, int cycle, double from, double to) {
    for (int k = 1; k <= n; ++k) {
      // the increments' levels from the ends, so the last one ends exactly at `to`
      const double a = k == 1 ? from : from + (to - from) * (k - 1) / n;
      const double b = k == n ? to : from + (to - from) * k / n;
      segments_.push_back({phase, cycle, k, false, a, b, ramp_duration(std::fabs(b - a))});
      if (k < n) segments_.push_back({phase, cycle, k, true, b, b, 0.0});
    }
  };
  for (int c = 1; c <= p_.cycles; ++c) {
    ramp(LoadPhase::kLoading, c, c == 1 ? p_.preload : p_.fmin, p_.fmax);
    segments_.push_back({LoadPhase::kHoldPeak, c, 0, true, p_.fmax, p_.fmax, p_.hold_peak});
    ramp(LoadPhase::kUnloading, c, p_.fmax, p_.fmin);
    segments_.push_back({LoadPhase::kHoldTrough, c, 0, true, p_.fmin, p_.fmin, p_.hold_trough});
  }
  total_ = 0.0;
  for (const Segment &g : segments_) total_ += g.duration;
}

bool LoadProgram::done() const {
  if (!p_.equilibrium()) return state_.preloaded && state_.t >= total_;
  return state_.preloaded && state_.segment >= static_cast<int>(segments_.size());
}

const LoadProgram::Segment *LoadProgram::current() const {
  if (!state_.preloaded || state_.segment >= static_cast<int>(segments_.size())) return nullptr;
  return &segments_[state_.segment];
}

void LoadProgram::next_segment() {
  ++state_.segment;
  state_.s = 0.0;
}

void LoadProgram::advance(double dt) {
  if (!state_.preloaded) return;
  state_.t += dt;
  if (!p_.equilibrium()) return;
  const Segment *g = current();
  if (!g) return;
  state_.s += dt;
  // a ramp ends on time; the rest of the step belongs to the next segment (a
  // ramp or a hold), as on the timeline without equilibrium control
  while (g && !g->hold && state_.s >= g->duration) {
    const double rest = state_.s - g->duration;
    next_segment();
    state_.s = rest;
    g = current();
  }
}

LoadProgram::HoldEnd LoadProgram::conclude(bool measured, bool met) {
  const Segment *g = current();
  if (!p_.equilibrium() || !g || !g->hold) return HoldEnd::kNone;
  if (measured && met && state_.s >= g->duration) {
    ++state_.settled;
    next_segment();
    return HoldEnd::kSettled;
  }
  // the time of a hold is a sum of steps: a rounding margin of 1e-9 of eq_max,
  // so a hold of eq_max / dt steps ends at its last step
  if (state_.s >= p_.eq_max * (1.0 - 1e-9)) {
    ++state_.unsettled;
    next_segment();
    return HoldEnd::kMaxTime;
  }
  return HoldEnd::kNone;
}

bool LoadProgram::holding() const {
  const Segment *g = p_.equilibrium() ? current() : nullptr;
  return g && g->hold;
}

int LoadProgram::stage() const {
  const Segment *g = p_.equilibrium() ? current() : nullptr;
  return g ? g->stage : 0;
}

void LoadProgram::set_time(double t) {
  state_.t = t;
  if (!p_.equilibrium()) return;
  state_.segment = 0;
  state_.s = 0.0;
  if (!state_.preloaded) return;
  while (state_.segment < static_cast<int>(segments_.size()) && t >= segments_[state_.segment].duration) {
    t -= segments_[state_.segment].duration;
    ++state_.segment;
  }
  if (state_.segment < static_cast<int>(segments_.size())) state_.s = t;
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

double LoadProgram::target() const {
  if (!state_.preloaded) return p_.preload;
  if (!p_.equilibrium()) return locate(state_.t).target;
  const Segment *g = current();
  if (!g) return p_.fmin;
  if (g->hold) return g->to;
  // the ramp_level of this increment (ramp_level takes the height from its ends)
  return ramp_level(g->from, g->to, state_.s);
}

LoadPhase LoadProgram::phase() const {
  if (!state_.preloaded) return LoadPhase::kPreload;
  if (!p_.equilibrium()) return locate(state_.t).phase;
  const Segment *g = current();
  return g ? g->phase : LoadPhase::kDone;
}

int LoadProgram::cycle() const {
  if (!state_.preloaded) return 0;
  if (!p_.equilibrium()) return locate(state_.t).cycle;
  const Segment *g = current();
  return g ? g->cycle : p_.cycles;
}

// With equilibrium control: the fraction of the segments done, a ramp counted by
// its time, a hold as 0 until it ends (its length is not known in advance), so
// the progress never falls and is exactly 1 only when the program is done.
double LoadProgram::progress() const {
  if (!state_.preloaded) return 0.0;
  if (!p_.equilibrium()) return total_ > 0.0 ? std::min(1.0, state_.t / total_) : 1.0;
  const Segment *g = current();
  if (!g) return 1.0;
  const double within = (!g->hold && g->duration > 0.0) ? std::min(1.0, state_.s / g->duration) : 0.0;
  return std::min((state_.segment + within) / static_cast<double>(segments_.size()),
                  std::nextafter(1.0, 0.0));
}

double LoadProgram::remaining() const {
  if (!state_.preloaded) return total_;
  if (!p_.equilibrium()) return std::max(0.0, total_ - state_.t);
  double left = 0.0;
  for (size_t k = state_.segment; k < segments_.size(); ++k) left += segments_[k].duration;
  if (const Segment *g = current()) left -= std::min(state_.s, g->duration);
  return std::max(0.0, left);
}

}  // namespace core
}  // namespace soilbag

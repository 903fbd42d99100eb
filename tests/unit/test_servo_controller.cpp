// Servo law and load program (src_fix/core/servo_controller.h) against closed-form
// answers of simple plants simulated here step by step.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "servo_controller.h"

using namespace soilbag::core;

namespace {

// A sample behind the wall: force K_s * (penetration), no force while the wall
// is not touching; the contacts' own stiffness, which the servo sees, is K_c.
struct Plant {
  double kc, ks;
  double x = 0.0;  // penetration of the wall into the sample (m)
  double force() const { return x > 0.0 ? ks * x : 0.0; }
  double contact_stiffness() const { return x > 0.0 ? kc : 0.0; }
};

// One servo step: measure, decide, move (the order of fix wall/servo).
double step(Plant &p, double target, double dt, const ServoGains &g) {
  const double u = servo_speed(p.force(), target, p.contact_stiffness(), 0.0, dt, g);
  p.x += u * dt;
  return u;
}

}  // namespace

TEST(ServoSpeed, CorrectsAlphaOfTheErrorPerStepOnRigidContacts) {
  ServoGains g;
  g.alpha = 0.5;
  g.vmax = 1e9;
  const double dt = 1e-5, k = 1e7;
  Plant p{k, k};
  p.x = 1e-6;
  const double target = 100.0;
  double e0 = target - p.force();
  for (int n = 1; n <= 20; ++n) {
    step(p, target, dt, g);
    EXPECT_NEAR((target - p.force()) / e0, std::pow(0.5, n), 1e-12) << n;
  }
  g.alpha = 1.0;  // alpha = 1: deadbeat, the error vanishes in one step
  p.x = 1e-6;
  step(p, target, dt, g);
  EXPECT_NEAR(p.force(), target, 1e-9);
}

TEST(ServoSpeed, SofterSampleDecaysByAlphaKsOverKc) {
  ServoGains g;
  g.alpha = 0.8;
  g.vmax = 1e9;
  const double dt = 1e-5;
  Plant p{4e7, 1e7};
  p.x = 1e-6;
  const double target = 50.0;
  const double e0 = target - p.force();
  for (int n = 1; n <= 50; ++n) step(p, target, dt, g);
  EXPECT_NEAR((target - p.force()) / e0, std::pow(1.0 - 0.8 * 0.25, 50), 1e-12);
}

// Damped contacts: the force answers the wall speed at once through the
// dashpots, F_n = K x_n + C u_(n-1) (rigidly held particles).  PFC's gain
// alpha / (K dt) ignores C and drives a period-2 oscillation once it exceeds
// 1/C; alpha / (K dt + C) converges for any C.
TEST(ServoSpeed, DampedContactsNeedTheDashpotInTheGain) {
  const double k = 4e6, c = 547.0, dt = 1e-5, target = 100.0;
  auto run = [&](double cc_seen_by_servo) {
    ServoGains g;
    g.alpha = 0.5;
    g.vmax = 1e9;
    double x = 1e-5, u_prev = 0.0, worst_late = 0.0;
    for (int n = 0; n < 4000; ++n) {
      const double f = k * x + c * u_prev;
      const double u = servo_speed(f, target, k, cc_seen_by_servo, dt, g);
      x += u * dt;
      u_prev = u;
      if (n > 3000) worst_late = std::max(worst_late, std::fabs(target - f));
    }
    return worst_late;
  };
  EXPECT_GT(run(0.0), 1e3);     // undamped gain: diverging alternation
  EXPECT_LT(run(c), 1e-9);      // dashpot in the gain: converged
  // the slowest mode of the damped loop: z = ((1-a) + sqrt((1-a)^2 + 4 a r)) / 2, r = C / (K dt + C)
  const double r = c / (k * dt + c), a = 0.5;
  const double z = (1 - a + std::sqrt((1 - a) * (1 - a) + 4 * a * r)) / 2;
  EXPECT_LT(z, 1.0);
}

TEST(ServoSpeed, SaturatesAtVmaxBothWays) {
  ServoGains g;
  g.alpha = 0.5;
  g.vmax = 0.02;
  EXPECT_DOUBLE_EQ(servo_speed(0.0, 1e6, 1e7, 0.0, 1e-5, g), 0.02);
  EXPECT_DOUBLE_EQ(servo_speed(1e6, 0.0, 1e7, 0.0, 1e-5, g), -0.02);
  // just inside the limit the law is linear
  const double u = servo_speed(100.0, 101.0, 1e7, 0.0, 1e-5, g);
  EXPECT_DOUBLE_EQ(u, 0.5 / (1e7 * 1e-5) * 1.0);
  EXPECT_LT(u, g.vmax);
}

TEST(ServoSpeed, FollowsARampWithTheLagOfAProportionalLaw) {
  // Plant with K_s < K_c: steady lag e = R K_c dt / (alpha K_s).
  ServoGains g;
  g.alpha = 0.5;
  g.vmax = 1e9;
  const double dt = 1e-5, rate = 2.4e4;
  Plant p{8e8, 1e8};
  p.x = 1e-9;
  double t = 0.0, target = 0.0, lag = 0.0;
  for (int n = 0; n < 20000; ++n) {
    target = 100.0 + rate * t;
    lag = target - p.force();
    step(p, target, dt, g);
    t += dt;
  }
  const double expected = rate * 8e8 * dt / (0.5 * 1e8);
  EXPECT_NEAR(lag, expected, 1e-6 * expected);
  // with dashpots C on the contacts: F = K_s x + C u, lag R (K_c dt + C) / (alpha K_s)
  const double c = 3e3;
  double x = 1e-9, u = 0.0;
  t = 0.0;
  for (int n = 0; n < 40000; ++n) {
    target = 100.0 + rate * t;
    lag = target - (1e8 * x + c * u);
    u = servo_speed(1e8 * x + c * u, target, 8e8, c, dt, g);
    x += u * dt;
    t += dt;
  }
  const double damped = rate * (8e8 * dt + c) / (0.5 * 1e8);
  EXPECT_NEAR(lag, damped, 1e-6 * damped);
}

TEST(ServoSpeed, ZeroAndTinyTargetsAreWellDefined) {
  ServoGains g;
  for (double target : {0.0, 1e-300, -1e-300, 1e-12}) {
    const double u = servo_speed(10.0, target, 1e7, 0.0, 1e-5, g);
    EXPECT_TRUE(std::isfinite(u));
    EXPECT_LT(u, 0.0);  // force above target: the wall backs off
  }
  // Pressing a sample with target 0: the force decays geometrically to zero and
  // the wall speed with it (no drift, no division by the target).
  Plant p{1e7, 1e7};
  p.x = 1e-5;
  g.vmax = 1e9;
  double u = 0.0;
  for (int n = 0; n < 200; ++n) u = step(p, 0.0, 1e-5, g);
  EXPECT_LE(p.force(), 1e-6 * 100.0);
  EXPECT_GE(p.x, 0.0);
  EXPECT_LE(std::fabs(u), 1e-50);
}

TEST(ServoSpeed, WithoutContactsApproachesAtTheApproachSpeed) {
  ServoGains g;
  g.approach = 0.03;
  g.vmax = 0.1;
  EXPECT_DOUBLE_EQ(servo_speed(0.0, 5.0, 0.0, 0.0, 1e-5, g), 0.03);
  EXPECT_DOUBLE_EQ(servo_speed(0.0, 0.0, 0.0, 0.0, 1e-5, g), 0.0);
  EXPECT_DOUBLE_EQ(servo_speed(0.0, -5.0, 0.0, 0.0, 1e-5, g), 0.0);
  // From a gap: approach, touch, settle on the target.
  Plant p{1e7, 1e7};
  p.x = -1e-4;
  int n = 0;
  for (; n < 100000 && p.force() == 0.0; ++n) step(p, 200.0, 1e-5, g);
  EXPECT_NEAR(n, 1e-4 / (0.03 * 1e-5), 2.0);  // 333 steps at 0.03 m/s
  for (int k = 0; k < 200; ++k) step(p, 200.0, 1e-5, g);
  EXPECT_NEAR(p.force(), 200.0, 1e-9);
}

// ---------------------------------------------------------------------------

namespace {

LoadProgramParams paper_program() {
  LoadProgramParams p;
  p.preload = 800.0;
  p.fmin = 800.0;
  p.fmax = 24000.0;
  p.cycles = 3;
  p.rate = 2.32e4;  // one second per ramp
  p.hold_peak = 0.1;
  p.hold_trough = 0.2;
  p.hold_preload = 0.01;
  p.smooth = 0.0;  // linear ramps: the timeline by hand; smoothing has its own tests
  return p;
}

// Runs the program from the end of the preload for `t` seconds in steps of dt.
LoadProgram after_preload(const LoadProgramParams &p, double t, double dt) {
  LoadProgram prog(p);
  prog.set_state({true, -1.0, 0.0});
  const long n = std::lround(t / dt);
  for (long k = 0; k < n; ++k) prog.advance(dt);
  return prog;
}

}  // namespace

TEST(LoadProgram, ValidatesItsParameters) {
  LoadProgramParams p = paper_program();
  EXPECT_EQ(validate(p), "");
  p.fmax = 0.0;
  EXPECT_EQ(validate(p), "max must be > 0, got 0");
  p = paper_program();
  p.fmin = 24000.0;
  EXPECT_EQ(validate(p), "min 24000 must be below max 24000");
  p = paper_program();
  p.preload = 3e4;
  EXPECT_EQ(validate(p), "preload must be in [0, max = 24000], got 30000");
  p = paper_program();
  p.cycles = 0;
  EXPECT_EQ(validate(p), "cycles must be >= 1, got 0");
  p = paper_program();
  p.rate = -1.0;
  EXPECT_EQ(validate(p), "rate must be > 0, got -1");
  p = paper_program();
  p.tolerance = 1.0;
  EXPECT_EQ(validate(p), "tolerance must be in (0, 1), got 1");
}

TEST(LoadProgram, TimelineOfThePaperProgram) {
  const LoadProgramParams p = paper_program();
  const LoadProgram prog(p);
  // ramps of 1 s, hold 0.1 s at the peak and 0.2 s at the trough
  EXPECT_NEAR(prog.cycles_duration(), 3 * (2.0 + 0.3), 1e-12);
  struct Sample { double t; int cycle; LoadPhase phase; double target; };
  const std::vector<Sample> samples = {
      {0.0, 1, LoadPhase::kLoading, 800.0},
      {0.5, 1, LoadPhase::kLoading, 800.0 + 0.5 * 2.32e4},
      {1.05, 1, LoadPhase::kHoldPeak, 24000.0},
      {1.35, 1, LoadPhase::kUnloading, 24000.0 - 0.25 * 2.32e4},
      {2.2, 1, LoadPhase::kHoldTrough, 800.0},
      {2.3 + 0.25, 2, LoadPhase::kLoading, 800.0 + 0.25 * 2.32e4},
      {2 * 2.3 + 2.15, 3, LoadPhase::kHoldTrough, 800.0},
      {3 * 2.3 + 0.01, 3, LoadPhase::kDone, 800.0},
  };
  for (const Sample &s : samples) {
    const LoadProgram q = after_preload(p, s.t, 1e-5);
    EXPECT_EQ(q.cycle(), s.cycle) << s.t;
    EXPECT_EQ(q.phase(), s.phase) << s.t;
    EXPECT_NEAR(q.target(), s.target, 1e-6) << s.t;
  }
}

TEST(LoadProgram, FirstCycleStartsFromThePreloadLaterOnesFromTheMinimum) {
  LoadProgramParams p = paper_program();
  p.preload = 400.0;  // below F_min: cycle 1 starts lower
  const LoadProgram prog(p);
  EXPECT_NEAR(prog.cycles_duration(), (23600.0 + 23200.0) / 2.32e4 + 0.3 + 2 * 2.3, 1e-12);
  EXPECT_NEAR(after_preload(p, 0.5, 1e-5).target(), 400.0 + 0.5 * 2.32e4, 1e-6);
}

TEST(LoadProgram, SmoothRampsHaveATrapezoidalRate) {
  LoadProgramParams p = paper_program();
  p.smooth = 0.05;
  p.cycles = 1;
  const LoadProgram prog(p);
  const double b = 0.05, R = 2.32e4;
  // each ramp lasts dF / R + b
  EXPECT_NEAR(prog.cycles_duration(), 2 * (23200.0 / R + b) + 0.3, 1e-12);
  const double dt = 1e-5;
  // sample the first ramp: level continuous, rate continuous, never above R,
  // R s^2 / (2b) at the start, F_max - R (T - s)^2 / (2b) at the end
  const double T = 23200.0 / R + b;
  double last = 800.0, last_rate = 0.0, worst_jump = 0.0, top_rate = 0.0;
  for (double s : {0.01, 0.03, 0.5, T - 0.02}) {
    const LoadProgram q = after_preload(p, s, dt);
    if (s < b) EXPECT_NEAR(q.target(), 800.0 + R * s * s / (2 * b), 1e-6) << s;
    else if (s > T - b) EXPECT_NEAR(q.target(), 24000.0 - R * (T - s) * (T - s) / (2 * b), 1e-6) << s;
    else EXPECT_NEAR(q.target(), 800.0 + R * (s - b / 2), 1e-6) << s;
  }
  LoadProgram q(p);
  q.set_state({true, -1.0, 0.0});
  for (long n = 0; n < std::lround(T / dt) + 10; ++n) {
    q.advance(dt);
    const double rate = (q.target() - last) / dt;
    worst_jump = std::max(worst_jump, std::fabs(rate - last_rate));
    top_rate = std::max(top_rate, rate);
    last = q.target();
    last_rate = rate;
  }
  EXPECT_LE(top_rate, R * (1 + 1e-6));
  EXPECT_GE(top_rate, R * (1 - 1e-6));
  EXPECT_LE(worst_jump, R * dt / b * 1.01 + 1e-6);  // rate changes by at most R dt / b per step
  EXPECT_EQ(q.phase(), LoadPhase::kHoldPeak);
  EXPECT_EQ(q.target(), 24000.0);
  // too long a blend for the ramps is refused
  p.smooth = 1.5;
  EXPECT_EQ(validate(p), "smooth 1.5 must not exceed the shortest ramp's time at full rate, 1");
}

TEST(LoadProgram, ProgressRunsFromZeroToOneAndTheEndIsKnown) {
  const LoadProgramParams p = paper_program();
  LoadProgram prog(p);
  EXPECT_EQ(prog.progress(), 0.0);
  EXPECT_EQ(prog.phase(), LoadPhase::kPreload);
  EXPECT_EQ(prog.cycle(), 0);
  EXPECT_DOUBLE_EQ(prog.remaining(), prog.cycles_duration());
  prog.set_state({true, -1.0, 0.0});
  const double dt = 1e-3;
  double last = -1.0;
  long steps = 0;
  while (!prog.done()) {
    EXPECT_GE(prog.progress(), last);
    EXPECT_NEAR(prog.remaining(), prog.cycles_duration() - steps * dt, 1e-9);
    last = prog.progress();
    prog.advance(dt);
    ++steps;
  }
  EXPECT_EQ(prog.progress(), 1.0);
  EXPECT_EQ(prog.remaining(), 0.0);
  EXPECT_NEAR(steps * dt, prog.cycles_duration(), dt);
}

TEST(LoadProgram, PreloadEndsAfterTheForceStaysInTheBand) {
  LoadProgramParams p = paper_program();
  p.hold_preload = 0.003;
  p.tolerance = 0.01;
  LoadProgram prog(p);
  const double dt = 1e-3;
  // below the band: nothing happens
  for (int k = 0; k < 5; ++k) { prog.advance(dt); prog.observe(700.0, dt); }
  EXPECT_EQ(prog.phase(), LoadPhase::kPreload);
  EXPECT_DOUBLE_EQ(prog.target(), 800.0);
  // in the band for 2 steps (2 ms of the 3 needed), then out: the clock resets
  for (double f : {795.0, 805.0, 790.0}) { prog.advance(dt); prog.observe(f, dt); }
  EXPECT_EQ(prog.phase(), LoadPhase::kPreload);
  EXPECT_LT(prog.state().settle, 0.0);
  // in the band: entering counts 0, then 1, 2, 3 ms -> the cycles start on the 4th step
  int k = 0;
  for (; k < 10 && prog.phase() == LoadPhase::kPreload; ++k) { prog.advance(dt); prog.observe(801.0, dt); }
  EXPECT_EQ(k, 4);
  EXPECT_EQ(prog.phase(), LoadPhase::kLoading);
  EXPECT_EQ(prog.cycle(), 1);
  EXPECT_DOUBLE_EQ(prog.target(), 800.0);  // the ramp starts where the preload ends
  prog.advance(dt);
  EXPECT_NEAR(prog.target(), 800.0 + 2.32e4 * dt, 1e-9);
}

TEST(LoadProgram, NoPreloadStartsTheFirstRampAtZero) {
  LoadProgramParams p = paper_program();
  p.preload = 0.0;
  LoadProgram prog(p);
  EXPECT_EQ(prog.phase(), LoadPhase::kLoading);
  EXPECT_EQ(prog.target(), 0.0);
  prog.advance(0.5);
  EXPECT_NEAR(prog.target(), 0.5 * 2.32e4, 1e-9);
}

TEST(LoadProgram, StateRoundTripContinuesIdentically) {
  const LoadProgramParams p = paper_program();
  LoadProgram a(p);
  for (int k = 0; k < 50; ++k) { a.advance(1e-3); a.observe(800.0, 1e-3); }
  for (int k = 0; k < 1234; ++k) a.advance(1e-3);
  LoadProgram b(p);
  b.set_state(a.state());
  for (int k = 0; k < 777; ++k) { a.advance(1e-3); b.advance(1e-3); }
  EXPECT_EQ(a.target(), b.target());
  EXPECT_EQ(a.state().t, b.state().t);
  EXPECT_EQ(a.phase(), b.phase());
}

// The program driving the servo on a plant: the force follows the target with
// the proportional lag, and the plateaus are reached exactly.
TEST(LoadProgram, DrivesTheServoOnAPlant) {
  for (double smooth : {0.0, 0.02}) {
  LoadProgramParams p = paper_program();
  p.cycles = 1;
  p.smooth = smooth;
  LoadProgram prog(p);
  ServoGains g;
  g.alpha = 0.5;
  g.vmax = 1.0;
  g.approach = 0.05;
  const double dt = 1e-5;
  Plant plant{8e8, 2e8};
  plant.x = -5e-5;
  double worst_ramp = 0.0, worst_plateau = 0.0;
  long n = 0;
  while (!prog.done() && n < 10000000) {
    prog.advance(dt);
    const double f = plant.force();
    prog.observe(f, dt);
    const LoadPhase ph = prog.phase();
    const double err = std::fabs(f - prog.target());
    if (ph == LoadPhase::kLoading || ph == LoadPhase::kUnloading) worst_ramp = std::max(worst_ramp, err);
    if (ph == LoadPhase::kHoldPeak || ph == LoadPhase::kHoldTrough)
      worst_plateau = std::max(worst_plateau, err / prog.target());
    plant.x += servo_speed(f, prog.target(), plant.contact_stiffness(), 0.0, dt, g) * dt;
    ++n;
  }
  ASSERT_TRUE(prog.done());
  const double lag = p.rate * 8e8 * dt / (0.5 * 2e8);
  EXPECT_LE(worst_ramp, lag * (1 + 1e-6) + 1e-6);
  EXPECT_GE(worst_ramp, 0.99 * lag);
  if (smooth == 0.0) {
    EXPECT_LE(worst_plateau, lag / 800.0 + 1e-9);  // the lag at the end of a ramp, then decays
    EXPECT_GE(worst_plateau, 0.5 * lag / 800.0);
  } else {
    // the lag follows the rate down during the blend: time constant tau = K_c dt/(alpha K_s)
    const double tau = 8e8 * dt / (0.5 * 2e8);
    EXPECT_LE(worst_plateau, 2.0 * p.rate * tau * tau / smooth / 800.0);
  }
  }
}

// --- equilibrium control -----------------------------------------------------------

namespace {

LoadProgramParams equilibrium_program(int stages) {
  LoadProgramParams p = paper_program();  // ramps of 1 s, holds 0.1 s (peak), 0.2 s (trough) minimum
  p.eq_ratio = 1e-5;
  p.eq_max = 2.0;
  p.stages = stages;
  return p;
}

// Advances a started program until it leaves the current segment or `limit` steps
// passed; returns the steps taken.  `met` says at which step counts the criteria hold.
long run_segment(LoadProgram &prog, double dt, long limit, const std::function<bool(long)> &met, int every = 1) {
  const int start = prog.state().segment;
  long n = 0;
  while (prog.state().segment == start && n < limit) {
    prog.advance(dt);
    ++n;
    const bool measured = n % every == 0;
    prog.conclude(measured, measured && met(n));
  }
  return n;
}

}  // namespace

TEST(LoadProgramEquilibrium, ValidatesItsParameters) {
  LoadProgramParams p = equilibrium_program(2);
  EXPECT_EQ(validate(p), "");
  p.eq_max = 0.0;
  EXPECT_EQ(validate(p), "equilibrium control (eq_ratio, eq_speed) needs eq_max > 0, the maximum time of a hold; got 0");
  p = equilibrium_program(1);
  p.eq_max = 0.15;
  EXPECT_EQ(validate(p), "eq_max 0.15 must not be below hold_peak 0.1 or hold_trough 0.2 (the minimum hold times)");
  p = paper_program();
  p.stages = 4;
  EXPECT_EQ(validate(p), "stages 4 needs equilibrium control (eq_ratio and/or eq_speed): each increment is held to "
                         "equilibrium");
  p = paper_program();
  p.eq_max = 1.0;
  EXPECT_EQ(validate(p), "eq_max needs equilibrium control (eq_ratio and/or eq_speed)");
  p = equilibrium_program(1);
  p.eq_ratio = 1.0;
  EXPECT_EQ(validate(p), "eq_ratio must be in (0, 1), got 1");
  p = equilibrium_program(1);
  p.eq_every = 0;
  EXPECT_EQ(validate(p), "eq_every must be >= 1, got 0");
  // increments of 23200/10 N at 2.32e4 N/s last 0.1 s at full rate: smooth 0.2 is too long
  p = equilibrium_program(10);
  p.smooth = 0.2;
  EXPECT_EQ(validate(p), "smooth 0.2 must not exceed the shortest load increment's time at full rate, 0.1 (stages 10)");
}

TEST(LoadProgramEquilibrium, SegmentsSplitEachRampIntoHeldIncrements) {
  const LoadProgram prog(equilibrium_program(3));
  const auto &g = prog.segments();
  // per cycle: 3 increments and 2 stage holds up, the peak hold, the same down, the trough hold
  ASSERT_EQ(g.size(), 3u * 12u);
  const double up = 23200.0 / 3;
  EXPECT_EQ(g[0].from, 800.0);
  EXPECT_NEAR(g[0].to, 800.0 + up, 1e-9);
  EXPECT_TRUE(g[1].hold);
  EXPECT_EQ(g[1].phase, LoadPhase::kLoading);
  EXPECT_EQ(g[1].stage, 1);
  EXPECT_EQ(g[1].duration, 0.0);  // a stage hold has no minimum time
  EXPECT_EQ(g[4].to, 24000.0);    // the last increment ends exactly at the peak
  EXPECT_EQ(g[5].phase, LoadPhase::kHoldPeak);
  EXPECT_EQ(g[5].duration, 0.1);
  EXPECT_EQ(g[10].to, 800.0);
  EXPECT_EQ(g[11].phase, LoadPhase::kHoldTrough);
  EXPECT_EQ(g[11].duration, 0.2);
  EXPECT_NEAR(g[0].duration, up / 2.32e4, 1e-12);  // smooth 0 in this program
  // ramps plus minimum holds: the same as the program without stages
  EXPECT_NEAR(prog.cycles_duration(), 3 * 2.3, 1e-9);
}

TEST(LoadProgramEquilibrium, AHoldEndsAtTheFirstMeasurementThatMeetsTheCriteriaAfterItsMinimum) {
  const double dt = 1e-3;
  LoadProgram prog(equilibrium_program(1));
  prog.set_state({true, -1.0, 0.0});
  // the ramp ends on time (1 s) whatever the criteria
  EXPECT_EQ(run_segment(prog, dt, 5000, [](long) { return true; }), 1000);
  EXPECT_EQ(prog.phase(), LoadPhase::kHoldPeak);
  EXPECT_TRUE(prog.holding());
  EXPECT_EQ(prog.target(), 24000.0);
  // met from the start, measured every 30 steps: not before the minimum 0.1 s, then at the first measurement
  EXPECT_EQ(run_segment(prog, dt, 5000, [](long) { return true; }, 30), 120);
  EXPECT_EQ(prog.phase(), LoadPhase::kUnloading);
  EXPECT_FALSE(prog.holding());
  EXPECT_EQ(prog.state().settled, 1);
  EXPECT_EQ(prog.target(), 24000.0);  // the unloading starts from the hold's level
  // unloading ramp, then the trough hold: met only from step 700 on, measured every 50 steps
  EXPECT_EQ(run_segment(prog, dt, 5000, [](long) { return false; }), 1000);
  EXPECT_EQ(prog.phase(), LoadPhase::kHoldTrough);
  EXPECT_EQ(run_segment(prog, dt, 5000, [](long n) { return n >= 700; }, 50), 700);
  EXPECT_EQ(prog.phase(), LoadPhase::kLoading);
  EXPECT_EQ(prog.cycle(), 2);
  // a hold that never settles ends at eq_max = 2 s, counted apart
  run_segment(prog, dt, 5000, [](long) { return false; });
  EXPECT_EQ(run_segment(prog, dt, 5000, [](long) { return false; }), 2000);
  EXPECT_EQ(prog.state().unsettled, 1);
  EXPECT_EQ(prog.state().settled, 2);
  EXPECT_EQ(prog.phase(), LoadPhase::kUnloading);
}

TEST(LoadProgramEquilibrium, ProgressNeverFallsAndIsOneOnlyWhenDone) {
  const double dt = 1e-3;
  LoadProgram prog(equilibrium_program(2));
  prog.set_state({true, -1.0, 0.0});
  double last = 0.0;
  long n = 0;
  int stage_holds = 0;
  bool was_holding = false;
  while (!prog.done() && n < 100000) {
    prog.advance(dt);
    ++n;
    prog.conclude(n % 10 == 0, n % 370 == 0);  // settles now and then
    EXPECT_GE(prog.progress(), last);
    if (!prog.done()) {
      EXPECT_LT(prog.progress(), 1.0);
    }
    if (prog.holding() && !was_holding && prog.stage() == 1) ++stage_holds;
    was_holding = prog.holding();
    last = prog.progress();
  }
  EXPECT_TRUE(prog.done());
  EXPECT_EQ(prog.progress(), 1.0);
  EXPECT_EQ(prog.phase(), LoadPhase::kDone);
  EXPECT_EQ(prog.target(), 800.0);
  EXPECT_EQ(stage_holds, 2 * 3);  // one in each ramp of the 3 cycles
  EXPECT_EQ(prog.state().settled + prog.state().unsettled, 3 * 4);
}

// A restart record without equilibrium state (format version 1) continues at
// the segment its time gives with every hold at its minimum: with one stage the
// same cycle, phase and target as the time-based program.
TEST(LoadProgramEquilibrium, TimeOfAnOlderRecordMapsOntoTheSegments) {
  const LoadProgramParams timed = paper_program();
  const LoadProgramParams eq = equilibrium_program(1);
  for (double t : {0.3, 1.05, 1.35, 2.2, 2.55, 6.75, 7.0}) {
    LoadProgram a(timed), b(eq);
    a.set_state({true, -1.0, t});
    b.set_state({true, -1.0, 0.0});
    b.set_time(t);
    EXPECT_EQ(a.cycle(), b.cycle()) << t;
    EXPECT_EQ(a.phase(), b.phase()) << t;
    EXPECT_NEAR(a.target(), b.target(), 1e-6) << t;
    EXPECT_EQ(a.done(), b.done()) << t;
  }
}

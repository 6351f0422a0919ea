// The partner-following pace estimate and the partner event state machine (control/reproduction.hpp), without a bus.
#include <gtest/gtest.h>

#include <cmath>

#include "cocarry/control/reproduction.hpp"

namespace cocarry {
namespace {

constexpr double kDt = 1e-3;

TEST(PhaseEstimator, PaceFollowsTheForceAlongThePathWithItsTimeConstant) {
  PhaseEstimator ph(10.0, 2.0, 0.1, kDt);
  EXPECT_DOUBLE_EQ(ph.rate(), 1.0);
  // Partner pulling 5 N ahead: target pace 1.5; after one time constant 1 - 1/e of the way.
  for (int i = 0; i < 100; ++i) ph.update(5.0);
  EXPECT_NEAR(ph.rate(), 1.0 + 0.5 * (1 - std::exp(-1.0)), 1e-9);
  for (int i = 0; i < 2000; ++i) ph.update(5.0);
  EXPECT_NEAR(ph.rate(), 1.5, 1e-9);
  // Holding back with the reference force or more: pace 0 (never negative: the task does not run backwards).
  for (int i = 0; i < 2000; ++i) ph.update(-25.0);
  EXPECT_NEAR(ph.rate(), 1.5 * std::exp(-20.0), 1e-12);  // 20 time constants from 1.5 towards 0
  // Bounded above.
  for (int i = 0; i < 3000; ++i) ph.update(1000.0);
  EXPECT_NEAR(ph.rate(), 2.0, 1e-9);
  // Non-finite force counts as none.
  ph.reset();
  for (int i = 0; i < 3000; ++i) ph.update(NAN);
  EXPECT_NEAR(ph.rate(), 1.0, 1e-9);
  EXPECT_THROW(PhaseEstimator(0.0, 2.0, 0.1, kDt), InputError);
  EXPECT_THROW(PhaseEstimator(10.0, 0.5, 0.1, kDt), InputError);
}

ReproductionParams monitorParams() {
  ReproductionParams p;
  p.hysteresis.on_ticks = 20;
  p.hysteresis.off_ticks = 200;
  p.hysteresis.clear_ratio = 0.7;
  return p;
}

// Runs n ticks of one input; returns the tick (1-based) at which the event first was `want` (0: never).
int runUntil(PartnerMonitor& m, const MonitorInput& in, int n, int want) {
  for (int i = 1; i <= n; ++i)
    if (m.update(in) == want) return i;
  return 0;
}

TEST(PartnerMonitor, ReleaseIsClassifiedFromTheSupportResidualWithinTheHysteresis) {
  PartnerMonitor m(monitorParams(), kDt);
  MonitorInput quiet;
  quiet.ratio = 0.3;
  EXPECT_EQ(runUntil(m, quiet, 1000, kEventReleased), 0);
  MonitorInput rel;
  rel.ratio = 3.0;
  rel.support_residual = 12.0;
  rel.horizontal_residual = 1.0;
  EXPECT_EQ(runUntil(m, rel, 1000, kEventReleased), 20);  // on_ticks = 20 ms, well inside 0.3 s
  // Clears after off_ticks under clear_ratio.
  EXPECT_EQ(runUntil(m, quiet, 1000, kEventNone), 200);
  EXPECT_STREQ(partnerEventName(kEventReleased), "partner_released");
}

TEST(PartnerMonitor, ReleaseThatFirstUnloadsTheGraspIsStillARelease) {
  // Pivot grasp: the released box swings down and the grasp first carries less than learned (negative support
  // residual), with the swing's horizontal force smaller than that change.
  PartnerMonitor m(monitorParams(), kDt);
  MonitorInput rel;
  rel.ratio = 1.2;
  rel.support_residual = -3.6;
  rel.horizontal_residual = 0.9;
  rel.horizontal_force = 2.3;
  EXPECT_EQ(runUntil(m, rel, 1000, kEventReleased), 20);
}

TEST(PartnerMonitor, LargeHorizontalForceIsAnImpulseThatBecomesAPushIfItLasts) {
  ReproductionParams p = monitorParams();
  p.impulse_force_n = 40;
  p.impulse_max_s = 0.5;
  PartnerMonitor m(p, kDt);
  MonitorInput imp;
  imp.ratio = 2.0;
  imp.horizontal_residual = 6.0;
  imp.horizontal_force = 60.0;
  EXPECT_EQ(runUntil(m, imp, 100, kEventImpulse), 20);
  // Still there 0.5 s after it began: a push.
  EXPECT_EQ(runUntil(m, imp, 1000, kEventPushing), 500);
  MonitorInput quiet;
  EXPECT_EQ(runUntil(m, quiet, 1000, kEventNone), 200);
  // A smaller sustained force is a push from the start.
  MonitorInput push = imp;
  push.horizontal_force = 25.0;
  EXPECT_EQ(runUntil(m, push, 100, kEventPushing), 20);
}

TEST(PartnerMonitor, StopRuleRaisesAfterStopDetectAndClearsWhenThePartnerWalksOn) {
  ReproductionParams p = monitorParams();
  p.stop_detect_s = 0.1;
  PartnerMonitor m(p, kDt);
  MonitorInput st;
  st.stopped = true;
  EXPECT_EQ(runUntil(m, st, 1000, kEventStopped), 100);
  // The partner holding back against the stopped robot raises the score: still the stop, not a push.
  MonitorInput hold = st;
  hold.ratio = 2.0;
  hold.horizontal_residual = 3.0;
  hold.horizontal_force = 15.0;
  EXPECT_EQ(runUntil(m, hold, 200, kEventPushing), 0);
  EXPECT_EQ(m.event(), kEventStopped);
  MonitorInput walk;
  EXPECT_EQ(runUntil(m, walk, 1000, kEventNone), 200);
}

TEST(PartnerMonitor, CapacityTakesPrecedenceAndClearsBelowItsClearRatio) {
  ReproductionParams p = monitorParams();
  p.capacity_ratio = 0.95;
  p.capacity_clear_ratio = 0.9;
  PartnerMonitor m(p, kDt);
  MonitorInput cap;
  cap.torque_ratio = 0.97;
  cap.ratio = 3.0;
  cap.support_residual = 5.0;
  EXPECT_EQ(runUntil(m, cap, 100, kEventCapacity), 20);
  MonitorInput margin = cap;
  margin.torque_ratio = 0.92;  // below the raise level, above the clear level: still exceeded
  EXPECT_EQ(runUntil(m, margin, 1000, kEventNone), 0);
  EXPECT_EQ(m.event(), kEventCapacity);
  MonitorInput ok;
  ok.torque_ratio = 0.5;
  EXPECT_EQ(runUntil(m, ok, 1000, kEventNone), 200);
}

}  // namespace
}  // namespace cocarry

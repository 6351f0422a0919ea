// The partner-following pace estimate and the partner event state machine (control/reproduction.hpp), without a bus.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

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

TEST(PartnerMonitor, WithTheEncoderTheScoreNamesAReleaseOnlyOnceTheFarEndHasLeftItsLevel) {
  // A support residual over the threshold while the encoder sees the partner's end at its level is the robot's own
  // height against the learned lift (after a re-grasp), not a release: nothing is raised. The same residual once the
  // far end has left its level is the release, named within the hysteresis; without a level known (no encoder, or
  // none taken yet in this stage) the score alone names it, as before.
  MonitorInput held;
  held.ratio = 3.0;
  held.support_residual = 12.0;
  held.horizontal_residual = 1.0;
  held.far_end_level_known = true;
  held.far_end_level = true;
  PartnerMonitor m(monitorParams(), kDt);
  EXPECT_EQ(runUntil(m, held, 2000, kEventReleased), 0) << "the partner holds their end";
  EXPECT_EQ(m.event(), kEventNone);
  MonitorInput left = held;
  left.far_end_level = false;
  const int named = runUntil(m, left, 1000, kEventReleased);
  EXPECT_GE(named, 1);
  EXPECT_LE(named, 20);
  MonitorInput unknown = held;
  unknown.far_end_level_known = false;
  PartnerMonitor m2(monitorParams(), kDt);
  EXPECT_EQ(runUntil(m2, unknown, 1000, kEventReleased), 20);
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
  // A smaller force ramped in over 0.2 s (125 N/s, under impulse_rate_n_s) is a push from the start.
  MonitorInput push = imp;
  int raised_push = 0;
  for (int i = 1; i <= 100 && !raised_push; ++i) {
    push.horizontal_force = 25.0 * std::min(1.0, i * kDt / 0.2);
    if (m.update(push) == kEventPushing) raised_push = i;
  }
  EXPECT_EQ(raised_push, 20);
  EXPECT_EQ(runUntil(m, quiet, 1000, kEventNone), 200);
  // The same 20 N arriving in one tick (a stumble through the pivot grasp: a third of it reaches the flange) is an
  // impulse although it is under impulse_force_n: it rose faster than impulse_rate_n_s.
  MonitorInput stumble = imp;
  stumble.horizontal_force = 20.0;
  EXPECT_EQ(runUntil(m, stumble, 100, kEventImpulse), 20);
}

TEST(PartnerMonitor, ASpikeWhosePeakIsNearTheThresholdIsAnImpulseByItsRiseFromBeforeIt) {
  // The score's threshold at 16 N of horizontal force (the horizontal part outside the carry at 2x its threshold, the
  // spread at its 2 N floor). A stumble's spike at the flange: 0 to 18 N in 10 ms, then ~16 N; the score goes over at
  // 16 N, when the force on the tick before was already ~16 N. Its rise is measured from the smallest force in the
  // rise window before it (0 N): partner_impulse. Before session 22 (from the tick before) it was a push (a 4 kg lift's
  // stumble named partner_pushing first). A push ramped in at 100 N/s (the simulated push's 0.2 s ramp to 20 N) to
  // the same force is still a push.
  const ReproductionParams p = monitorParams();
  ASSERT_GT(p.impulse_rate_n_s, 100.0);
  for (const bool spike : {true, false}) {
    SCOPED_TRACE(spike);
    PartnerMonitor m(p, kDt);
    MonitorInput in;
    for (int i = 0; i < 100; ++i) m.update(in);
    int first = kEventNone;
    for (int i = 1; i <= 400 && first == kEventNone; ++i) {
      const double f = spike ? (i <= 10 ? 1.8 * i : 17.0) : std::min(20.0, 0.1 * i);
      in.horizontal_force = f;
      in.horizontal_residual = f / 2.0;
      in.ratio = f / 16.0;
      first = m.update(in);
    }
    EXPECT_EQ(first, spike ? kEventImpulse : kEventPushing) << partnerEventName(first);
  }
}

TEST(PartnerMonitor, APushAlongTheCarrysDirectionIsThePartnerLeadingNotAnEvent) {
  // The same push-sized horizontal force (10 N, over the score's threshold, under impulse_force_n, rising slowly):
  // sideways or backwards it is partner_pushing; pulling along the learned carry direction (cos >= push_lead_cos)
  // it is the partner leading, no event, also when a push already raised turns along the carry.
  const ReproductionParams p = monitorParams();
  ASSERT_LT(p.push_lead_cos, 0.95);  // the premise: 0.95 counts as along the carry
  MonitorInput push;
  push.ratio = 3.0;
  push.horizontal_residual = 6.0;
  push.support_residual = 0.5;
  push.horizontal_force = 10.0;
  ASSERT_LT(push.horizontal_force, p.impulse_force_n);
  // The force is there before the score goes over (a push that built up: not a sudden rise, impulse_rate_n_s).
  MonitorInput before = push;
  before.ratio = 0.3;
  const auto primed = [&](const ReproductionParams& q) {
    auto m = std::make_unique<PartnerMonitor>(q, kDt);
    for (int i = 0; i < 10; ++i) m->update(before);
    return m;
  };
  for (const double cos_along : {0.0, -1.0, p.push_lead_cos - 0.05}) {
    auto m = primed(p);
    push.force_along_carry = cos_along;
    EXPECT_EQ(runUntil(*m, push, 1000, kEventPushing), 20) << cos_along;
  }
  {
    auto m = primed(p);
    push.force_along_carry = 0.95;
    EXPECT_EQ(runUntil(*m, push, 1000, kEventPushing), 0);
    EXPECT_EQ(m->event(), kEventNone);
  }
  {
    auto m = primed(p);
    push.force_along_carry = 0.0;
    ASSERT_EQ(runUntil(*m, push, 1000, kEventPushing), 20);
    push.force_along_carry = 0.95;
    EXPECT_EQ(m->update(push), kEventNone);  // turned along the carry: cleared at once
    EXPECT_EQ(runUntil(*m, push, 1000, kEventPushing), 0);
  }
  {
    ReproductionParams off = p;
    off.push_lead_cos = 1.5;  // off: every such force is a push
    auto m = primed(off);
    push.force_along_carry = 1.0;
    EXPECT_EQ(runUntil(*m, push, 1000, kEventPushing), 20);
  }
  {
    // An impulse (force over impulse_force_n) along the carry is still an impulse; lasting, it is the lead.
    PartnerMonitor m(p, kDt);
    MonitorInput stumble = push;
    stumble.horizontal_force = p.impulse_force_n + 5.0;
    stumble.force_along_carry = 1.0;
    EXPECT_EQ(runUntil(m, stumble, 1000, kEventImpulse), 20);
    EXPECT_EQ(runUntil(m, stumble, 1000, kEventNone), static_cast<int>(std::lround(p.impulse_max_s / kDt)));
  }
  ReproductionParams bad = p;
  bad.push_lead_cos = NAN;
  EXPECT_THROW(bad.validate(), InputError);
}

TEST(PartnerMonitor, EncoderSwingIsAPushUntilItAcceleratesLikeAStumble) {
  ReproductionParams p = monitorParams();
  p.impulse_swing_accel = 6.0;
  p.impulse_rate_n_s = 200.0;
  p.impulse_force_n = 40.0;
  PartnerMonitor m(p, kDt);
  // The object turns about the grasp (the swing rule holds) at a push's acceleration: pushing after on_ticks.
  MonitorInput push;
  push.far_end_swinging = true;
  push.swing_accel = 2.7;
  EXPECT_EQ(runUntil(m, push, 100, kEventPushing), 20);
  // The robot's own reaction shakes the flange (12 N in 20 ms, 600 N/s) and raises the score: the swing, not the
  // flange force, witnesses what the partner did, so still a push.
  MonitorInput shake = push;
  shake.ratio = 1.5;
  shake.horizontal_residual = 5.0;
  shake.horizontal_force = 12.0;
  m.update(push);  // the tick before the score goes over: 0 N at the flange
  EXPECT_EQ(runUntil(m, shake, 200, kEventImpulse), 0);
  EXPECT_EQ(m.event(), kEventPushing);
  MonitorInput quiet;
  EXPECT_EQ(runUntil(m, quiet, 1000, kEventNone), 200);
  // A swing that accelerates at impulse_swing_accel within the push's first ticks is renamed an impulse at once.
  EXPECT_EQ(runUntil(m, push, 100, kEventPushing), 20);
  MonitorInput step = push;
  step.swing_accel = 15.0;
  EXPECT_EQ(runUntil(m, step, 10, kEventImpulse), 1);
  EXPECT_EQ(runUntil(m, quiet, 1000, kEventNone), 200);
  // Accelerating so from its first tick: raised as an impulse.
  EXPECT_EQ(runUntil(m, step, 100, kEventImpulse), 20);
  EXPECT_EQ(runUntil(m, quiet, 1000, kEventNone), 200);
  // A score raised with the object not swinging (a push along it, or no encoder) keeps the flange's rise-rate rule.
  MonitorInput along;
  along.ratio = 2.0;
  along.horizontal_residual = 6.0;
  along.horizontal_force = 20.0;
  EXPECT_EQ(runUntil(m, along, 100, kEventImpulse), 20);
  EXPECT_THROW(
      [] {
        ReproductionParams bad;
        bad.impulse_swing_accel = 0;
        bad.validate();
      }(),
      InputError);
}

TEST(PartnerMonitor, ASwingOrScoreWhileThePartnerLeadsIsTheLeadsOneClassificationPerDisturbance) {
  // The push_along trace (session 19): a 15 N pull along a carry 56 degrees off the object's axis swings the far end
  // ahead (the swing rule), the robot's own response then raises the score with the force rising at ~400 N/s. Led
  // (MonitorInput::partner_leading, from the policy's lead rule): nothing is raised through the swing, the score, the
  // rise and the force turning off the carry; the lead's latch outlasts the policy's flag while the swing or the score
  // is raised, and a fresh swing once both are quiet is a push again. A stumble (swing acceleration) or an
  // impulse-sized force during a lead is still an impulse.
  const ReproductionParams p = monitorParams();
  PartnerMonitor m(p, kDt);
  MonitorInput lead;
  lead.far_end_swinging = true;
  lead.swing_accel = 2.0;
  lead.partner_leading = true;
  lead.horizontal_force = 5.0;
  lead.force_along_carry = 0.47;
  EXPECT_EQ(runUntil(m, lead, 100, kEventPushing), 0) << "the lead's swing";
  MonitorInput rise = lead;  // the score goes over, the force 5 -> 16 N in a tick (above impulse_rate_n_s)
  rise.ratio = 1.6;
  rise.horizontal_residual = 6.0;
  rise.horizontal_force = 16.0;
  rise.force_along_carry = 0.6;
  ASSERT_LT(rise.horizontal_force, p.impulse_force_n);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(m.update(rise), kEventNone) << "tick " << i;
  // The policy's lead ends (the pull fell) while the far end still swings back and the score is raised: the lead's.
  MonitorInput back = rise;
  back.partner_leading = false;
  for (int i = 0; i < 300; ++i) ASSERT_EQ(m.update(back), kEventNone) << "tick " << i;
  MonitorInput quiet;
  for (int i = 0; i < p.hysteresis.off_ticks + 5; ++i) ASSERT_EQ(m.update(quiet), kEventNone);
  // Quiet: the latch is gone, the same swing without the lead is a push within the hysteresis.
  MonitorInput push = lead;
  push.partner_leading = false;
  EXPECT_EQ(runUntil(m, push, 100, kEventPushing), p.hysteresis.on_ticks);
  for (int i = 0; i < p.hysteresis.off_ticks + 5; ++i) m.update(quiet);
  ASSERT_EQ(m.event(), kEventNone);
  // A stumble during a lead: its swing accelerates at impulse_swing_accel, or its force reaches impulse_force_n.
  for (const bool by_force : {false, true}) {
    PartnerMonitor s(p, kDt);
    EXPECT_EQ(runUntil(s, lead, 100, kEventPushing), 0);
    MonitorInput stumble = rise;
    if (by_force)
      stumble.horizontal_force = p.impulse_force_n;
    else
      stumble.swing_accel = 2 * p.impulse_swing_accel;
    EXPECT_GT(runUntil(s, stumble, 100, kEventImpulse), 0) << "by force " << by_force;
  }
}

TEST(PartnerMonitor, APushTheEncoderSawSwingTheObjectIsNotRenamedALeadByTheFlangeForce) {
  // A 30 N push across the box on the carry's side (session 20): the swing rule names it, the robot's own stop then
  // raises the score with the flange force pointing along the carry (the partner's hand walking on against the
  // stopping robot, cosine 0.95). The push stays a push while the score is raised; before, the rule "the push has
  // turned along the carry" cleared it 20 ms after it was named and the robot carried on through the push. A push
  // named by the score alone (no swing) still turns into the lead (APushAlongTheCarrysDirection... above).
  const ReproductionParams p = monitorParams();
  PartnerMonitor m(p, kDt);
  MonitorInput swing;
  swing.far_end_swinging = true;
  swing.swing_accel = 2.7;
  swing.horizontal_force = 5.0;
  ASSERT_EQ(runUntil(m, swing, 100, kEventPushing), p.hysteresis.on_ticks);
  MonitorInput stopping = swing;
  stopping.ratio = 1.7;
  stopping.horizontal_residual = 6.0;
  stopping.horizontal_force = 14.0;
  stopping.force_along_carry = 0.95;
  ASSERT_GE(stopping.force_along_carry, p.push_lead_cos);
  for (int i = 0; i < 500; ++i) ASSERT_EQ(m.update(stopping), kEventPushing) << "tick " << i;
}

TEST(PartnerMonitor, AScoreClassifiedAsTheLeadIsNotClassifiedAgainWhileItLasts) {
  // Without the encoder (no swing): a score raised with the force along the carry (>= push_lead_cos) is the lead;
  // the next ticks' force turning off the carry (the robot's own response) and rising fast do not reclassify it as an
  // impulse or a push until the score has cleared. Before, each tick classified the raised score afresh.
  const ReproductionParams p = monitorParams();
  PartnerMonitor m(p, kDt);
  MonitorInput before;
  before.ratio = 0.3;
  before.horizontal_force = 10.0;
  before.force_along_carry = 0.95;
  for (int i = 0; i < 10; ++i) m.update(before);
  MonitorInput along = before;
  along.ratio = 3.0;
  along.horizontal_residual = 6.0;
  for (int i = 0; i < 100; ++i) ASSERT_EQ(m.update(along), kEventNone);
  MonitorInput turned = along;
  turned.force_along_carry = 0.3;
  turned.horizontal_force = 25.0;  // +15 N in one tick
  ASSERT_LT(turned.horizontal_force, p.impulse_force_n);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(m.update(turned), kEventNone) << "tick " << i;
  MonitorInput quiet;
  for (int i = 0; i < p.hysteresis.off_ticks + 5; ++i) m.update(quiet);
  // Cleared: the same force off the carry, built up before the score went over (longer ago than the rise window,
  // impulse_rise_window_s), is a push.
  MonitorInput sideways = turned;
  sideways.ratio = 0.3;
  for (int i = 0; i < static_cast<int>(p.impulse_rise_window_s / kDt) + 10; ++i) m.update(sideways);
  sideways.ratio = 3.0;
  EXPECT_EQ(runUntil(m, sideways, 100, kEventPushing), p.hysteresis.on_ticks);
}

// The far end in the partner's overdamped hand, m x'' + D x' + K x = F(t), seen as the pivot encoder rules see it
// (ReproductionPolicy::farEnd: position low-passed with encoder_tau, velocity and its change as differences over
// encoder_window_s). F: `force` from t = 0 for `duration` s, ramped in and out over `ramp` (0: a step), after 0.2 s
// at rest (the rules' windows filled). Returns the largest swing acceleration until `span` [m/s^2].
double peakSwingAccel(double m, double k, double d, double force, double ramp, double duration, double span,
                      const ReproductionParams& p) {
  const double alpha = 1.0 - std::exp(-kDt / p.encoder_tau);
  const int w = static_cast<int>(std::round(p.encoder_window_s / kDt)), rest = 200;
  std::vector<double> xf;
  double x = 0, v = 0, f_x = 0, peak = 0;
  for (int i = 0; (i - rest) * kDt <= span; ++i) {
    const double t = (i - rest) * kDt;
    double f = 0;
    if (t >= 0 && t < duration) f = ramp > 0 ? force * std::clamp(std::min(t, duration - t) / ramp, 0.0, 1.0) : force;
    // Semi-implicit Euler at 1 kHz: stable for the stiffest case here (d / m = 132 / s, k / m = 990 / s^2).
    v += kDt * (f - d * v - k * x) / m;
    x += kDt * v;
    f_x += alpha * (x - f_x);
    xf.push_back(f_x);
    if (i >= 2 * w) {
      const size_t j = static_cast<size_t>(i), n = static_cast<size_t>(w);
      const double v_now = (xf[j] - xf[j - n]) / (w * kDt), v_before = (xf[j - n] - xf[j - 2 * n]) / (w * kDt);
      peak = std::max(peak, std::abs(v_now - v_before) / (w * kDt));
    }
  }
  return peak;
}

TEST(PartnerMonitor, SwingAccelerationThresholdSeparatesAStumbleFromAPushForPayloadsAndHandGains) {
  // The default threshold against the stumble (60 N for 0.3 s, a step) and push (30 N for 3 s, ramped in
  // and out over 0.2 s) at the far end of a uniform 0.6 m box on the pivot (the far end's effective mass m / 3) for
  // 1 to 5 kg, the partner's hand K = 300 N/m, D = 40 N s/m within the scenario's +-10 % gain variation. The
  // stumble's swing peaks within 0.1 s of its start (the rename comes that early); the push's, over its whole
  // profile, never reaches the threshold. A margin of 1.5 on either side: the model leaves out the robot's compliant
  // grasp (end to end, tests/partner: 18.5 / 15.3 m/s^2 for the stumble at 1 / 3 kg, 2.7 / 2.6 for the push; the
  // model: 18.1 / 15.5 and 2.6).
  const ReproductionParams p;
  for (double mass : {1.0, 3.0, 5.0})
    for (double g : {0.9, 1.0, 1.1}) {
      const double m = mass / 3.0, k = 300.0 * g, d = 40.0 * g;
      const double stumble = peakSwingAccel(m, k, d, 60.0, 0.0, 0.3, 0.1, p);
      const double push = peakSwingAccel(m, k, d, 30.0, 0.2, 3.0, 3.5, p);
      EXPECT_GE(stumble, 1.5 * p.impulse_swing_accel) << mass << " kg, gains x" << g;
      EXPECT_LE(push, p.impulse_swing_accel / 1.5) << mass << " kg, gains x" << g;
    }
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

TEST(PartnerMonitor, AReleaseThatCapacityPreemptedResumesWhileTheObjectHangs) {
  // Encoder: the far end falls (a release), then the swing's peak takes the joints to their limit (capacity first).
  // When the torque falls back the release goes on while the object still hangs, as the score stays low in the lift
  // (not scored there): before, the event went to none for a tick, in which a lift at its target height ended.
  ReproductionParams p = monitorParams();
  PartnerMonitor m(p, kDt);
  MonitorInput fall;
  fall.far_end_falling = true;
  fall.far_end_level = false;
  EXPECT_EQ(runUntil(m, fall, 100, kEventReleased), 20);
  MonitorInput peak = fall;
  peak.far_end_falling = false;  // the swing's bottom: no longer falling
  peak.torque_ratio = 0.99;
  EXPECT_EQ(runUntil(m, peak, 100, kEventCapacity), 20);
  MonitorInput hang = peak;
  hang.torque_ratio = 0.3;
  for (int i = 0; i < 1000; ++i) EXPECT_NE(m.update(hang), kEventNone) << "tick " << i;
  EXPECT_EQ(m.event(), kEventReleased);
  // The partner has the far end back up (the score clear): the release ends on that tick; a later capacity peak alone
  // (no release latched) clears to none.
  MonitorInput level;
  EXPECT_EQ(runUntil(m, level, 10, kEventNone), 1);
  MonitorInput cap;
  cap.torque_ratio = 0.99;
  EXPECT_EQ(runUntil(m, cap, 100, kEventCapacity), 20);
  EXPECT_EQ(runUntil(m, level, 1000, kEventNone), 200);
}

}  // namespace
}  // namespace cocarry

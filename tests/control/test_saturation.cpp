// The momentary-or-sustained rule of torque saturation (control/saturation.hpp), on made-up inputs tick by tick:
// deterministic, no kinematics.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "cocarry/control/saturation.hpp"
#include "cocarry/util/parse.hpp"

using namespace cocarry;

namespace {
constexpr double kDt = 0.001;
std::array<bool, kNumArmJoints> only(int joint) {
  std::array<bool, kNumArmJoints> a{};
  if (joint >= 0) a[joint] = true;
  return a;
}
int ticks(double s) {
  return static_cast<int>(std::lround(s / kDt));
}
// One tick: the saturated joints' motors push positive and lag their command by `lag` (a steady yield by default:
// twice the yield speed; the rule's timing is what these tests are about).
SaturationVerdict tick(SaturationJudge& j, const std::array<bool, kNumArmJoints>& sat, const Vector7d& ratio,
                       double lag = 2 * SaturationParams{}.yield_speed, double tau = 1.0) {
  SaturationInput in;
  in.saturated = sat;
  in.static_ratio = ratio;
  for (int i = 0; i < kNumArmJoints; ++i) {
    in.tau[i] = sat[i] ? tau : 0.0;
    in.lag[i] = sat[i] ? lag : 0.0;
  }
  return j.update(in);
}
}  // namespace

TEST(SaturationJudge, AStaticLoadBeyondTheLimitIsSustainedOnTheFirstTick) {
  const SaturationParams p;
  SaturationJudge j(p, kDt);
  Vector7d ratio = Vector7d::Constant(0.5);
  ratio[1] = p.static_ratio;  // at the threshold counts
  const SaturationVerdict v = tick(j, only(1), ratio);
  EXPECT_EQ(v.kind, SaturationKind::Sustained);
  EXPECT_EQ(v.joint, 1);
  EXPECT_DOUBLE_EQ(v.static_ratio, p.static_ratio);
  EXPECT_NEAR(v.saturated_s, kDt, 1e-12);
}

TEST(SaturationJudge, AYieldWithinTheStaticLimitIsMomentaryUntilItLastsSustainS) {
  const SaturationParams p;
  SaturationJudge j(p, kDt);
  const Vector7d ratio = Vector7d::Constant(p.static_ratio - 0.01);
  const int n = ticks(p.sustain_s);
  for (int k = 1; k < n; ++k) {
    const SaturationVerdict v = tick(j, only(5), ratio);
    ASSERT_EQ(v.kind, SaturationKind::Momentary) << "tick " << k;
    ASSERT_EQ(v.joint, 5);
    ASSERT_NEAR(v.saturated_s, k * kDt, 1e-9);
  }
  EXPECT_EQ(tick(j, only(5), ratio).kind, SaturationKind::Sustained);  // tick n: sustain_s reached
}

TEST(SaturationJudge, GapsShorterThanClearSJoinTheEpisodeLongerOnesEndIt) {
  const SaturationParams p;
  SaturationJudge j(p, kDt);
  const Vector7d ratio = Vector7d::Zero();
  const std::array<bool, kNumArmJoints> none{};
  // Chatter at the limit: saturated 9 ticks of 10; the gaps (1 tick) join, so the episode grows by 9 ms per 10 ms.
  int k = 0;
  SaturationVerdict v;
  for (; k < 10000; ++k) {
    const bool sat = k % 10 != 9;
    v = tick(j, sat ? only(3) : none, ratio);
    if (!sat) {
      ASSERT_EQ(v.kind, SaturationKind::Momentary) << "a short gap is still in the episode, tick " << k;
    }
    if (v.kind == SaturationKind::Sustained) break;
  }
  EXPECT_EQ(v.kind, SaturationKind::Sustained);
  EXPECT_NEAR((k + 1) * 0.9 * kDt, p.sustain_s, 10 * kDt);
  // A gap of clear_s ends it: the next saturation starts again from zero.
  for (int g = 1; g < ticks(p.clear_s); ++g) ASSERT_EQ(tick(j, none, ratio).kind, SaturationKind::Momentary);
  EXPECT_EQ(tick(j, none, ratio).kind, SaturationKind::None);
  v = tick(j, only(3), ratio);
  EXPECT_EQ(v.kind, SaturationKind::Momentary);
  EXPECT_NEAR(v.saturated_s, kDt, 1e-12);
}

TEST(SaturationJudge, RepeatedSwingPeaksStayMomentary) {
  // A released box swinging on the pivot: a 0.1 s peak at each bottom, every 0.6 s, for 10 s. Each peak is shorter
  // than sustain_s and the gaps are longer than clear_s: never sustained.
  const SaturationParams p;
  SaturationJudge j(p, kDt);
  const Vector7d ratio = Vector7d::Constant(0.4);
  const std::array<bool, kNumArmJoints> none{};
  for (int k = 0; k < ticks(10.0); ++k) {
    const bool peak = k % ticks(0.6) < ticks(0.1);
    const SaturationVerdict v = tick(j, peak ? only(5) : none, ratio);
    ASSERT_NE(v.kind, SaturationKind::Sustained) << "tick " << k;
    if (peak) {
      ASSERT_EQ(v.kind, SaturationKind::Momentary);
    }
  }
}

// The released box as a pendulum on the pivot grasp: a uniform box of length L hanging from one end swings with
// period T = 2 pi sqrt(2 L / (3 g)); the default scenario's 0.6 m box: 1.27 s. The wrist carries its lateral pull,
// which reverses every T/2 (0.63 s, longer than sustain_s): in each half the pull exceeds the motor's limit for the
// peak (at most 0.29 s measured: the joint is dragged, its lag behind the command grows at the excess torque over
// its inertia) and is then under it while the motor, still at its limit, wins the joint back (the lag shrinks at
// tens of rad/s^2 on a wrist). Saturated throughout, yet a swing.
namespace {
constexpr double kBoxLength = 0.6;  // [m], config/scenario_default.yaml object.length
constexpr double kG = 9.81;
const double kSwingPeriod = 2 * M_PI * std::sqrt(2 * kBoxLength / (3 * kG));
constexpr double kPeakS = 0.29;     // the longest dynamic peak measured (saturation.hpp)
constexpr double kDragAccel = 3.0;  // the lag's growth while dragged [rad/s^2] (0.9 rad/s at the peak's end)
// The motor's recovery [rad/s^2], assumed: e.g. 30 % of the wrist's 16 N m on 0.24 kg m^2 (the rule needs only that
// it exceeds recover_accel, asserted below).
constexpr double kRecoverAccel = 20;
// The lag of a saturated joint at time t of a swing, in the motor's direction (>= 0), and the motor's sign.
double swingLag(double t) {
  const double tau = std::fmod(t, kSwingPeriod / 2);
  if (tau < kPeakS) return kDragAccel * tau;
  return std::max(0.0, kDragAccel * kPeakS - kRecoverAccel * (tau - kPeakS));
}
double swingSign(double t, bool alternating) {
  return alternating && std::fmod(t, kSwingPeriod) >= kSwingPeriod / 2 ? -1.0 : 1.0;
}
}  // namespace

TEST(SaturationJudge, ASwingSaturatedThroughoutIsMomentary) {
  const SaturationParams p;
  ASSERT_GT(kSwingPeriod / 2, p.sustain_s) << "the test is about a swing whose half period exceeds sustain_s";
  ASSERT_GT(kRecoverAccel, p.recover_accel);
  for (const bool alternating : {true, false}) {  // the lateral pull (reverses) or the tension (one sign)
    SaturationJudge j(p, kDt);
    const Vector7d ratio = Vector7d::Constant(0.54);  // the main job's 1 kg release, joint 6
    SaturationVerdict v;
    double longest_yield = 0;
    for (int k = 0; k < ticks(3.0); ++k) {
      const double t = k * kDt, sign = swingSign(t, alternating);
      v = tick(j, only(5), ratio, sign * swingLag(t), sign);
      ASSERT_EQ(v.kind, SaturationKind::Momentary) << "alternating " << alternating << ", t " << t;
      longest_yield = std::max(longest_yield, v.yielding_s);
    }
    EXPECT_GT(v.saturated_s, 2 * p.sustain_s) << "saturated without a break";
    // The yield is the peak's drag, from the lag reaching the yield speed to the peak's end, plus the time the
    // recovery takes to show over the clear_s window: after d of it the lag has changed by
    // a (clear_s - d) - r d, under -recover_accel clear_s once d > (a + recover_accel) clear_s / (a + r).
    const double late = (kDragAccel + p.recover_accel) * p.clear_s / (kDragAccel + kRecoverAccel);
    EXPECT_NEAR(longest_yield, kPeakS - p.yield_speed / kDragAccel + late, 2 * kDt);
  }
}

TEST(SaturationJudge, AJointHeldAtItsHardStopIsMomentary) {
  // The main job's 1 kg release (docs/partner.md): the swing pressed the wrist into its hard stop; there it stood
  // (qd = 0) for 0.6 s at its torque limit, the command moving it away at up to 0.083 rad/s, the motor's torque
  // flipping sign (the motor and the stop share the load). It does not yield.
  const SaturationParams p;
  SaturationJudge j(p, kDt);
  const Vector7d ratio = Vector7d::Constant(0.54);
  for (int k = 0; k < ticks(2.0); ++k) {
    const double t = k * kDt;
    const double cmd = 0.083 * std::sin(M_PI * std::min(t, 0.24) / 0.24);  // away from the stop, then 0
    const double sign = (k / 37) % 3 == 2 ? -1.0 : 1.0;
    const SaturationVerdict v = tick(j, only(5), ratio, cmd, sign);
    ASSERT_EQ(v.kind, SaturationKind::Momentary) << "t " << t;
    ASSERT_EQ(v.yielding_s, 0.0);
  }
}

TEST(SaturationJudge, ASteadyYieldIsSustainedWithinABoundedTime) {
  // A load the static estimate misses (a partner pressing down; estimate 0.5 of the limit): beyond the motor's
  // limit, the joint accelerates away from its command at the excess torque over its inertia, and the command
  // (rate-limited) pushes back: the lag grows at a. Sustained once it has yielded sustain_s, i.e. at
  // yield_speed / a + sustain_s, for any a (the slowest here: 0.5 rad/s^2, e.g. 1 % of joint 2's 40 N m in excess
  // on 0.8 kg m^2, an assumed loaded inertia); the command's giving way at up to recover_accel does not stop the count.
  const SaturationParams p;
  for (const auto& [a, cmd_accel] :
       {std::pair{0.5, 0.0}, {2.0, 0.0}, {20.0, 0.0}, {2.0, -1.0}, {20.0, -0.9 * p.recover_accel}}) {
    {
      SaturationJudge j(p, kDt);
      const Vector7d ratio = Vector7d::Constant(0.5);
      const double bound = p.yield_speed / (a + cmd_accel) + p.sustain_s;
      int k = 0;
      SaturationVerdict v;
      for (; k < ticks(bound + 1.0); ++k) {
        // The joint's speed away from the command grows at a; the command changes at cmd_accel (towards the
        // joint: giving way); the lag is their difference.
        const double t = (k + 1) * kDt;
        const double lag = a * t + cmd_accel * t;
        v = tick(j, only(1), ratio, lag);
        if (v.kind == SaturationKind::Sustained) break;
      }
      ASSERT_EQ(v.kind, SaturationKind::Sustained) << "a " << a << " cmd_accel " << cmd_accel;
      EXPECT_NEAR((k + 1) * kDt, bound, 2 * kDt) << "a " << a << " cmd_accel " << cmd_accel;
      EXPECT_NEAR(v.yielding_s, p.sustain_s, kDt);
    }
  }
}

TEST(SaturationJudge, AFlipOfTheTorquesSignRestartsTheYield) {
  const SaturationParams p;
  SaturationJudge j(p, kDt);
  const Vector7d ratio = Vector7d::Constant(0.3);
  const double lag = 2 * p.yield_speed;
  for (int k = 0; k < ticks(p.sustain_s) - 1; ++k)
    ASSERT_EQ(tick(j, only(2), ratio, lag, 1.0).kind, SaturationKind::Momentary);
  SaturationVerdict v = tick(j, only(2), ratio, -lag, -1.0);  // yielding the other way now
  EXPECT_EQ(v.kind, SaturationKind::Momentary);
  EXPECT_NEAR(v.yielding_s, kDt, 1e-12);
  EXPECT_NEAR(v.saturated_s, p.sustain_s, 1e-9) << "the saturation episode goes on";
}

TEST(SaturationJudge, ASaturatedJointThatFollowsItsCommandNeverSustains) {
  // Saturated for 10 s, lagging its command by less than the yield speed (the motor holds its joint where it is
  // told; the structure or a stop carries the rest): momentary however long.
  const SaturationParams p;
  SaturationJudge j(p, kDt);
  for (int k = 0; k < ticks(10.0); ++k)
    ASSERT_EQ(tick(j, only(4), Vector7d::Constant(0.9), 0.9 * p.yield_speed).kind, SaturationKind::Momentary);
}

TEST(SaturationJudge, ASustainedJointIsReportedBeforeAMomentaryOne) {
  const SaturationParams p;
  SaturationJudge j(p, kDt);
  Vector7d ratio = Vector7d::Constant(0.2);
  std::array<bool, kNumArmJoints> sat{};
  sat[0] = true;  // a long momentary one first
  for (int k = 0; k < 100; ++k) tick(j, sat, ratio);
  sat[4] = true;
  ratio[4] = 1.2;  // and a static overload on another joint
  SaturationVerdict v = tick(j, sat, ratio);
  EXPECT_EQ(v.kind, SaturationKind::Sustained);
  EXPECT_EQ(v.joint, 4);
  // Of momentary ones, the longest-lasting is named.
  SaturationJudge j2(p, kDt);
  std::array<bool, kNumArmJoints> two{};
  two[2] = true;
  tick(j2, two, Vector7d::Zero());
  two[1] = true;
  v = tick(j2, two, Vector7d::Zero());
  EXPECT_EQ(v.kind, SaturationKind::Momentary);
  EXPECT_EQ(v.joint, 2);
  j2.reset();
  EXPECT_EQ(tick(j2, {}, Vector7d::Zero()).kind, SaturationKind::None);
}

TEST(SaturationJudge, ParamsAreValidated) {
  for (const auto set :
       {+[](SaturationParams& p) { p.static_ratio = 0; }, +[](SaturationParams& p) { p.sustain_s = -1; },
        +[](SaturationParams& p) { p.clear_s = std::nan(""); }, +[](SaturationParams& p) { p.yield_speed = 0; },
        +[](SaturationParams& p) { p.recover_accel = -1; }}) {
    SaturationParams p;
    set(p);
    EXPECT_THROW(p.validate(), InputError);
    EXPECT_THROW(SaturationJudge(p, kDt), InputError);
  }
  EXPECT_THROW(SaturationJudge(SaturationParams{}, 0.0), InputError);
}

TEST(PayloadFilter, SeedsOnTheFirstSampleThenLowPasses) {
  const double tau = 0.5;
  PayloadFilter f(tau, kDt);
  EXPECT_FALSE(f.seeded());
  EXPECT_DOUBLE_EQ(f.update(3.0), 3.0);  // a load present from the start counts at once
  EXPECT_TRUE(f.seeded());
  // A 0.1 s pull of 4 times the weight (a swing's bottom) moves the estimate by 1 - exp(-0.1 / 0.5) of the step.
  for (int k = 0; k < ticks(0.1); ++k) f.update(12.0);
  EXPECT_NEAR(f.value(), 3.0 + 9.0 * (1 - std::exp(-0.1 / tau)), 0.01);
  EXPECT_LT(f.value(), 5.0);
  // A load that stays is followed: within 2 % after 4 tau.
  for (int k = 0; k < ticks(4 * tau); ++k) f.update(6.0);
  EXPECT_NEAR(f.value(), 6.0, 0.02 * 6.0 + 0.05);
  EXPECT_DOUBLE_EQ(f.update(std::nan("")), f.value());  // a non-finite sample changes nothing
  f.reset();
  EXPECT_FALSE(f.seeded());
}

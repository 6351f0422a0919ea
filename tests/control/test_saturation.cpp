// The momentary-or-sustained rule of torque saturation (control/saturation.hpp), on made-up inputs tick by tick:
// deterministic, no kinematics.
#include <gtest/gtest.h>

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
}  // namespace

TEST(SaturationJudge, AStaticLoadBeyondTheLimitIsSustainedOnTheFirstTick) {
  const SaturationParams p;
  SaturationJudge j(p, kDt);
  Vector7d ratio = Vector7d::Constant(0.5);
  ratio[1] = p.static_ratio;  // at the threshold counts
  const SaturationVerdict v = j.update(only(1), ratio);
  EXPECT_EQ(v.kind, SaturationKind::Sustained);
  EXPECT_EQ(v.joint, 1);
  EXPECT_DOUBLE_EQ(v.static_ratio, p.static_ratio);
  EXPECT_NEAR(v.saturated_s, kDt, 1e-12);
}

TEST(SaturationJudge, APeakWithinTheStaticLimitIsMomentaryUntilItLastsSustainS) {
  const SaturationParams p;
  SaturationJudge j(p, kDt);
  const Vector7d ratio = Vector7d::Constant(p.static_ratio - 0.01);
  const int n = ticks(p.sustain_s);
  for (int k = 1; k < n; ++k) {
    const SaturationVerdict v = j.update(only(5), ratio);
    ASSERT_EQ(v.kind, SaturationKind::Momentary) << "tick " << k;
    ASSERT_EQ(v.joint, 5);
    ASSERT_NEAR(v.saturated_s, k * kDt, 1e-9);
  }
  EXPECT_EQ(j.update(only(5), ratio).kind, SaturationKind::Sustained);  // tick n: sustain_s reached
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
    v = j.update(sat ? only(3) : none, ratio);
    if (!sat) {
      ASSERT_EQ(v.kind, SaturationKind::Momentary) << "a short gap is still in the episode, tick " << k;
    }
    if (v.kind == SaturationKind::Sustained) break;
  }
  EXPECT_EQ(v.kind, SaturationKind::Sustained);
  EXPECT_NEAR((k + 1) * 0.9 * kDt, p.sustain_s, 10 * kDt);
  // A gap of clear_s ends it: the next saturation starts again from zero.
  for (int g = 1; g < ticks(p.clear_s); ++g) ASSERT_EQ(j.update(none, ratio).kind, SaturationKind::Momentary);
  EXPECT_EQ(j.update(none, ratio).kind, SaturationKind::None);
  v = j.update(only(3), ratio);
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
    const SaturationVerdict v = j.update(peak ? only(5) : none, ratio);
    ASSERT_NE(v.kind, SaturationKind::Sustained) << "tick " << k;
    if (peak) {
      ASSERT_EQ(v.kind, SaturationKind::Momentary);
    }
  }
}

TEST(SaturationJudge, ASustainedJointIsReportedBeforeAMomentaryOne) {
  const SaturationParams p;
  SaturationJudge j(p, kDt);
  Vector7d ratio = Vector7d::Constant(0.2);
  std::array<bool, kNumArmJoints> sat{};
  sat[0] = true;  // a long momentary one first
  for (int k = 0; k < 100; ++k) j.update(sat, ratio);
  sat[4] = true;
  ratio[4] = 1.2;  // and a static overload on another joint
  SaturationVerdict v = j.update(sat, ratio);
  EXPECT_EQ(v.kind, SaturationKind::Sustained);
  EXPECT_EQ(v.joint, 4);
  // Of momentary ones, the longest-lasting is named.
  SaturationJudge j2(p, kDt);
  std::array<bool, kNumArmJoints> two{};
  two[2] = true;
  j2.update(two, Vector7d::Zero());
  two[1] = true;
  v = j2.update(two, Vector7d::Zero());
  EXPECT_EQ(v.kind, SaturationKind::Momentary);
  EXPECT_EQ(v.joint, 2);
  j2.reset();
  EXPECT_EQ(j2.update({}, Vector7d::Zero()).kind, SaturationKind::None);
}

TEST(SaturationJudge, ParamsAreValidated) {
  for (const auto set :
       {+[](SaturationParams& p) { p.static_ratio = 0; }, +[](SaturationParams& p) { p.sustain_s = -1; },
        +[](SaturationParams& p) { p.clear_s = std::nan(""); }}) {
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

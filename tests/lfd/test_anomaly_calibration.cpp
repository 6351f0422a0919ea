// Leave-one-out calibration of the anomaly thresholds on synthetic demonstrations (lfd/anomaly_calibration.hpp).
#include <gtest/gtest.h>

#include "cocarry/lfd/anomaly_calibration.hpp"
#include "synthetic.hpp"

using namespace cocarry;
using namespace cocarry::lfd;

namespace {
Segments truth(const test::SynthDemo& d) {
  Segments g;
  for (int i = 0; i < 2; ++i) {
    g.lift[i] = d.lift[i];
    g.carry[i] = d.carry[i];
    g.lower[i] = d.lower[i];
  }
  return g;
}
}  // namespace

TEST(AnomalyCalibration, HeldOutDemonstrationsStayUnderAndAReleaseGoesOverTheThreshold) {
  constexpr double kPayload = 3.0;
  std::vector<Demonstration> demos;
  std::vector<Segments> segs;
  for (int i = 0; i < 4; ++i) {
    test::SynthOptions o;
    o.seed = 200 + static_cast<std::uint64_t>(i);
    o.payload_kg = kPayload;
    const test::SynthDemo d = test::makeDemo(o);
    demos.push_back(d.demo);
    segs.push_back(truth(d));
  }
  TrainOptions to;
  to.k_lift = to.k_lower = 5;
  to.k_carry = 6;
  to.base.restarts = 1;
  TrainResult r = trainStages(demos, segs, to);
  AnomalyCalibrationOptions co;
  const AnomalyCalibration cal = calibrateAnomaly(demos, segs, to, co, r);
  ASSERT_TRUE(cal.leave_one_out);
  ASSERT_EQ(cal.stages.size(), 3u);
  for (const auto& sc : cal.stages) {
    EXPECT_EQ(sc.folds, 4);
    EXPECT_GT(sc.samples, 0);
    // The threshold is the margin over the largest held-out score, or the floor.
    EXPECT_DOUBLE_EQ(sc.threshold, std::max(co.threshold_floor, co.margin * sc.max_residual));
    EXPECT_DOUBLE_EQ(sc.nll_threshold, sc.max_nll + co.nll_margin);
  }
  EXPECT_GT(r.lift.anomaly_threshold, 0);
  EXPECT_GT(r.carry.anomaly_threshold, 0);
  EXPECT_GT(r.lower.anomaly_threshold, 0);
  EXPECT_GT(r.carry.force_spread.head<2>().norm(), 0);

  // A fifth demonstration, never seen: every sample under its stage's thresholds (the leave-one-out claim).
  test::SynthOptions o;
  o.seed = 299;
  o.payload_kg = kPayload;
  const test::SynthDemo fresh = test::makeDemo(o);
  learning::TaskAnomalyScorer scorer(r.lift, r.carry, r.lower, co.scorer);
  for (int stage = kStageLift; stage <= kStageLower; ++stage) {
    const learning::GmmModel& m = stage == kStageLift ? r.lift : stage == kStageCarry ? r.carry : r.lower;
    for (const auto& s : stageSamples(fresh.demo, truth(fresh), stage, m, to.sample_rate_hz)) {
      const learning::AnomalyValue& v = scorer.score(s);
      ASSERT_LT(v.residual, m.anomaly_threshold) << stageName(stage);
      ASSERT_LT(v.nll, m.anomaly_nll_threshold) << stageName(stage);
    }
  }
  // The partner lets go mid-carry: the robot must supply their share too, m g / 2 = 14.7 N more than learned,
  // several times the demonstrations' support spread: over the threshold, and signed as a release.
  auto carry = stageSamples(fresh.demo, truth(fresh), kStageCarry, r.carry, to.sample_rate_hz);
  learning::TaskSample s = carry[carry.size() / 2];
  s.support += kPayload * 9.81 / 2;
  const learning::AnomalyValue& v = scorer.score(s);
  EXPECT_GT(v.residual, r.carry.anomaly_threshold);
  EXPECT_GT(scorer.supportResidual(), scorer.horizontalResidual());
  // A 60 N sideways impulse: over the threshold, horizontal.
  s = carry[carry.size() / 2];
  s.horizontal += Eigen::Vector2d(0, 60);
  scorer.score(s);
  EXPECT_GT(scorer.score(s).residual, r.carry.anomaly_threshold);
  EXPECT_GT(scorer.horizontalResidual(), std::abs(scorer.supportResidual()));
}

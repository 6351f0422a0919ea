// The TP carry trained from segmented demonstrations to several goals (lfd/tp_training.hpp): its frames, its shape,
// its refusals, and a kinematic rollout to a goal between the demonstrated ones.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "cocarry/learning/tp_carry_gmr.hpp"
#include "cocarry/lfd/tp_training.hpp"
#include "cocarry/util/error.hpp"
#include "synthetic.hpp"

namespace cocarry::lfd {
namespace {

struct Set {
  std::vector<Demonstration> demos;
  std::vector<Segments> segs;
};

Set demosToCorners() {
  Set s;
  std::uint64_t seed = 1;
  for (const Eigen::Vector2d& g : {Eigen::Vector2d(0.7, -1.15), Eigen::Vector2d(1.1, -1.15),
                                   Eigen::Vector2d(0.7, -1.55), Eigen::Vector2d(1.1, -1.55)}) {
    test::SynthOptions o;
    o.seed = seed++;
    o.rate_hz = 200.0;
    o.carry_dx = g.x();
    o.carry_dy = g.y();
    const test::SynthDemo d = test::makeDemo(o);
    Segments seg;
    for (int i = 0; i < 2; ++i) {
      seg.lift[i] = d.lift[i];
      seg.carry[i] = d.carry[i];
      seg.lower[i] = d.lower[i];
    }
    s.demos.push_back(d.demo);
    s.segs.push_back(seg);
  }
  return s;
}

TEST(TpTraining, FramesAreTheCarrysStartAndGoalWithTheApproachHeading) {
  Eigen::MatrixXd d(3, 4);
  d << 0.6, 0.0, 0, 0, 0.8, -0.3, 0.1, -0.1, 1.5, -1.35, 0, 0;
  const std::vector<learning::TpFrame> f = carryFrames(d);
  ASSERT_EQ(f.size(), 2u);
  EXPECT_LT((f[0].b.head<2>() - Eigen::Vector2d(0.6, 0.0)).norm(), 1e-15);
  EXPECT_LT((f[0].A - Eigen::MatrixXd::Identity(4, 4)).norm(), 1e-15);
  EXPECT_LT((f[1].b.head<2>() - Eigen::Vector2d(1.5, -1.35)).norm(), 1e-15);
  const double h = std::atan2(-1.35, 0.9);  // start -> goal
  EXPECT_NEAR(f[1].A(0, 0), std::cos(h), 1e-15);
  EXPECT_NEAR(f[1].A(1, 0), std::sin(h), 1e-15);
  Eigen::MatrixXd still(2, 4);
  still << 0.6, 0, 0, 0, 0.6, 0, 0, 0;
  EXPECT_THROW(carryFrames(still), InputError);
}

TEST(TpTraining, TrainsACarryModelThatReachesAGoalBetweenTheDemonstrations) {
  const Set s = demosToCorners();
  TpCarryOptions o;
  o.version = 42;
  const learning::TpGmmModel m = trainTpCarry(s.demos, s.segs, o);
  EXPECT_EQ(m.numComponents(), 6);
  EXPECT_EQ(m.numFrames(), 2);
  EXPECT_EQ(m.stage, learning::kStageCarry);
  EXPECT_EQ(m.version, 42);
  EXPECT_EQ(m.num_demonstrations, 4);
  EXPECT_EQ(m.inputs, (std::vector<int>{0, 1}));
  EXPECT_EQ(m.outputs, (std::vector<int>{2, 3}));
  // Rollout (Euler, 20 ms) of the GMR velocity under the frames of an undemonstrated goal, from 1 cm along the way
  // (the partner's first pull): placed within the 5 cm (measured 2-3 cm: the position-driven GMR passes
  // 1.3 cm from the goal still moving at 9 mm/s and comes to rest just past it).
  const Eigen::Vector2d start = test::SynthOptions().start.head<2>();
  const Eigen::Vector2d goal = start + Eigen::Vector2d(1.0, -1.25);
  learning::WeightOptions wo;
  wo.input_noise_std = 0.02;  // the reproduction's carry_input_noise
  learning::TpCarryGmr gmr(m, wo);
  const Eigen::Vector2d d = goal - start;
  gmr.setFrames(start, 0.0, goal, std::atan2(d.y(), d.x()));
  Eigen::Vector2d x = start + 0.01 * d.normalized(), v;
  // The reproduction's end rule (control/reproduction.cpp): within tolerance_xy (2 cm) of the goal or past it along
  // start -> goal, at rest (settle_speed 5 mm/s).
  for (int i = 0; i < 3000; ++i) {
    gmr.queryMean(x, v);
    x += 0.02 * v;
    const double progress = (x - start).dot(d) / d.squaredNorm();
    if (((x - goal).norm() <= 0.02 || progress >= 1.0) && v.norm() <= 0.005) break;
  }
  std::printf("TP carry rollout to the undemonstrated goal: placed %.4f m away\n", (x - goal).norm());
  EXPECT_LT((x - goal).norm(), 0.05) << "ended at " << x.transpose();
  // Refusals: one demonstration, mismatched segments, K beyond the message.
  EXPECT_THROW(trainTpCarry({s.demos[0]}, {s.segs[0]}, o), InputError);
  EXPECT_THROW(trainTpCarry(s.demos, {s.segs[0]}, o), InputError);
  o.k = 17;
  EXPECT_THROW(trainTpCarry(s.demos, s.segs, o), InputError);
}

}  // namespace
}  // namespace cocarry::lfd

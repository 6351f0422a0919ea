// GoalTracker: the silence rules, the refusals, and a TP-GMM carry re-targeted by a 30 cm goal jump mid-carry.
#include <gtest/gtest.h>

#include <cmath>

#include "control/goal_tracker.hpp"
#include "control/reproduction.hpp"
#include "learning/gmr.hpp"
#include "learning/tpgmm.hpp"

using namespace cocarry;

namespace {

GoalObservation at(double x, double y, double z = 0.0) {
  GoalObservation g;
  g.position = Eigen::Vector3d(x, y, z);
  g.valid = true;
  return g;
}

TEST(GoalTracker, SilenceKeepsTheLastGoalFlaggedThenLoses) {
  GoalTracker t{GoalTrackerOptions{}};
  EXPECT_EQ(t.update(0), GoalFreshness::kNone);
  t.observe(at(0.9, -1.35), 0);
  EXPECT_EQ(t.update(999'000), GoalFreshness::kFresh);
  EXPECT_EQ(t.update(1'000'000), GoalFreshness::kStale);  // 1 s of silence
  GoalObservation invalid = at(5, 5);
  invalid.valid = false;
  t.observe(invalid, 2'000'000);  // the detector is alive but sees nothing: still silent
  EXPECT_EQ(t.update(4'999'000), GoalFreshness::kStale);
  EXPECT_EQ(t.update(5'000'000), GoalFreshness::kLost);  // 5 s
  EXPECT_DOUBLE_EQ(t.observed().x(), 0.9);               // the last goal is kept
  t.observe(at(0.9, -1.35), 5'100'000);
  EXPECT_EQ(t.update(5'100'000), GoalFreshness::kFresh);
}

TEST(GoalTracker, RefusesUnreachableGoalsWithTheReason) {
  GoalTrackerOptions o;
  o.max_base_travel_m = 2.0;
  o.obstacles.push_back({Eigen::Vector2d(0.5, -0.7), 0.2});
  const Eigen::Vector3d start(0, 0, 0.8);
  EXPECT_EQ(goalRefusal(start, {0.9, -1.35, 0.8}, 3.0, o), "");  // 1.62 m, no obstacle near (0.9, -1.35)
  EXPECT_NE(goalRefusal(start, {1.5, -1.5, 0.8}, 3.0, o).find("base's travel"), std::string::npos);  // 2.12 m
  EXPECT_NE(goalRefusal(start, {0.9, -1.35, 0.95}, 3.0, o).find("placing height"), std::string::npos);
  EXPECT_NE(goalRefusal(start, {0.9, -1.35, 0.8}, 9.0, o).find("payload"), std::string::npos);
  // (0.5, -0.7) is 0.035 m from the segment (0, 0)-(0.8, -1.2): the carry would cross the 0.2 m obstacle.
  EXPECT_NE(goalRefusal(start, {0.8, -1.2, 0.8}, 3.0, o).find("behind obstacle 0"), std::string::npos);
  EXPECT_NE(goalRefusal(start, {0.55, -0.75, 0.8}, 3.0, o).find("inside obstacle 0"), std::string::npos);
}

// Synthetic straight minimum-jerk carries from (0, 0) (as tests/learning/test_tpgmm.cpp).
learning::TpDemo demoTo(const Eigen::Vector2d& goal, double t_total = 4.0, double rate_hz = 50.0) {
  const auto n = static_cast<Eigen::Index>(t_total * rate_hz) + 1;
  learning::TpDemo s;
  s.data.resize(n, 4);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double tau = static_cast<double>(i) / static_cast<double>(n - 1);
    const double phi = 10 * std::pow(tau, 3) - 15 * std::pow(tau, 4) + 6 * std::pow(tau, 5);
    const double dphi = (30 * tau * tau - 60 * std::pow(tau, 3) + 30 * std::pow(tau, 4)) / t_total;
    s.data.row(i) << (phi * goal).transpose(), (dphi * goal).transpose();
  }
  s.frames = {learning::planarPoseFrame({0, 0}, 0.0), learning::planarPoseFrame(goal, std::atan2(goal.y(), goal.x()))};
  return s;
}

struct CarryResult {
  Eigen::Vector2d end;
  double max_accel = 0.0;  // largest |dv| / dt of the command [m/s^2]
};

// A carry at 100 Hz: every tick the tracker's filtered goal sets the goal frame (heading: the approach direction
// from the start), the product is rebuilt and GMR gives the velocity. The goal jumps at jump_s (if >= 0).
CarryResult carry(const learning::TpGmmModel& tp, const Eigen::Vector2d& goal0, const Eigen::Vector2d& goal1,
                  double jump_s) {
  GoalTracker tracker{GoalTrackerOptions{}};
  const double dt = 0.01;
  Eigen::Vector2d x = 0.05 * goal0;  // the partner's first pull (position-input GMR does not start from rest)
  Eigen::VectorXd v(2), v_prev = Eigen::VectorXd::Zero(2);
  CarryResult r;
  for (int k = 0; k < 800; ++k) {
    const auto now = static_cast<int64_t>(k) * 10'000;
    const Eigen::Vector2d seen = (jump_s >= 0 && k * dt >= jump_s) ? goal1 : goal0;
    if (k % 7 == 0) tracker.observe(at(seen.x(), seen.y()), now);  // ~15 Hz
    tracker.update(now);
    const Eigen::Vector2d g = tracker.goal().head<2>();
    const learning::GmmModel prod = learning::tpGmmProduct(
        tp, {learning::planarPoseFrame({0, 0}, 0.0), learning::planarPoseFrame(g, std::atan2(g.y(), g.x()))});
    learning::Gmr gmr(prod, {0, 1}, {2, 3});
    gmr.queryMean(x, v);
    if (k > 0) r.max_accel = std::max(r.max_accel, (v - v_prev).norm() / dt);
    v_prev = v;
    x += dt * v;
  }
  r.end = x;
  return r;
}

TEST(GoalTracker, TpGmmCarryRetargetsSmoothlyAfterA30cmJump) {
  std::vector<learning::TpDemo> demos;
  for (const Eigen::Vector2d& g :
       {Eigen::Vector2d(0.9, -1.35), Eigen::Vector2d(0.7, -1.15), Eigen::Vector2d(1.1, -1.15),
        Eigen::Vector2d(0.7, -1.55), Eigen::Vector2d(1.1, -1.55)})
    demos.push_back(demoTo(g));
  learning::TpGmmFitOptions o;
  o.gmm.num_components = 6;
  o.gmm.seed = 11;
  const learning::TpGmmModel tp = learning::fitTpGmm(demos, o).model;
  const Eigen::Vector2d g0(0.8, -1.25), g1(1.1, -1.25);  // 30 cm apart, both inside the demonstrated region
  const CarryResult plain = carry(tp, g1, g1, -1.0);
  const CarryResult jumped = carry(tp, g0, g1, 1.5);  // mid-carry (the demonstrations last 4 s)
  std::printf("plain: end error %.4f m, max accel %.3f m/s^2; jump: end error %.4f m, max accel %.3f m/s^2\n",
              (plain.end - g1).norm(), plain.max_accel, (jumped.end - g1).norm(), jumped.max_accel);
  EXPECT_LT((jumped.end - g1).norm(), 0.05);  // the placing target
  // No velocity step: the command's acceleration stays within that of a demonstration's minimum-jerk profile,
  // 5.77 L / T^2 = 5.77 * 1.62 / 16 = 0.58 m/s^2, with a factor 2 for the re-targeting itself.
  EXPECT_LT(jumped.max_accel, 2 * 0.58);
}

}  // namespace

namespace {

// The reproduction policy with only a TP carry model: the carry heads for the goal set at run time, re-targeted
// through the GoalTracker when the goal jumps. The flange follows the feed-forward velocity exactly (kinematic).
TEST(GoalTracker, ReproductionPolicyCarriesToTheGoalSetAtRunTime) {
  std::vector<learning::TpDemo> demos;
  for (const Eigen::Vector2d& g :
       {Eigen::Vector2d(0.9, -1.35), Eigen::Vector2d(0.7, -1.15), Eigen::Vector2d(1.1, -1.15),
        Eigen::Vector2d(0.7, -1.55), Eigen::Vector2d(1.1, -1.55)})
    demos.push_back(demoTo(g));
  learning::TpGmmFitOptions o;
  o.gmm.num_components = 6;
  o.gmm.seed = 11;
  StageModels models;
  models.carry_tp = learning::fitTpGmm(demos, o).model;
  models.carry_tp->inputs = {0, 1};
  models.carry_tp->outputs = {2, 3};
  ReproductionParams p;
  // Synthetic demonstrations are exact lines; 5 mm of query noise (not the 2 cm for real demonstrations' spread)
  // keeps the components' velocity near the goal.
  p.carry_input_noise = 0.005;
  for (const bool jump : {false, true}) {
    ReproductionPolicy policy(models, p);
    GoalTracker tracker{GoalTrackerOptions{}};
    const Eigen::Vector2d g0(0.8, -1.25), g1(1.1, -1.25);
    tracker.observe(at(g0.x(), g0.y(), 0.8), 0);
    tracker.update(0);
    policy.setGoal(tracker.goal(), 0.0, false);
    PolicyInput in;
    in.x = Eigen::Vector3d(0.04, -0.06, 0.8);  // the partner's first pull
    policy.start(in);
    ASSERT_EQ(policy.stage(), kReproCarry);
    ASSERT_TRUE(policy.usesTpCarry());
    const double dt = 0.01;
    int k = 0;
    for (; k < 3000 && policy.stage() == kReproCarry; ++k) {
      const auto now = static_cast<int64_t>(k) * 10'000;
      if (k % 7 == 0) {
        const Eigen::Vector2d seen = jump && k * dt >= 1.5 ? g1 : g0;
        tracker.observe(at(seen.x(), seen.y(), 0.8), now);
      }
      tracker.update(now);
      policy.setGoal(tracker.goal(), 0.0, false);
      in.t = k * dt;
      const PolicyOutput out = policy.update(in);
      in.xdot = out.xdot_ff;
      in.x += dt * out.xdot_ff;
    }
    const Eigen::Vector2d goal = jump ? g1 : g0;
    std::printf("policy %s: carry ended after %.2f s, %.4f m from the goal\n", jump ? "with a 30 cm jump" : "steady",
                k * dt, (in.x.head<2>() - goal).norm());
    EXPECT_EQ(policy.stage(), kReproDone);
    EXPECT_LT((in.x.head<2>() - goal).norm(), 0.05);  // the placing target
  }
}

}  // namespace

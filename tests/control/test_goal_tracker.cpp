// GoalTracker: the silence rules, the refusals, and a TP-GMM carry re-targeted by a 30 cm goal jump mid-carry.
#include <gtest/gtest.h>

#include <cmath>

#include "cocarry/control/goal_tracker.hpp"
#include "cocarry/control/reproduction.hpp"
#include "cocarry/learning/gmr.hpp"
#include "cocarry/learning/tpgmm.hpp"
#include "cocarry/model/robot_model.hpp"
#include "cocarry/util/error.hpp"
#include "sample_models.hpp"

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
  o.obstacles.push_back({Eigen::Vector2d(0.8, -0.3), 0.2});
  const Eigen::Vector3d start(0, 0, 0.8);
  // (0.9, -1.35) is 1.62 m away; the obstacle is 0.50 m from the segment (0, 0)-(0.9, -1.35): clear.
  const GoalLoad load{3.0, {}};
  EXPECT_EQ(goalRefusal(start, {0.9, -1.35, 0.8}, load, o), "");
  EXPECT_NE(goalRefusal(start, {1.5, -1.5, 0.8}, load, o).find("base's travel"), std::string::npos);  // 2.12 m
  EXPECT_NE(goalRefusal(start, {0.9, -1.35, 0.95}, load, o).find("placing height"), std::string::npos);
  EXPECT_NE(goalRefusal(start, {0.9, -1.35, 0.8}, GoalLoad{9.0, {}}, o).find("payload"), std::string::npos);
  // (0.8, -0.3) is 0.001 m from the segment (0, 0)-(1.2, -0.45) (collinear up to rounding of the numbers): the carry
  // would cross the 0.2 m obstacle; (1.2, -0.45) itself is 0.43 m from its centre.
  EXPECT_NE(goalRefusal(start, {1.2, -0.45, 0.8}, load, o).find("behind obstacle 0"), std::string::npos);
  EXPECT_NE(goalRefusal(start, {0.85, -0.35, 0.8}, load, o).find("inside obstacle 0"), std::string::npos);
  // The capability rule asks the hold torque at the goal's placing height, and refuses above the margin.
  double asked_dz = -1;
  const GoalLoad heavy{3.0, [&](double dz) {
                         asked_dz = dz;
                         return HoldTorque{0.96, 1};
                       }};
  GoalRefusalKind kind = GoalRefusalKind::kNone;
  EXPECT_NE(goalRefusal(start, {0.9, -1.35, 0.85}, heavy, o, &kind).find("joint 2"), std::string::npos);
  EXPECT_EQ(kind, GoalRefusalKind::kPayload);
  EXPECT_NEAR(asked_dz, 0.05, 1e-12);
  const GoalLoad light{3.0, [](double) { return HoldTorque{0.94, 1}; }};
  EXPECT_EQ(goalRefusal(start, {0.9, -1.35, 0.85}, light, o), "");
}

TEST(GoalTracker, ObstacleOptionTextIsParsedOrRefusedByName) {
  const CircleObstacle c = parseObstacle("1.25,-0.5,0.2");
  EXPECT_DOUBLE_EQ(c.centre.x(), 1.25);
  EXPECT_DOUBLE_EQ(c.centre.y(), -0.5);
  EXPECT_DOUBLE_EQ(c.radius, 0.2);
  for (const char* bad : {"", "1,2", "1,2,0", "1,2,-1", "1;2;3", "1,2,3,4", "a,2,3", "nan,2,3", "1,2,3x"}) {
    try {
      parseObstacle(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("'") + bad + "'"), std::string::npos) << e.what();
    }
  }
}

// The hold torque of the model arm (the URDF) at the paper's q0: the README's figure, 42.7 N m at joint 2 for the
// robot's share of 5 kg (2.5 kg at the tool) against its 40 N m limit (refused at the 0.95 margin), 1.5 kg of 3 kg
// within it; moving the flange up or down changes it smoothly (the arm folds or stretches), and dz = 0 is the
// configuration's own gravity torque.
TEST(GoalTracker, HoldTorqueAtThePlacingHeightFromTheModel) {
  const RobotModel model = RobotModel::load(defaultUrdfPath());
  const ArmKinematics arm(model);
  const double deg = M_PI / 180;
  Vector7d q0;
  q0 << 0, 44 * deg, 0, 101 * deg, 0, -55 * deg, 0;
  const Vector7d lim = model.effortLimits();
  GravityOptions g;
  g.payload_kg = 2.5;
  const Vector7d tau = arm.gravityTorques(q0, g);
  const HoldTorque at0 = holdTorqueAtHeight(arm, q0, 2.5, 0.0);
  EXPECT_EQ(at0.joint, 1);
  EXPECT_NEAR(at0.ratio, std::abs(tau[1]) / lim[1], 1e-9);
  EXPECT_NEAR(std::abs(tau[1]), 42.7, 0.05);
  GoalTrackerOptions o;
  const Eigen::Vector3d start(0, 0, 0.8);
  const auto loadOf = [&](double kg) {
    return GoalLoad{kg / o.payload_share, [&arm, q0, kg](double dz) { return holdTorqueAtHeight(arm, q0, kg, dz); }};
  };
  GoalRefusalKind kind = GoalRefusalKind::kNone;
  goalRefusal(start, {0.9, -1.35, 0.8}, loadOf(2.5), o, &kind);
  EXPECT_EQ(kind, GoalRefusalKind::kPayload);
  EXPECT_EQ(goalRefusal(start, {0.9, -1.35, 0.8}, loadOf(1.5), o), "");
  // +-10 cm: finite, different, and within 15 % of the start's (the arm is far from a singularity at q0).
  const HoldTorque up = holdTorqueAtHeight(arm, q0, 2.5, 0.1), down = holdTorqueAtHeight(arm, q0, 2.5, -0.1);
  for (const double kg : {0.5, 1.5, 2.5})
    for (const double dz : {-0.1, 0.0, 0.1}) {
      const HoldTorque h = holdTorqueAtHeight(arm, q0, kg, dz);
      std::printf("hold %.1f kg at q0 %+.2f m: %.3f of joint %d's limit\n", kg, dz, h.ratio, h.joint + 1);
    }
  EXPECT_TRUE(std::isfinite(up.ratio) && std::isfinite(down.ratio));
  EXPECT_GT(std::abs(up.ratio - down.ratio), 1e-3);
  EXPECT_LT(std::abs(up.ratio - at0.ratio), 0.15 * at0.ratio);
  EXPECT_LT(std::abs(down.ratio - at0.ratio), 0.15 * at0.ratio);
  EXPECT_THROW(holdTorqueAtHeight(arm, q0, -1.0, 0.0), InputError);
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

}  // namespace

namespace {

// The reproduction policy with only a TP carry model: the carry heads for the goal set at run time, re-targeted
// through the GoalTracker and reanchorStart when the goal jumps. The flange follows the feed-forward velocity exactly
// (kinematic).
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
  double steady_max_dv = 0.0;
  for (const bool jump : {false, true}) {
    ReproductionPolicy policy(models, p);
    double max_dv = 0.0;  // largest per-tick change of the commanded velocity [m/s]
    Eigen::Vector3d v_prev = Eigen::Vector3d::Zero();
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
      if (k > 0) max_dv = std::max(max_dv, (out.xdot_ff - v_prev).norm());
      v_prev = out.xdot_ff;
      in.xdot = out.xdot_ff;
      in.x += dt * out.xdot_ff;
    }
    const Eigen::Vector2d goal = jump ? g1 : g0;
    std::printf(
        "policy %s: carry ended after %.2f s, %.4f m from the goal, largest velocity change %.4f m/s per tick\n",
        jump ? "with a 30 cm jump" : "steady", k * dt, (in.x.head<2>() - goal).norm(), max_dv);
    EXPECT_EQ(policy.stage(), kReproDone);
    if (!jump) {
      EXPECT_LT((in.x.head<2>() - goal).norm(), 0.05);  // the placing target
      steady_max_dv = max_dv;
    } else {
      // Placed within the 5 cm of the new goal: the approach floor (ReproductionParams::tp_approach_*)
      // carries the flange off the re-targeted path, where the GMR alone stalled 5.5 cm away (measured 1.0 cm).
      EXPECT_LT((in.x.head<2>() - goal).norm(), 0.05);
      // The "no velocity step" is the fault probe's ratio against the controller's rate limits (<= 1),
      // asserted on the system in pipeline.goals_lockstep's jump. Against the steady carry's own largest change, a
      // stricter measure, the policy alone is 2.37x (docs/goals.md "Not done"): the re-targeted flange reaches the
      // goal frame's decelerating components faster than a steady carry does. Printed, not asserted.
      std::printf("jump: step ratio against the steady carry %.2f\n", max_dv / steady_max_dv);
      EXPECT_TRUE(in.x.allFinite());
    }
  }
}

}  // namespace

namespace {

// The TP carry's stage time-out is the single-frame carry's (the longest demonstration) for the carry's length: a goal
// twice as far as the demonstrations' mean displacement (or a start re-anchored behind by a moved goal) gets twice
// the time, a nearer one never less than the demonstrations'.
TEST(GoalTracker, TpCarryTimeOutScalesWithTheCarryLength) {
  std::vector<learning::TpDemo> demos;
  Eigen::MatrixXd all(0, 4);
  for (const Eigen::Vector2d& g :
       {Eigen::Vector2d(0.9, -1.35), Eigen::Vector2d(0.7, -1.15), Eigen::Vector2d(1.1, -1.55)}) {
    demos.push_back(demoTo(g));
    all.conservativeResize(all.rows() + demos.back().data.rows(), 4);
    all.bottomRows(demos.back().data.rows()) = demos.back().data;
  }
  learning::TpGmmFitOptions o;
  o.gmm.num_components = 4;
  o.gmm.seed = 3;
  StageModels models;
  models.carry_tp = learning::fitTpGmm(demos, o).model;
  models.carry_tp->inputs = {0, 1};
  models.carry_tp->outputs = {2, 3};
  learning::GmmFitOptions go;
  go.num_components = 4;
  models.carry = learning::fitGmm(all, go).model;
  models.carry->inputs = {0, 1};
  models.carry->outputs = {2, 3};
  models.carry->stage = kStageCarry;
  models.carry->start = Eigen::Vector3d(0, 0, 0.8);
  models.carry->target = Eigen::Vector3d(0.9, -1.35, 0.8);  // mean displacement 1.622 m
  models.carry->duration_s = 4.4;
  ReproductionParams p;
  for (const double f : {0.5, 1.0, 2.0}) {
    ReproductionPolicy policy(models, p);
    policy.setGoal(Eigen::Vector3d(0.9 * f, -1.35 * f, 0.8), 0.0, false);
    PolicyInput in;
    in.x = Eigen::Vector3d(0, 0, 0.8);
    policy.start(in);
    ASSERT_EQ(policy.stage(), kReproCarry);
    const PolicyOutput out = policy.update(in);
    EXPECT_NEAR(out.stage_max, 4.4 * std::max(1.0, f), 1e-9) << "goal at " << f << " x the mean displacement";
  }
}

}  // namespace

namespace {

// Lowering onto the goal's height (docs/goals.md): with a TP carry to a goal the demonstrated lowering (0.56 -> 0.40 m,
// 16 cm) is stretched onto the drop to the goal's height (0.56 -> 0.45 m): the stage's target is 0.45 m and it ends
// within tolerance_z in the stretched frame, z <= 0.56 - (0.16 - 0.003) * 0.11 / 0.16 = 0.45206 m.
TEST(GoalTracker, LoweringEndsOnTheGoalsPlacingHeight) {
  std::vector<learning::TpDemo> demos;
  for (const Eigen::Vector2d& g :
       {Eigen::Vector2d(0.9, -1.35), Eigen::Vector2d(0.7, -1.15), Eigen::Vector2d(1.1, -1.55)})
    demos.push_back(demoTo(g));
  learning::TpGmmFitOptions o;
  o.gmm.num_components = 4;
  o.gmm.seed = 3;
  StageModels models;
  models.carry_tp = learning::fitTpGmm(demos, o).model;
  models.carry_tp->inputs = {0, 1};
  models.carry_tp->outputs = {2, 3};
  models.lift = test::impedanceModel(kStageLift, 0.40, 0.56, 15);
  models.lower = test::impedanceModel(kStageLower, 0.56, 0.40, 15);
  ReproductionParams p;
  p.monitor = false;
  for (const bool with_goal_height : {true, false}) {
    ReproductionPolicy policy(models, p);
    const double zg = with_goal_height ? 0.45 : 0.40;  // a goal at the start height: the demonstrated lowering
    policy.setGoal(Eigen::Vector3d(0.9, -1.35, zg), 0.0, false);
    PolicyInput in;
    in.x = Eigen::Vector3d(0, 0, 0.40);
    policy.start(in);
    ASSERT_EQ(policy.stage(), kReproLift);
    in.t = 1;
    in.x.z() = 0.56;
    policy.update(in);
    ASSERT_EQ(policy.stage(), kReproCarry);
    in.t = 2;
    in.x.head<2>() = Eigen::Vector2d(0.9, -1.35);
    policy.update(in);
    ASSERT_EQ(policy.stage(), kReproLower);
    in.t = 3;
    const PolicyOutput first = policy.update(in);
    EXPECT_NEAR(first.target.z(), zg, 1e-9);
    const double end = 0.56 - (0.16 - p.tolerance_z) * (0.56 - zg) / 0.16;
    in.t = 4;
    in.x.z() = end + 1e-4;
    policy.update(in);
    EXPECT_EQ(policy.stage(), kReproLower) << "z " << in.x.z();
    in.t = 5;
    in.x.z() = end - 1e-4;
    policy.update(in);
    EXPECT_EQ(policy.stage(), kReproDone) << "z " << in.x.z();
  }
}

}  // namespace

namespace {
/// A carry at constant velocity that reports its stage time, to observe what GoalHoldPolicy does to it.
struct ConstantCarry : TaskPolicy {
  double t0 = 0;
  void start(const PolicyInput& in) override { t0 = in.t; }
  PolicyOutput update(const PolicyInput& in) override {
    PolicyOutput o;
    o.stage = kStageCarry;
    o.stage_time = in.t - t0;
    o.xdot_ff = Eigen::Vector3d(0.2, -0.1, 0.0);
    o.force_offset = Eigen::Vector3d(0, 0, 30.0);
    return o;
  }
};
}  // namespace

TEST(GoalHoldPolicy, RampsTheCarryToRestWithoutAStepFreezesItsClockAndResumes) {
  auto inner = std::make_shared<ConstantCarry>();
  const double ramp_s = 0.5, dt = 0.001;
  GoalHoldPolicy hold(inner, kStageCarry, ramp_s);
  PolicyInput in;
  hold.start(in);
  const double v = Eigen::Vector2d(0.2, -0.1).norm();
  double t = 0, prev = v, largest_step = 0;
  PolicyOutput out;
  for (int i = 1; i <= 1000; ++i) {  // 1 s running
    in.t = (t = i * dt);
    out = hold.update(in);
  }
  EXPECT_NEAR(out.xdot_ff.norm(), v, 1e-12);
  EXPECT_NEAR(out.stage_time, 1.0, 1e-9);
  hold.setHold(true);
  for (int i = 1; i <= 2000; ++i) {  // 2 s held
    in.t = t + i * dt;
    out = hold.update(in);
    largest_step = std::max(largest_step, std::abs(out.xdot_ff.norm() - prev));
    prev = out.xdot_ff.norm();
    EXPECT_DOUBLE_EQ(out.force_offset.z(), 30.0);  // the object stays supported
  }
  t += 2.0;
  // Linear ramp: per tick the speed changes by v dt / ramp_s (no step); at rest after ramp_s.
  EXPECT_NEAR(largest_step, v * dt / ramp_s, 1e-12);
  EXPECT_EQ(out.xdot_ff.norm(), 0.0);
  // The inner clock advanced by the ramp's integral, ramp_s / 2 (+ one tick of the discrete ramp), then stood still.
  EXPECT_NEAR(out.stage_time, 1.0 + ramp_s / 2, dt);
  hold.setHold(false);
  for (int i = 1; i <= 1000; ++i) {
    in.t = t + i * dt;
    out = hold.update(in);
    largest_step = std::max(largest_step, std::abs(out.xdot_ff.norm() - prev));
    prev = out.xdot_ff.norm();
  }
  EXPECT_NEAR(out.xdot_ff.norm(), v, 1e-12);  // resumed
  EXPECT_NEAR(largest_step, v * dt / ramp_s, 1e-12);
  EXPECT_THROW(GoalHoldPolicy(inner, kStageCarry, 0.0), InputError);
}

// The start gate: while closed (a TP carry with no reachable goal: none seen, or refused) the task does not begin:
// the inner policy is not started and the output is the idle stage with nothing commanded (no feed-forward, no
// compliant axis, no force offset): a refused goal moves nothing. Opened, the task begins there, with its own
// clock from that moment; closed again later, the begun task is not undone.
TEST(GoalHoldPolicy, StartGateKeepsTheTaskFromBeginningUntilOpened) {
  auto inner = std::make_shared<ConstantCarry>();
  GoalHoldPolicy hold(inner, kStageCarry, 0.5);
  hold.setStartGate(false);
  PolicyInput in;
  hold.start(in);
  EXPECT_FALSE(hold.begun());
  PolicyOutput out;
  for (int i = 1; i <= 3000; ++i) {  // 3 s waiting
    in.t = i * 0.001;
    out = hold.update(in);
    ASSERT_EQ(out.stage, kStageIdle);
    ASSERT_EQ(out.xdot_ff.norm(), 0.0);
    ASSERT_EQ(out.force_offset.norm(), 0.0);
    ASSERT_FALSE(out.compliant[0] || out.compliant[1] || out.compliant[2]);
  }
  EXPECT_FALSE(hold.begun());
  hold.setStartGate(true);
  in.t = 3.001;
  out = hold.update(in);
  EXPECT_TRUE(hold.begun());
  EXPECT_EQ(out.stage, kStageCarry);
  EXPECT_NEAR(inner->t0, 3.001, 1e-12);  // started when the gate opened
  EXPECT_NEAR(out.stage_time, 0.0, 1e-12);
  hold.setStartGate(false);
  in.t = 3.002;
  out = hold.update(in);
  EXPECT_EQ(out.stage, kStageCarry);  // not undone
  EXPECT_NEAR(out.stage_time, 0.001, 1e-12);
}

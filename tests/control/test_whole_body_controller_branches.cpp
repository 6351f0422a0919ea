// Whole-body controller: the branches the first test file does not reach. REPRODUCE and setPolicy, the reference
// speed and tracking-lead clamps, stop_on_saturation = false, non-finite joint rates / torques / platform pose, wheel
// velocity limits and ControllerParams::validate (task scaling inside tick: test_whole_body_controller_scaling.cpp).
// Public header only.
//
// Tolerances: the controller's maths is a handful of double-precision products of 6x11 matrices with entries of
// order 1 (metres, rad/s): rounding is ~1e-15 relative, so "exact" identities are asserted to 1e-12 (position
// references, rate limits: quantities of order 1e-3..1) or 1e-9 (task twists J v, which go through the damped
// pseudoinverse, whose conditioning at q0 is ~1e2..1e3).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "cocarry/control/whole_body_controller.hpp"
#include "cocarry/util/parse.hpp"
#include "controller_test_util.hpp"

using namespace cocarry;
using test::input;
using test::integrate;
using test::position;
using test::stateAt;

namespace {

ControllerParams fastParams() {
  ControllerParams p;
  p.max_arm_accel = 1e9;  // no rate limit: the instantaneous maths
  p.max_wheel_accel = 1e9;
  p.nullspace = false;
  return p;
}

// Records what the controller passes to it and returns a scripted output.
class ScriptedPolicy : public TaskPolicy {
 public:
  void start(const PolicyInput& in) override { starts.push_back(in); }
  PolicyOutput update(const PolicyInput& in) override {
    updates.push_back(in);
    return out;
  }
  std::vector<PolicyInput> starts, updates;
  PolicyOutput out;
};

}  // namespace

// ---------------------------------------------------------------------------------------------------------------
// REPRODUCE and setPolicy
// ---------------------------------------------------------------------------------------------------------------

TEST(WholeBodyControllerReproduce, WithoutAPolicyTheCommandIsZeroAndNamed) {
  const WmmKinematics kin(test::model());
  WholeBodyController c(kin, ControllerParams{});
  const RobotStateData s = stateAt(test::q0Arm());
  c.setMode(ControlMode::Reproduce);
  EXPECT_FALSE(c.hasPolicy());
  const ControllerOutput& out = c.tick(input(s));
  EXPECT_EQ(out.reason, StopReason::NoPolicy);
  EXPECT_EQ(out.mode, ControlMode::Reproduce);
  EXPECT_EQ(out.v.norm(), 0.0);
  // A policy given later starts from the state measured then.
  auto pol = std::make_shared<ScriptedPolicy>();
  c.setPolicy(pol);
  EXPECT_TRUE(c.hasPolicy());
  EXPECT_EQ(c.tick(input(s)).reason, StopReason::None);
  ASSERT_EQ(pol->starts.size(), 1u);
  EXPECT_EQ(pol->starts[0].t, 0.0);
  EXPECT_LT((pol->starts[0].x - position(kin, s)).norm(), 1e-12);
}

TEST(WholeBodyControllerReproduce, FeedForwardAndCompliantAxesFollowTheirFormula) {
  // xdot_d[a] = (compliant[a] ? v_adm[a] : 0) + xdot_ff[a], with v_adm from an admittance fed
  // f[a] = compliant[a] ? f_meas[a] + force_offset[a] : 0 (and reset on non-compliant axes); then
  // J v = xdot_d + K_x (x_ref - x) with x_ref integrating xdot_d. An independent AdmittanceFilter is the reference.
  const WmmKinematics kin(test::model());
  const ControllerParams p = fastParams();
  WholeBodyController c(kin, p);
  auto pol = std::make_shared<ScriptedPolicy>();
  pol->out.xdot_ff = Eigen::Vector3d(0.02, -0.01, 0.005);
  pol->out.force_offset = Eigen::Vector3d(7.0, 0.0, -0.3);
  pol->out.compliant = {false, false, true};
  pol->out.stage = 2;
  c.setPolicy(pol);
  c.setMode(ControlMode::Reproduce);
  AdmittanceFilter ref(p.admittance);
  RobotStateData s = stateAt(test::q0Arm());
  Eigen::Vector3d x_ref = position(kin, s);
  const Eigen::Matrix3d r_ref = kin.flangeWorld(s.pose, s.qArm()).linear();  // orientation held from the seed
  for (int k = 0; k < 400; ++k) {
    // Compliance of z switched off for ticks 150..249: its admittance state must restart from rest afterwards.
    pol->out.compliant[2] = k < 150 || k >= 250;
    ControllerInput in = input(s);
    in.wrench << 50.0, -20.0, 10.3 + 0.01 * k, 0, 0, 0;  // x, y are not compliant: 50 N on x must not move it
    const ControllerOutput& out = c.tick(in);
    ASSERT_EQ(out.reason, StopReason::None) << k;
    Eigen::Vector3d f = Eigen::Vector3d::Zero();
    for (int a = 0; a < 3; ++a)
      if (pol->out.compliant[static_cast<size_t>(a)]) f[a] = in.wrench[a] + pol->out.force_offset[a];
    const Eigen::Vector3d v_adm = ref.step(f);
    Eigen::Vector3d xdot_d;
    for (int a = 0; a < 3; ++a) {
      if (!pol->out.compliant[static_cast<size_t>(a)]) ref.resetAxis(a);
      xdot_d[a] = (pol->out.compliant[static_cast<size_t>(a)] ? v_adm[a] : 0.0) + pol->out.xdot_ff[a];
    }
    x_ref += xdot_d * p.dt;
    ASSERT_LT((out.x_ref - x_ref).norm(), 1e-12) << k;
    const Vector6d twist = c.kinematics().jacobian * out.v;
    const Eigen::Vector3d expected = xdot_d + p.k_x * (x_ref - out.x);
    ASSERT_LT((twist.head<3>() - expected).norm(), 1e-9 * std::max(1.0, expected.norm())) << k;
    const Eigen::AngleAxisd e_o(r_ref * kin.flangeWorld(s.pose, s.qArm()).linear().transpose());
    ASSERT_LT((twist.tail<3>() - p.k_o * e_o.angle() * e_o.axis()).norm(), 1e-9) << k;
    EXPECT_EQ(out.policy.stage, 2);
    integrate(kin, s, out.v, p.dt);
  }
  // The policy was started once and its clock advanced by dt per tick.
  ASSERT_EQ(pol->starts.size(), 1u);
  ASSERT_EQ(pol->updates.size(), 400u);
  for (size_t k = 0; k < pol->updates.size(); ++k) EXPECT_NEAR(pol->updates[k].t, k * p.dt, 1e-12) << k;
  // z really was driven by the force (10 N above the dead-band for 0.4 s: v ~ f t / Lambda ~ 0.02 m/s).
  EXPECT_GT(ref.velocity().z(), 5e-3);
}

TEST(WholeBodyControllerReproduce, AWrenchEstimateLateUnderTheStaleLimitRestartsTheMonitorsSettlingTime) {
  // The observer late by more than monitor_settle_wrench_lag_s (8 ms here, under the 20 ms stale limit): the
  // command goes on (no stop), and the policy sees since_restart_s start again from 0 at that tick, then grow by dt.
  // An estimate one tick behind its state (the controller's normal answer) changes nothing.
  const WmmKinematics kin(test::model());
  const ControllerParams p;
  ASSERT_LT(0.008, p.stale_wrench_s);
  ASSERT_GT(0.008, p.monitor_settle_wrench_lag_s);
  ASSERT_LT(0.001, p.monitor_settle_wrench_lag_s);
  WholeBodyController c(kin, p);
  auto pol = std::make_shared<ScriptedPolicy>();
  c.setPolicy(pol);
  c.setMode(ControlMode::Reproduce);
  RobotStateData s = stateAt(test::q0Arm());
  for (int k = 0; k < 60; ++k) {
    s.utime = 1000000 + 1000 * k;
    ControllerInput in = input(s);
    in.wrench_utime = s.utime - (k == 30 ? 8000 : 1000);
    ASSERT_EQ(c.tick(in).reason, StopReason::None) << k;
  }
  ASSERT_EQ(pol->updates.size(), 60u);
  EXPECT_GT(pol->updates[29].since_restart_s, 1e8);  // never restarted: the initial "long ago"
  for (size_t k = 30; k < 60; ++k) EXPECT_NEAR(pol->updates[k].since_restart_s, (k - 30) * p.dt, 1e-12) << k;
}

TEST(WholeBodyControllerReproduce, AGapInTheControllersOwnTicksRestartsTheMonitorsSettlingTime) {
  // The controller paused (descheduled) and resumes on the latest state with a fresh estimate: 8 ms of states
  // skipped, over monitor_settle_tick_gap_s + dt, under the stale limits. Its command was held through the gap: the
  // policy sees since_restart_s start again from 0 at that tick, then grow by dt. States 1 ms apart (every tick, as
  // in lockstep) and a gap at or under the threshold change nothing.
  const WmmKinematics kin(test::model());
  const ControllerParams p;
  ASSERT_LT(0.008, p.stale_state_s);
  ASSERT_GT(0.008, p.dt + p.monitor_settle_tick_gap_s);
  WholeBodyController c(kin, p);
  auto pol = std::make_shared<ScriptedPolicy>();
  c.setPolicy(pol);
  c.setMode(ControlMode::Reproduce);
  RobotStateData s = stateAt(test::q0Arm());
  int64_t t = 1000000;
  for (int k = 0; k < 60; ++k) {
    // tick 20: 1 ms + the threshold exactly (no restart); tick 40: 8 ms after tick 39 (a restart)
    t += k == 20 ? 1000 + static_cast<int64_t>(p.monitor_settle_tick_gap_s * 1e6) : k == 40 ? 8000 : 1000;
    s.utime = t;
    ControllerInput in = input(s);
    in.wrench_utime = s.utime - 1000;  // the controller's normal answer: the estimate of the previous state
    ASSERT_EQ(c.tick(in).reason, StopReason::None) << k;
  }
  ASSERT_EQ(pol->updates.size(), 60u);
  EXPECT_GT(pol->updates[39].since_restart_s, 1e8);  // never restarted before the gap
  for (size_t k = 40; k < 60; ++k) EXPECT_NEAR(pol->updates[k].since_restart_s, (k - 40) * p.dt, 1e-12) << k;
}

TEST(WholeBodyControllerReproduce, StaleInputsPauseThePolicyWithoutRestartingItAndModeChangesRestartIt) {
  const WmmKinematics kin(test::model());
  const ControllerParams p;
  WholeBodyController c(kin, p);
  auto pol = std::make_shared<ScriptedPolicy>();
  pol->out.xdot_ff = Eigen::Vector3d(0.0, 0.0, 0.02);
  c.setPolicy(pol);
  c.setMode(ControlMode::Reproduce);
  RobotStateData s = stateAt(test::q0Arm());
  for (int k = 0; k < 10; ++k) integrate(kin, s, c.tick(input(s)).v, p.dt);
  ASSERT_EQ(pol->updates.size(), 10u);
  // Stale state, then an invalid wrench (REPRODUCE needs it): no update, zero-ward command, named reason.
  ControllerInput stale = input(s);
  stale.state_age_s = 2 * p.stale_state_s;
  EXPECT_EQ(c.tick(stale).reason, StopReason::StaleState);
  ControllerInput no_wrench = input(s);
  no_wrench.wrench_valid = false;
  EXPECT_EQ(c.tick(no_wrench).reason, StopReason::StaleWrench);
  EXPECT_EQ(pol->updates.size(), 10u);
  // Fresh again: the references re-seed, the task goes on (same start, clock continues).
  const ControllerOutput& resumed = c.tick(input(s));
  EXPECT_EQ(resumed.reason, StopReason::None);
  EXPECT_EQ(pol->starts.size(), 1u);
  ASSERT_EQ(pol->updates.size(), 11u);
  EXPECT_NEAR(pol->updates.back().t, 10 * p.dt, 1e-12);
  // One tick of the feed-forward past the re-seeded reference: the reference restarts at the measured flange.
  EXPECT_LT((resumed.x_ref - resumed.x - pol->out.xdot_ff * p.dt).norm(), 1e-12);
  // The same mode again changes nothing; another mode and back restarts the policy at t = 0.
  c.setMode(ControlMode::Reproduce);
  c.tick(input(s));
  EXPECT_EQ(pol->starts.size(), 1u);
  c.setMode(ControlMode::Idle);
  c.tick(input(s));
  c.setMode(ControlMode::Reproduce);
  c.tick(input(s));
  ASSERT_EQ(pol->starts.size(), 2u);
  EXPECT_EQ(pol->updates.back().t, 0.0);
  // A new policy while reproducing is started on the next tick with its own clock.
  auto pol2 = std::make_shared<ScriptedPolicy>();
  c.setPolicy(pol2);
  c.tick(input(s));
  c.tick(input(s));
  ASSERT_EQ(pol2->starts.size(), 1u);
  ASSERT_EQ(pol2->updates.size(), 2u);
  EXPECT_EQ(pol2->updates[0].t, 0.0);
  EXPECT_NEAR(pol2->updates[1].t, p.dt, 1e-15);
  EXPECT_EQ(pol->starts.size(), 2u);  // the old one is not called any more
  // Taking the policy away stops with NoPolicy.
  c.setPolicy(nullptr);
  EXPECT_EQ(c.tick(input(s)).reason, StopReason::NoPolicy);
}

// ---------------------------------------------------------------------------------------------------------------
// Reference clamps
// ---------------------------------------------------------------------------------------------------------------

TEST(WholeBodyControllerClamps, ReferenceSpeedIsLimitedToMaxEeSpeedAlongTheSameDirection) {
  const WmmKinematics kin(test::model());
  ControllerParams p = fastParams();
  p.max_ee_speed = 0.2;
  p.max_tracking_error = 1.0;
  WholeBodyController c(kin, p);
  const RobotStateData s = stateAt(test::q0Arm());
  const Eigen::Vector3d x0 = position(kin, s);
  const Eigen::Vector3d dir = Eigen::Vector3d(0.3, 1.0, -0.4).normalized();
  c.setMode(ControlMode::Track);
  c.setTrackTarget(x0 + dir, 1.5);  // asks 1.5 m/s
  const ControllerOutput& out = c.tick(input(s));
  ASSERT_EQ(out.reason, StopReason::None);
  // x_ref advanced by max_ee_speed * dt along dir, and the twist is that speed plus K_x times that lead.
  EXPECT_LT((out.x_ref - x0 - dir * p.max_ee_speed * p.dt).norm(), 1e-12);
  const Vector6d twist = c.kinematics().jacobian * out.v;
  EXPECT_LT((twist.head<3>() - dir * p.max_ee_speed * (1 + p.k_x * p.dt)).norm(), 1e-9);
  // The same clamp on a policy's feed-forward.
  WholeBodyController r(kin, p);
  auto pol = std::make_shared<ScriptedPolicy>();
  pol->out.xdot_ff = 3.0 * dir;
  r.setPolicy(pol);
  r.setMode(ControlMode::Reproduce);
  const ControllerOutput& ro = r.tick(input(s));
  ASSERT_EQ(ro.reason, StopReason::None);
  EXPECT_LT((ro.x_ref - x0 - dir * p.max_ee_speed * p.dt).norm(), 1e-12);
  // Below the limit nothing is clamped.
  WholeBodyController slow(kin, p);
  slow.setMode(ControlMode::Track);
  slow.setTrackTarget(x0 + dir, 0.15);
  EXPECT_LT((slow.tick(input(s)).x_ref - x0 - dir * 0.15 * p.dt).norm(), 1e-12);
}

TEST(WholeBodyControllerClamps, ReferenceNeverLeadsAStuckFlangeByMoreThanMaxTrackingError) {
  // The flange does not move (the state is not integrated: a blocked robot). The reference advances by
  // speed * dt per tick until it leads by max_tracking_error, then stays there, on the same line.
  const WmmKinematics kin(test::model());
  ControllerParams p;
  p.max_tracking_error = 0.03;
  WholeBodyController c(kin, p);
  const RobotStateData s = stateAt(test::q0Arm());
  const Eigen::Vector3d x0 = position(kin, s);
  const Eigen::Vector3d dir = Eigen::Vector3d(-0.5, 0.2, 1.0).normalized();
  const double speed = 0.1;
  c.setMode(ControlMode::Track);
  c.setTrackTarget(x0 + dir, speed);
  for (int k = 1; k <= 600; ++k) {
    const ControllerOutput& out = c.tick(input(s));
    ASSERT_EQ(out.reason, StopReason::None);
    const Eigen::Vector3d lead = out.x_ref - out.x;
    const double expected = std::min(k * speed * p.dt, p.max_tracking_error);
    ASSERT_NEAR(lead.norm(), expected, 1e-12) << k;
    ASSERT_LT((lead - dir * lead.norm()).norm(), 1e-12) << k;
  }
}

// ---------------------------------------------------------------------------------------------------------------
// Saturation without a stop, non-finite inputs
// ---------------------------------------------------------------------------------------------------------------

TEST(WholeBodyControllerSafety, WithoutStopOnSaturationASaturatedJointChangesNothing) {
  const WmmKinematics kin(test::model());
  ControllerParams p;
  p.stop_on_saturation = false;
  WholeBodyController c(kin, p), ref(kin, p);
  c.setMode(ControlMode::Admittance);
  ref.setMode(ControlMode::Admittance);
  RobotStateData s = stateAt(test::q0Arm());
  for (int k = 0; k < 200; ++k) {
    RobotStateData sat = s;
    sat.saturated[1] = k >= 50;                                            // the plant's flag
    if (k >= 100) sat.tau_measured[3] = -test::model().effortLimits()[3];  // and |tau| at the limit
    ControllerInput in = input(sat), in_ref = input(s);
    in.wrench[2] = in_ref.wrench[2] = 5.0;
    const ControllerOutput& out = c.tick(in);
    const Vector11d v = out.v;
    ASSERT_EQ(out.reason, StopReason::None) << k;
    ASSERT_EQ(out.mode, ControlMode::Admittance) << k;
    ASSERT_EQ((v - ref.tick(in_ref).v).cwiseAbs().maxCoeff(), 0.0) << k;
    integrate(kin, s, v, p.dt);
  }
  EXPECT_EQ(c.mode(), ControlMode::Admittance);
  // A joint past its limit still latches a safe stop.
  RobotStateData past = s;
  past.q[4 + 3] = test::model().joints[3].upper + 0.01;
  const ControllerOutput& out = c.tick(input(past));
  EXPECT_EQ(out.reason, StopReason::JointLimit);
  EXPECT_EQ(out.reason_joint, 3);
  EXPECT_EQ(c.mode(), ControlMode::SafeStop);
}

TEST(WholeBodyControllerSafety, NonFiniteRatesTorquesOrPoseRampTheCommandDownAndResume) {
  const WmmKinematics kin(test::model());
  const ControllerParams p;
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  struct Case {
    const char* what;
    void (*spoil)(RobotStateData&, double);
  } cases[] = {
      {"qd wheel", [](RobotStateData& s, double v) { s.qd[2] = v; }},
      {"qd arm", [](RobotStateData& s, double v) { s.qd[4 + 5] = v; }},
      {"tau_measured", [](RobotStateData& s, double v) { s.tau_measured[1] = v; }},
      {"pose.x", [](RobotStateData& s, double v) { s.pose.x = v; }},
      {"pose.y", [](RobotStateData& s, double v) { s.pose.y = v; }},
      {"pose.yaw", [](RobotStateData& s, double v) { s.pose.yaw = v; }},
  };
  for (const Case& cs : cases) {
    for (const double bad : {nan, inf, -inf}) {
      SCOPED_TRACE(std::string(cs.what) + " = " + std::to_string(bad));
      WholeBodyController c(kin, p);
      c.setMode(ControlMode::Track);
      RobotStateData s = stateAt(test::q0Arm());
      c.setTrackTarget(position(kin, s) + Eigen::Vector3d(0.2, 0.1, 0), 0.1);
      for (int k = 0; k < 300; ++k) integrate(kin, s, c.tick(input(s)).v, p.dt);
      const Vector11d before = c.tick(input(s)).v;
      ASSERT_GT(before.norm(), 0.01);
      RobotStateData spoilt = s;
      cs.spoil(spoilt, bad);
      Vector11d prev = before;
      for (int k = 0; k < 100; ++k) {
        const ControllerOutput& out = c.tick(input(spoilt));
        ASSERT_EQ(out.reason, StopReason::NonFinite);
        ASSERT_TRUE(out.v.allFinite());
        // Down at stop_accel_factor x the rate limit (scaled as a whole), never up, never a step.
        for (int i = 0; i < kNumInputs; ++i) {
          const double a = p.stop_accel_factor * (i < kNumWheels ? p.max_wheel_accel : p.max_arm_accel) * p.dt;
          ASSERT_LE(std::abs(out.v[i] - prev[i]), a + 1e-12) << "input " << i << " tick " << k;
          ASSERT_LE(std::abs(out.v[i]), std::abs(prev[i]) + 1e-15) << "input " << i << " tick " << k;
        }
        prev = out.v;
      }
      EXPECT_EQ(prev.norm(), 0.0);              // 100 ticks at 15 rad/s^2 stop anything below 1.5 rad/s
      EXPECT_EQ(c.mode(), ControlMode::Track);  // not latched
      const ControllerOutput& resumed = c.tick(input(s));
      EXPECT_EQ(resumed.reason, StopReason::None);
      EXPECT_GT(resumed.v.norm(), 0.0);
      EXPECT_LE(resumed.v.tail<7>().cwiseAbs().maxCoeff(), p.max_arm_accel * p.dt + 1e-12);
    }
  }
}

// ---------------------------------------------------------------------------------------------------------------
// Wheel velocity limits
// ---------------------------------------------------------------------------------------------------------------

TEST(WholeBodyControllerLimits, WheelRatesStayWithinTheScaledUrdfLimitAndReachIt) {
  const WmmKinematics kin(test::model());
  ControllerParams p;
  p.velocity_fraction = 0.2;  // 20 rad/s URDF limit -> 4 rad/s = 0.30 m/s at the wheel
  p.max_ee_speed = 0.5;       // a 0.5 m/s platform motion needs 6.6 rad/s: the limit must bind
  WholeBodyController c(kin, p);
  RobotStateData s = stateAt(test::q0Arm());
  Vector11d lo, hi;
  c.inputBounds(s, lo, hi);
  const double w_max = test::model().wheels.velocity_limit * p.velocity_fraction;
  for (int i = 0; i < kNumWheels; ++i) {
    EXPECT_DOUBLE_EQ(hi[i], w_max);
    EXPECT_DOUBLE_EQ(lo[i], -w_max);
  }
  for (int i = 0; i < kNumArmJoints; ++i)
    EXPECT_LE(hi[kNumWheels + i], test::model().joints[i].velocity_limit * p.velocity_fraction + 1e-15);
  c.setMode(ControlMode::Track);
  c.setTrackTarget(position(kin, s) + Eigen::Vector3d(3.0, 0, 0), 0.5);  // far along x: the platform carries it
  double peak = 0;
  int at_limit = 0;
  for (int k = 0; k < 1500; ++k) {
    const ControllerOutput& out = c.tick(input(s));
    ASSERT_EQ(out.reason, StopReason::None) << k;
    const double w = out.v.head<4>().cwiseAbs().maxCoeff();
    ASSERT_LE(w, w_max + 1e-12) << k;
    peak = std::max(peak, w);
    at_limit += w > w_max - 1e-9;
    integrate(kin, s, out.v, p.dt);
  }
  EXPECT_NEAR(peak, w_max, 1e-9);  // the bound was active, not merely unreached
  EXPECT_GT(at_limit, 100);
}

// ---------------------------------------------------------------------------------------------------------------
// ControllerParams::validate
// ---------------------------------------------------------------------------------------------------------------

TEST(WholeBodyControllerParams, ValidateNamesEveryBadField) {
  EXPECT_NO_THROW(ControllerParams{}.validate());
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  struct Case {
    const char* name;  // expected in the message
    void (*set)(ControllerParams&, double);
    std::vector<double> bad;
  };
  const std::vector<Case> cases = {
      {"dt", [](ControllerParams& p, double v) { p.dt = v; }, {0.0, -1e-3, nan, inf}},
      {"admittance lambda[1]", [](ControllerParams& p, double v) { p.admittance.lambda[1] = v; }, {0.0, nan}},
      {"admittance psi[2]", [](ControllerParams& p, double v) { p.admittance.psi[2] = v; }, {-1.0, inf}},
      {"admittance gamma[0]", [](ControllerParams& p, double v) { p.admittance.gamma[0] = v; }, {-1.0, nan}},
      {"admittance deadband", [](ControllerParams& p, double v) { p.admittance.deadband = v; }, {-0.1, nan}},
      {"k_x", [](ControllerParams& p, double v) { p.k_x = v; }, {-1.0, nan, inf}},
      {"k_o", [](ControllerParams& p, double v) { p.k_o = v; }, {-1.0, nan}},
      {"w (pseudoinverse weight)", [](ControllerParams& p, double v) { p.w[0] = v; }, {0.0, -1.0, nan}},
      {"w (pseudoinverse weight)", [](ControllerParams& p, double v) { p.w[10] = v; }, {0.0, inf}},
      {"k_n", [](ControllerParams& p, double v) { p.k_n = v; }, {-0.1, nan}},
      {"velocity_fraction", [](ControllerParams& p, double v) { p.velocity_fraction = v; }, {0.0, -0.5, 1.01, nan}},
      {"joint_limit_margin", [](ControllerParams& p, double v) { p.joint_limit_margin = v; }, {-0.01, nan}},
      {"joint_limit_gain", [](ControllerParams& p, double v) { p.joint_limit_gain = v; }, {0.0, nan}},
      {"max_arm_accel", [](ControllerParams& p, double v) { p.max_arm_accel = v; }, {0.0, nan}},
      {"max_wheel_accel", [](ControllerParams& p, double v) { p.max_wheel_accel = v; }, {-1.0, inf}},
      {"stop_accel_factor", [](ControllerParams& p, double v) { p.stop_accel_factor = v; }, {0.0, nan}},
      {"max_ee_speed", [](ControllerParams& p, double v) { p.max_ee_speed = v; }, {0.0, nan}},
      {"max_tracking_error", [](ControllerParams& p, double v) { p.max_tracking_error = v; }, {0.0, inf}},
      {"stale_state_s", [](ControllerParams& p, double v) { p.stale_state_s = v; }, {0.0, nan}},
      {"stale_wrench_s", [](ControllerParams& p, double v) { p.stale_wrench_s = v; }, {-1.0, nan}},
      {"monitor_settle_wrench_lag_s",
       [](ControllerParams& p, double v) { p.monitor_settle_wrench_lag_s = v; },
       {-1e-3, nan}},
      {"saturation_ratio", [](ControllerParams& p, double v) { p.saturation_ratio = v; }, {0.0, nan}},
      {"saturation static_ratio", [](ControllerParams& p, double v) { p.saturation.static_ratio = v; }, {0.0, nan}},
      {"saturation sustain_s", [](ControllerParams& p, double v) { p.saturation.sustain_s = v; }, {-1.0, inf}},
      {"saturation clear_s", [](ControllerParams& p, double v) { p.saturation.clear_s = v; }, {0.0, nan}},
      {"payload_filter_s", [](ControllerParams& p, double v) { p.payload_filter_s = v; }, {0.0, nan}},
      {"joint_limit_tolerance", [](ControllerParams& p, double v) { p.joint_limit_tolerance = v; }, {-1e-3, nan}},
      {"descent_settle_speed", [](ControllerParams& p, double v) { p.descent_settle_speed = v; }, {0.0, nan}},
      {"capability alpha", [](ControllerParams& p, double v) { p.capability.alpha = v; }, {0.0, nan}},
      {"pinv epsilon", [](ControllerParams& p, double v) { p.pinv.epsilon = v; }, {0.0, nan}},
      {"pinv lambda_max", [](ControllerParams& p, double v) { p.pinv.lambda_max = v; }, {-1e-3, nan}},
  };
  const WmmKinematics kin(test::model());
  for (const Case& cs : cases) {
    for (const double v : cs.bad) {
      ControllerParams p;
      cs.set(p, v);
      std::string msg;
      try {
        p.validate();
      } catch (const InputError& e) {
        msg = e.what();
      }
      EXPECT_NE(msg.find(cs.name), std::string::npos) << cs.name << " = " << v << ": got '" << msg << "'";
      // The controller refuses such parameters at construction.
      EXPECT_THROW({ WholeBodyController w(kin, p); }, InputError) << cs.name << " = " << v;
    }
  }
  // Limits of the accepted range.
  ControllerParams edge;
  edge.velocity_fraction = 1.0;
  edge.k_x = edge.k_o = edge.k_n = edge.joint_limit_margin = edge.joint_limit_tolerance = edge.pinv.lambda_max = 0.0;
  edge.admittance.gamma.setZero();
  edge.admittance.deadband = 0.0;
  EXPECT_NO_THROW(edge.validate());
}

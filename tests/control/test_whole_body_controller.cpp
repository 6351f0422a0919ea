#include <gtest/gtest.h>

#include <cmath>

#include "cocarry/control/whole_body_controller.hpp"
#include "controller_test_util.hpp"

using namespace cocarry;
using test::input;
using test::integrate;
using test::stateAt;

namespace {
ControllerParams fastParams() {
  ControllerParams p;
  p.max_arm_accel = 1e9;  // no rate limit: check the instantaneous maths
  p.max_wheel_accel = 1e9;
  return p;
}
/// The elbow's (joint 4's) upper bound as the controller keeps it: the URDF limit less the margin [rad].
double elbowBound(const ControllerParams& p) {
  return test::model().joints[3].upper - p.joint_limit_margin;
}
/// q0 with the elbow `inside` its bound [rad].
RobotStateData elbowInside(const ControllerParams& p, double inside) {
  Vector7d q = test::q0Arm();
  q[3] = elbowBound(p) - inside;
  return stateAt(q);
}
}  // namespace

TEST(WholeBodyController, AchievesTheTaskVelocityWhenUnconstrained) {
  const WmmKinematics kin(test::model());
  ControllerParams p = fastParams();
  p.nullspace = false;
  WholeBodyController c(kin, p);
  const RobotStateData s = stateAt(test::q0Arm());
  c.setMode(ControlMode::Track);
  const Eigen::Vector3d x0 = kin.flangeWorld(s.pose, s.qArm()).translation();
  const Eigen::Vector3d dir = Eigen::Vector3d(1, -1.5, 0.3).normalized();
  c.setTrackTarget(x0 + dir, 0.05);
  const ControllerOutput& out = c.tick(input(s));
  ASSERT_EQ(out.reason, StopReason::None);
  EXPECT_DOUBLE_EQ(out.task_scale, 1.0);
  const Vector6d xdot = c.kinematics().jacobian * out.v;
  const Eigen::Vector3d expected = dir * 0.05 * (1 + p.k_x * p.dt);
  EXPECT_LT((xdot.head<3>() - expected).norm(), 1e-9);
  EXPECT_LT(xdot.tail<3>().norm(), 1e-9);
  // No wheel fighting in the command.
  EXPECT_NEAR(out.v.head<4>().dot(Eigen::Vector4d(1, 1, -1, -1)), 0.0, 1e-9);
}

TEST(WholeBodyController, NullSpaceMotionIsInTheJacobianNullSpace) {
  const WmmKinematics kin(test::model());
  ControllerParams p = fastParams();
  p.k_n = 0.7;
  p.k_x = 0;  // no position correction: the command is the null-space motion alone
  p.k_o = 0;
  WholeBodyController c(kin, p);
  RobotStateData s = stateAt(test::q0Arm());
  c.setMode(ControlMode::Reconfigure);
  for (int k = 0; k < 500; ++k) {
    const ControllerOutput& out = c.tick(input(s));
    ASSERT_GT(out.v.norm(), 1e-4);
    ASSERT_LT((c.kinematics().jacobian * out.v).norm(), 1e-12 + 1e-9 * out.v.norm());
    integrate(kin, s, out.v, p.dt);
  }
}

TEST(WholeBodyController, NullSpaceMotionLeavesTheEndEffectorStill) {
  const WmmKinematics kin(test::model());
  ControllerParams p;
  p.k_n = 0.7;
  WholeBodyController c(kin, p);
  RobotStateData s = stateAt(test::q0Arm());
  c.setMode(ControlMode::Reconfigure);
  const Eigen::Isometry3d t0 = kin.flangeWorld(s.pose, s.qArm());
  const ControllerOutput& first = c.tick(input(s));
  ASSERT_EQ(first.reason, StopReason::None);
  const double sigma0 = first.capability.sigma;
  for (int k = 0; k < 3000; ++k) {
    const ControllerOutput& out = c.tick(input(s));
    EXPECT_NEAR(out.v.head<4>().dot(Eigen::Vector4d(1, 1, -1, -1)), 0.0, 1e-9);
    integrate(kin, s, out.v, p.dt);
  }
  const Eigen::Isometry3d t1 = kin.flangeWorld(s.pose, s.qArm());
  // Second-order drift over 3 s is corrected by K_x: it stays in the micrometre range.
  EXPECT_LT((t1.translation() - t0.translation()).norm(), 1e-4);
  EXPECT_GT(c.tick(input(s)).capability.sigma, sigma0);
}

// Joint-limit avoidance (joint_limit_avoid_speed, off by default): in the null space, with the flange held, the elbow
// 1 cm inside its margin is moved off its limit by the others (and the base); without it (and with no sigma gradient,
// k_N = 0) nothing moves. The flange stays where it was either way.
TEST(WholeBodyController, JointLimitAvoidanceMovesAJointOffItsLimitInTheNullSpace) {
  const WmmKinematics kin(test::model());
  for (const double speed : {0.0, 0.5}) {
    SCOPED_TRACE(speed);
    ControllerParams p = fastParams();
    p.k_n = 0;
    p.joint_limit_avoid_speed = speed;
    WholeBodyController c(kin, p);
    const double limit = elbowBound(p);
    RobotStateData s = elbowInside(p, 0.01);
    c.setMode(ControlMode::Reconfigure);
    const Eigen::Vector3d x0 = kin.flangeWorld(s.pose, s.qArm()).translation();
    double last = s.q[4 + 3];
    for (int k = 0; k < 1000; ++k) {
      const ControllerOutput& out = c.tick(input(s));
      ASSERT_EQ(out.reason, StopReason::None);
      integrate(kin, s, out.v, p.dt);
      if (speed > 0) {
        ASSERT_LE(s.q[4 + 3], last + 1e-12) << "towards its limit at " << k;
      }
      last = s.q[4 + 3];
    }
    const double moved = (limit - 0.01) - s.q[4 + 3];
    if (speed > 0) {
      EXPECT_GT(moved, 0.05) << "the elbow stayed at its limit";
    } else {
      EXPECT_NEAR(moved, 0.0, 1e-9);
    }
    // Second-order drift of the projected motion, corrected by K_x (as NullSpaceMotionLeavesTheEndEffectorStill).
    EXPECT_LT((kin.flangeWorld(s.pose, s.qArm()).translation() - x0).norm(), 1e-4);
  }
}

TEST(WholeBodyController, JointAtItsLimitIsPinnedAndTheOthersStillDoTheTask) {
  const WmmKinematics kin(test::model());
  ControllerParams p = fastParams();
  p.nullspace = false;
  p.pinv.epsilon = 1e-3;  // no damping here: this checks the limit handling, not the damped pinv
  p.w.setOnes();  // wheels dear (1 rad/s of a wheel costs like 1 rad/s of a joint): the arm does most of the task
  WholeBodyController c(kin, p);
  RobotStateData s = elbowInside(p, 0.001);  // elbow next to its limit
  c.setMode(ControlMode::Track);
  const Eigen::Vector3d x0 = kin.flangeWorld(s.pose, s.qArm()).translation();
  // Back along the approach axis, towards the shoulder: the unconstrained solution folds the elbow into its limit.
  const Eigen::Vector3d dir = -kin.flangeWorld(s.pose, s.qArm()).linear().col(2);
  c.setTrackTarget(x0 + 0.05 * dir, 0.02);
  Vector11d lo, hi;
  int pinned_ticks = 0;
  for (int k = 0; k < 3500; ++k) {
    const ControllerOutput& out = c.tick(input(s));
    c.inputBounds(s, lo, hi);
    ASSERT_TRUE(((out.v.array() <= hi.array() + 1e-12) && (out.v.array() >= lo.array() - 1e-12)).all()) << k;
    if (out.pinned > 0) {
      ++pinned_ticks;
      // The remaining six joints still achieve the commanded task twist exactly.
      EXPECT_EQ(out.task_scale, 1.0);
      const Vector6d xd = c.kinematics().jacobian * out.v;
      const bool moving = (out.x_ref - (x0 + 0.05 * dir)).norm() > 1e-9;
      const Eigen::Vector3d expected =
          (out.x_ref - out.x) * p.k_x + (moving ? Eigen::Vector3d(dir * 0.02) : Eigen::Vector3d::Zero());
      ASSERT_LT((xd.head<3>() - expected).norm(), 1e-6 * std::max(1.0, expected.norm()))
          << k << " pinned " << out.pinned << " v " << out.v.transpose();
    }
    integrate(kin, s, out.v, p.dt);
  }
  EXPECT_GT(pinned_ticks, 0);
  EXPECT_LE(s.q[4 + 3], elbowBound(p) + 1e-6);
  EXPECT_LT((kin.flangeWorld(s.pose, s.qArm()).translation() - (x0 + 0.05 * dir)).norm(), 2e-3);
}

// The task alone would fold the elbow into its limit while the null-space motion (joint-limit avoidance here) moves
// it away: their sum is inside every bound and meets the task, so the task is not scaled. Judging the task part
// alone scaled it to zero at the bound (the flange froze 3.7 cm above its placing height in a lowering).
TEST(WholeBodyController, ANullSpaceMotionThatKeepsAJointInsideItsBoundLeavesTheTaskUnscaled) {
  const WmmKinematics kin(test::model());
  ControllerParams p = fastParams();
  p.k_n = 0;  // the avoidance alone in the null space
  p.joint_limit_avoid_speed = 0.5;
  p.pinv.epsilon = 1e-3;
  p.w.setOnes();  // the arm does most of the task (as JointAtItsLimitIsPinnedAndTheOthersStillDoTheTask)
  WholeBodyController c(kin, p);
  const double bound = elbowBound(p);
  RobotStateData s = elbowInside(p, 0.001);
  c.setMode(ControlMode::Track);
  const Eigen::Vector3d x0 = kin.flangeWorld(s.pose, s.qArm()).translation();
  const Eigen::Vector3d dir = -kin.flangeWorld(s.pose, s.qArm()).linear().col(2);
  c.setTrackTarget(x0 + 0.05 * dir, 0.02);
  Vector11d lo, hi;
  int held_by_null = 0;  // ticks whose task part alone left a bound
  for (int k = 0; k < 3500; ++k) {
    const ControllerOutput& out = c.tick(input(s));
    c.inputBounds(s, lo, hi);
    ASSERT_TRUE(((out.v.array() <= hi.array() + 1e-12) && (out.v.array() >= lo.array() - 1e-12)).all()) << k;
    ASSERT_EQ(out.task_scale, 1.0) << k;
    const Vector6d xd = c.kinematics().jacobian * out.v;
    const bool moving = (out.x_ref - (x0 + 0.05 * dir)).norm() > 1e-9;
    const Eigen::Vector3d expected =
        (out.x_ref - out.x) * p.k_x + (moving ? Eigen::Vector3d(dir * 0.02) : Eigen::Vector3d::Zero());
    ASSERT_LT((xd.head<3>() - expected).norm(), 1e-6 * std::max(1.0, expected.norm())) << k;
    if (out.pinned == 0 && s.q[4 + 3] > bound - 0.3) ++held_by_null;
    integrate(kin, s, out.v, p.dt);
  }
  EXPECT_GT(held_by_null, 0);
  EXPECT_LT((kin.flangeWorld(s.pose, s.qArm()).translation() - (x0 + 0.05 * dir)).norm(), 2e-3);
}

// null_space_exclude: a null-space motion that would take inputs out of their bounds (here a gradient 1000 times
// the paper's gain, whose projection asks the arm for more than its joint speeds) pins them at their bounds by default,
// and the task is solved again around them; with the option only the task's own solution pins (here none: the task
// alone is inside), and the null-space motion goes on among the inputs it leaves inside, scaled into the bounds. The
// task is met and every input inside its bounds either way.
TEST(WholeBodyController, NullSpaceExcludeLeavesTheNullSpaceMotionOutOfThePinning) {
  const WmmKinematics kin(test::model());
  for (const bool exclude : {false, true}) {
    SCOPED_TRACE(exclude);
    ControllerParams p = fastParams();
    p.k_n = 70;
    p.null_space_exclude = exclude;
    WholeBodyController c(kin, p);
    const RobotStateData s = stateAt(test::q0Arm());
    c.setMode(ControlMode::Track);
    c.setTrackTarget(test::position(kin, s) + Eigen::Vector3d(0.1, 0, 0), 0.05);
    const ControllerOutput& out = c.tick(input(s));
    ASSERT_EQ(out.reason, StopReason::None);
    Vector11d lo, hi;
    c.inputBounds(s, lo, hi);
    EXPECT_TRUE(((out.v.array() <= hi.array() + 1e-12) && (out.v.array() >= lo.array() - 1e-12)).all());
    EXPECT_EQ(out.task_scale, 1.0);
    const Vector6d twist = c.kinematics().jacobian * out.v;  // the commanded speed along x, no rotation
    EXPECT_NEAR(twist[0], 0.05 * (1 + p.k_x * p.dt), 1e-6);
    EXPECT_LT(twist.tail<5>().norm(), 1e-6);
    if (exclude)
      EXPECT_EQ(out.pinned, 0);
    else
      EXPECT_GT(out.pinned, 0);
  }
}

TEST(WholeBodyController, ScaleKeepsTheDirectionWhenNoSolutionFitsTheBounds) {
  Vector11d lo = -Vector11d::Ones(), hi = Vector11d::Ones();
  Vector11d dir = Vector11d::Zero();
  dir[4] = 4.0;
  dir[5] = -1.0;
  EXPECT_DOUBLE_EQ(WholeBodyController::maxScale(Vector11d::Zero(), dir, lo, hi), 0.25);
  hi[5] = 0.5;
  Vector11d base = Vector11d::Zero();
  base[4] = 0.5;
  EXPECT_DOUBLE_EQ(WholeBodyController::maxScale(base, dir, lo, hi), 0.125);
}

TEST(WholeBodyController, VelocityLimitsAreRespected) {
  const WmmKinematics kin(test::model());
  ControllerParams p = fastParams();
  p.max_ee_speed = 10;
  p.max_tracking_error = 10;
  WholeBodyController c(kin, p);
  RobotStateData s = stateAt(test::q0Arm());
  c.setMode(ControlMode::Track);
  c.setTrackTarget(kin.flangeWorld(s.pose, s.qArm()).translation() + Eigen::Vector3d(5, 0, 0), 5.0);
  for (int k = 0; k < 50; ++k) {
    const ControllerOutput& out = c.tick(input(s));
    for (int i = 0; i < 7; ++i) ASSERT_LE(std::abs(out.v[4 + i]), test::model().joints[i].velocity_limit + 1e-12);
    integrate(kin, s, out.v, p.dt);
  }
}

TEST(WholeBodyController, StaleStateGivesZeroAndResumesWithoutAStep) {
  const WmmKinematics kin(test::model());
  ControllerParams p;
  WholeBodyController c(kin, p);
  RobotStateData s = stateAt(test::q0Arm());
  c.setMode(ControlMode::Track);
  c.setTrackTarget(kin.flangeWorld(s.pose, s.qArm()).translation() + Eigen::Vector3d(0.2, 0, 0), 0.1);
  for (int k = 0; k < 300; ++k) integrate(kin, s, c.tick(input(s)).v, p.dt);
  ControllerInput in = input(s);
  in.state_age_s = 0.021;
  const Vector11d before = c.tick(input(s)).v;
  ASSERT_GT(before.norm(), 0.01);
  const ControllerOutput& stale = c.tick(in);
  EXPECT_EQ(stale.reason, StopReason::StaleState);
  // The stop ramps down at stop_accel_factor x the rate limit (no velocity step), then stays at zero.
  EXPECT_LT(stale.v.norm(), before.norm());
  EXPECT_LE((stale.v - before).tail<7>().cwiseAbs().maxCoeff(), p.stop_accel_factor * p.max_arm_accel * p.dt + 1e-12);
  for (int k = 0; k < 1000; ++k) c.tick(in);
  EXPECT_EQ(c.tick(in).v.norm(), 0.0);
  // Fresh again: the command ramps from zero at the acceleration limit.
  const ControllerOutput& resumed = c.tick(input(s));
  EXPECT_EQ(resumed.reason, StopReason::None);
  EXPECT_LE(resumed.v.tail<7>().cwiseAbs().maxCoeff(), p.max_arm_accel * p.dt + 1e-12);
}

// Anti-windup: a flange that cannot follow its reference (held still here, as a joint at its torque limit holds it)
// lets the reference run ahead by max_tracking_error, but by saturated_tracking_error only while a joint is at its
// limit, so the command that waits for the load to pass asks for k_x * 1 cm, not k_x * 5 cm (the 5 kg release's
// rebound, docs/partner.md "The swing's peaks").
TEST(WholeBodyController, ASaturatedArmsReferenceLeadsItsFlangeByTheSaturatedBoundOnly) {
  const WmmKinematics kin(test::model());
  const ControllerParams p;
  ASSERT_LT(p.saturated_tracking_error, p.max_tracking_error);
  const auto leadAfter = [&](bool saturated) {
    WholeBodyController c(kin, p);
    RobotStateData s = stateAt(test::q0Arm());
    c.setMode(ControlMode::Track);
    const Eigen::Vector3d x0 = kin.flangeWorld(s.pose, s.qArm()).translation();
    c.setTrackTarget(x0 + Eigen::Vector3d(0, 0, 0.3), 0.1);  // up, at 0.1 m/s: 0.1 m of lead after 1 s
    if (saturated) {
      s.saturated[1] = true;
      s.tau_measured[1] = s.tau_limit[1];  // at its limit, not yielding (the flange stands): momentary
    }
    double lead = 0;
    for (int k = 0; k < 1000; ++k) {
      const ControllerOutput& o = c.tick(input(s));  // the state never moves
      EXPECT_EQ(o.reason, StopReason::None) << k;
      if (saturated) {
        EXPECT_EQ(o.saturation.kind, SaturationKind::Momentary) << k;
      }
      lead = (o.x_ref - o.x).norm();
      s.utime += 1000;
      ++s.seq;
    }
    return lead;
  };
  EXPECT_NEAR(leadAfter(false), p.max_tracking_error, 1e-9);
  EXPECT_NEAR(leadAfter(true), p.saturated_tracking_error, 1e-9);
}

// After a controller stall the plant's watchdog holds the robot; the controller then meets a backlog of states that
// all say "holding" with the flange standing still. However many it answers, the command that ends the hold starts
// from rest: before, each holding state ramped the command up one rate-limit step while the reference ran ahead of
// the still flange (the clamp lets it lead by max_tracking_error, i.e. k_x * 0.05 = 2.5 m/s of feedback), and the
// flange reached 0.64 m/s when the plant took the wound-up command (faults.stall_realtime in clean-clone CI).
TEST(WholeBodyController, HoldingPlantIsAnsweredFromRestHoweverLongTheBacklog) {
  const WmmKinematics kin(test::model());
  ControllerParams p;
  WholeBodyController c(kin, p);
  RobotStateData s = stateAt(test::q0Arm());
  c.setMode(ControlMode::Track);
  const Eigen::Vector3d x0 = kin.flangeWorld(s.pose, s.qArm()).translation();
  c.setTrackTarget(x0 + Eigen::Vector3d(0, 0.1, 0), 0.1);
  for (int k = 0; k < 300; ++k) integrate(kin, s, c.tick(input(s)).v, p.dt);
  ASSERT_GT(c.tick(input(s)).v.norm(), 0.01);
  // 1000 holding states (1 s of backlog): the plant stands still.
  RobotStateData held = s;
  held.qd.setZero();
  held.holding = true;
  for (int k = 0; k < 1000; ++k) {
    const ControllerOutput& out = c.tick(input(held));
    ASSERT_EQ(out.reason, StopReason::PlantHolding);
    ASSERT_EQ(out.v.norm(), 0.0);
    held.utime += 1000;
    ++held.seq;
  }
  // The plant moves again: the first command is one rate-limit step from zero, the reference starts at the flange.
  RobotStateData moving = held;
  moving.holding = false;
  const ControllerOutput& first = c.tick(input(moving));
  EXPECT_EQ(first.reason, StopReason::None);
  EXPECT_LE(first.v.head<4>().cwiseAbs().maxCoeff(), p.max_wheel_accel * p.dt + 1e-12);
  EXPECT_LE(first.v.tail<7>().cwiseAbs().maxCoeff(), p.max_arm_accel * p.dt + 1e-12);
  EXPECT_LE((first.x_ref - first.x).norm(), p.dt * 0.1 + 1e-12);  // one tick of the 0.1 m/s track reference
  // And the stall leaves no trace: from here the controller commands exactly what a controller started afresh at the
  // held state commands (same reference, same ramp from rest), tick for tick.
  WholeBodyController fresh(kin, p);
  fresh.setMode(ControlMode::Track);
  fresh.setTrackTarget(x0 + Eigen::Vector3d(0, 0.1, 0), 0.1);
  RobotStateData f = held;
  f.holding = false;
  fresh.tick(input(f));  // the fresh controller's first tick answers the same state
  for (int k = 0; k < 500; ++k) {
    const Vector11d v = c.tick(input(moving)).v;
    const Vector11d v_fresh = fresh.tick(input(f)).v;
    ASSERT_LE((v - v_fresh).cwiseAbs().maxCoeff(), 1e-12) << "tick " << k;
    integrate(kin, moving, v, p.dt);
    integrate(kin, f, v_fresh, p.dt);
  }
}

TEST(WholeBodyController, StaleOrInvalidWrenchStopsAdmittance) {
  const WmmKinematics kin(test::model());
  WholeBodyController c(kin, ControllerParams{});
  const RobotStateData s = stateAt(test::q0Arm());
  c.setMode(ControlMode::Admittance);
  ControllerInput in = input(s);
  in.wrench_age_s = 0.025;
  EXPECT_EQ(c.tick(in).reason, StopReason::StaleWrench);
  in = input(s);
  in.wrench_utime = s.utime - 30000;  // estimate from a state 30 ms older
  EXPECT_EQ(c.tick(in).reason, StopReason::StaleWrench);
  in = input(s);
  in.wrench[2] = std::nan("");
  EXPECT_EQ(c.tick(in).reason, StopReason::StaleWrench);
  EXPECT_EQ(c.tick(input(s)).reason, StopReason::None);
}

TEST(WholeBodyController, TorqueSaturationLatchesASafeStop) {
  // No payload at q0: the static load is well inside every limit, so a saturation is momentary (ridden out: the
  // mode's commands go on) until the joint has yielded for saturation.sustain_s (its motor at the limit and the
  // joint moving against it, away from the command); then it is sustained and latches the stop.
  const WmmKinematics kin(test::model());
  const ControllerParams p;
  WholeBodyController c(kin, p);
  RobotStateData s = stateAt(test::q0Arm());
  c.setMode(ControlMode::Admittance);
  EXPECT_EQ(c.tick(input(s)).reason, StopReason::None);
  s.saturated[1] = true;
  s.tau_measured[1] = s.tau_limit[1];                    // the motor pushes up at its limit ...
  s.qd[kNumWheels + 1] = -2 * p.saturation.yield_speed;  // ... and the joint goes down: it yields
  const int ride = static_cast<int>(std::lround(p.saturation.sustain_s / p.dt)) - 1;
  for (int k = 0; k < ride; ++k) {
    const ControllerOutput& o = c.tick(input(s));
    ASSERT_EQ(o.reason, StopReason::None) << "tick " << k;
    ASSERT_EQ(o.mode, ControlMode::Admittance) << "tick " << k;
    ASSERT_EQ(o.saturation.kind, SaturationKind::Momentary) << "tick " << k;
    ASSERT_EQ(o.saturation.joint, 1);
    ASSERT_LT(o.saturation.static_ratio, p.saturation.static_ratio);
  }
  const ControllerOutput& out = c.tick(input(s));
  EXPECT_EQ(out.saturation.kind, SaturationKind::Sustained);
  EXPECT_EQ(out.reason, StopReason::TorqueSaturation);
  EXPECT_EQ(out.reason_joint, 1);
  EXPECT_EQ(out.mode, ControlMode::SafeStop);
  s.saturated[1] = false;
  s.tau_measured[1] = 0;
  s.qd[kNumWheels + 1] = 0;
  c.setMode(ControlMode::Admittance);  // a plain mode request does not clear it
  EXPECT_EQ(c.tick(input(s)).reason, StopReason::TorqueSaturation);
  // From the bus: only IDLE acknowledges the latched stop; motion needs a separate request after it.
  EXPECT_FALSE(c.requestMode(ControlMode::Admittance));
  EXPECT_FALSE(c.requestMode(ControlMode::Track));
  EXPECT_EQ(c.tick(input(s)).mode, ControlMode::SafeStop);
  EXPECT_TRUE(c.requestMode(ControlMode::Idle));
  EXPECT_EQ(c.tick(input(s)).mode, ControlMode::Idle);
  EXPECT_TRUE(c.requestMode(ControlMode::Admittance));
  EXPECT_EQ(c.tick(input(s)).reason, StopReason::None);
  EXPECT_EQ(c.tick(input(s)).mode, ControlMode::Admittance);
  // Measured torque at the limit also counts (sustained after the same time).
  s.tau_measured[3] = -40.0;
  s.qd[kNumWheels + 3] = 2 * p.saturation.yield_speed;
  for (int k = 0; k < ride; ++k) ASSERT_EQ(c.tick(input(s)).saturation.kind, SaturationKind::Momentary);
  EXPECT_EQ(c.tick(input(s)).reason, StopReason::TorqueSaturation);
}

TEST(WholeBodyController, TorqueSaturationOfAStaticLoadBeyondTheLimitLatchesAtOnce) {
  // 3 kg at the tool at q0 (the wrench estimate says so): joint 2's static load is beyond its limit, so its
  // saturation is sustained on the first saturated state. The same saturation without that payload is momentary.
  const WmmKinematics kin(test::model());
  const ControllerParams p;
  GravityOptions go;
  go.payload_kg = 3.0;
  for (const double payload : {3.0, 0.0}) {
    WholeBodyController c(kin, p);
    RobotStateData s = stateAt(test::q0Arm());
    s.tau_measured = kin.arm().gravityTorques(s.qArm(), go);
    s.tau_measured[1] = std::copysign(s.tau_limit[1], s.tau_measured[1]);  // the motor at its limit
    c.setMode(ControlMode::Reconfigure);
    ControllerInput in = input(s);
    in.wrench[2] = -payload * kGravity;
    const ControllerOutput& out = c.tick(in);
    EXPECT_EQ(out.saturation.joint, 1) << payload << " kg";
    if (payload > 0) {
      EXPECT_GE(out.saturation.static_ratio, 1.0) << "3 kg at q0 is beyond joint 2";
      EXPECT_EQ(out.saturation.kind, SaturationKind::Sustained);
      EXPECT_EQ(out.reason, StopReason::TorqueSaturation);
      EXPECT_EQ(out.mode, ControlMode::SafeStop);
    } else {
      EXPECT_LT(out.saturation.static_ratio, p.saturation.static_ratio);
      EXPECT_EQ(out.saturation.kind, SaturationKind::Momentary);
      EXPECT_EQ(out.reason, StopReason::None);
      EXPECT_EQ(out.mode, ControlMode::Reconfigure);
    }
  }
}

TEST(WholeBodyController, JointPastItsLimitAndNonFiniteStateStop) {
  const WmmKinematics kin(test::model());
  WholeBodyController c(kin, ControllerParams{});
  RobotStateData s = stateAt(test::q0Arm());
  c.setMode(ControlMode::Reconfigure);
  // Pressed into its stop (within joint_limit_tolerance of the limit) is at the limit, not past it.
  s.q[4 + 5] = test::model().joints[5].lower - 0.5 * ControllerParams{}.joint_limit_tolerance;
  EXPECT_EQ(c.tick(input(s)).reason, StopReason::None);
  s.q[4 + 5] = test::model().joints[5].lower - 0.01;
  EXPECT_EQ(c.tick(input(s)).reason, StopReason::JointLimit);
  WholeBodyController c2(kin, ControllerParams{});
  RobotStateData s2 = stateAt(test::q0Arm());
  c2.setMode(ControlMode::Reconfigure);
  s2.q[6] = std::numeric_limits<double>::infinity();
  const ControllerOutput& out = c2.tick(input(s2));
  EXPECT_EQ(out.reason, StopReason::NonFinite);
  EXPECT_TRUE(out.v.allFinite());
  EXPECT_EQ(out.v.norm(), 0.0);
}

TEST(WholeBodyController, AdmittanceMovesWithTheForce) {
  const WmmKinematics kin(test::model());
  ControllerParams p;
  WholeBodyController c(kin, p);
  RobotStateData s = stateAt(test::q0Arm());
  c.setMode(ControlMode::Admittance);
  ControllerInput in = input(s);
  const Eigen::Vector3d x0 = kin.flangeWorld(s.pose, s.qArm()).translation();
  for (int k = 0; k < 3000; ++k) {
    in = input(s);
    in.wrench[2] = 10.3;  // 10 N above the 0.3 N dead-band, upwards
    integrate(kin, s, c.tick(in).v, p.dt);
  }
  // Steady velocity f/Psi_z = 10/400 = 0.025 m/s after ~5 tau (tau = 0.5 s); displacement ~ f/Psi (t - tau)
  const double dz = kin.flangeWorld(s.pose, s.qArm()).translation().z() - x0.z();
  EXPECT_NEAR(dz, 10.0 / 400.0 * (3.0 - 0.5), 3e-3);
}

TEST(WholeBodyController, TorqueSaturationDescendsTheGravityTorqueGradientThenHolds) {
  // 3 kg at the tool at q0: joint 2 is past its limit (the plant's case in faults.saturation). The unit model moves
  // every joint as commanded (no motor limit), so the descent is seen as the controller means it: it lowers the cost
  // sum (tau_i / limit_i)^4 along each command, within the flange speed bound and the rate limit, until every
  // |tau| / limit is under the clear ratio, and then holds (zero command).
  const WmmKinematics kin(test::model());
  ControllerParams p;
  p.saturation_descent = true;
  WholeBodyController c(kin, p);
  RobotStateData s = stateAt(test::q0Arm());
  GravityOptions go;
  go.payload_kg = 3.0;
  const auto loadTorques = [&](RobotStateData& st) {
    st.tau_measured = kin.arm().gravityTorques(st.qArm(), go);
    for (int i = 0; i < kNumArmJoints; ++i) st.saturated[i] = std::abs(st.tau_measured[i]) >= st.tau_limit[i];
  };
  const auto cost = [&](const Vector7d& q) {
    const Vector7d tau = kin.arm().gravityTorques(q, go);
    double cst = 0;
    for (int i = 0; i < kNumArmJoints; ++i) cst += std::pow(tau[i] / s.tau_limit[i], 4);
    return cst;
  };
  loadTorques(s);
  ASSERT_TRUE(s.saturated[1]) << "3 kg at q0 must saturate joint 2 for this test";
  c.setMode(ControlMode::Reconfigure);
  ControllerInput in = input(s);
  in.wrench[2] = -3.0 * kGravity;  // the payload's weight on the flange
  Vector11d v_prev = Vector11d::Zero();
  int k = 0;
  for (; k < 20000; ++k) {
    in.state = s;
    const ControllerOutput& out = c.tick(in);
    ASSERT_EQ(out.reason, StopReason::TorqueSaturation);
    ASSERT_EQ(out.mode, ControlMode::SafeStop);
    EXPECT_EQ(out.v.head<4>().norm(), 0.0);  // the base holds
    // Rate limit (no step; the final stop ramps at stop_accel_factor times it, as every stop) and the flange speed
    // bound.
    EXPECT_LE((out.v - v_prev).cwiseAbs().maxCoeff(), p.stop_accel_factor * p.max_arm_accel * p.dt + 1e-12);
    EXPECT_LE((c.kinematics().jacobian.topRows<3>() * out.v).norm(), p.descent_speed + 1e-9);
    const Vector7d va = out.v.tail<7>();
    if (va.norm() > 1e-9) {
      const Vector7d q = s.qArm();
      EXPECT_LT(cost(q + 1e-6 * va.normalized()), cost(q)) << "tick " << k;
    }
    v_prev = out.v;
    if (k > 10 && out.v.norm() == 0.0) break;
    integrate(kin, s, out.v, p.dt);
    loadTorques(s);
  }
  ASSERT_LT(k, 20000) << "the descent never ended";
  for (int i = 0; i < kNumArmJoints; ++i)
    EXPECT_LT(std::abs(s.tau_measured[i]) / s.tau_limit[i], p.descent_clear_ratio) << "joint " << i + 1;
  // With the descent off the stop is a zero command at once.
  ControllerParams off;
  off.saturation_descent = false;
  WholeBodyController c2(kin, off);
  RobotStateData s2 = stateAt(test::q0Arm());
  loadTorques(s2);
  c2.setMode(ControlMode::Reconfigure);
  ControllerInput in2 = input(s2);
  in2.wrench[2] = -3.0 * kGravity;
  EXPECT_EQ(c2.tick(in2).v.norm(), 0.0);
}

// Whole-body controller: task scaling inside tick when the task alone is infeasible. The header's contract: "Limits
// are enforced by scaling the null-space part first and the task part only if it alone violates a bound, so the task
// direction is never distorted." These tests FAIL against the current whole_body_controller.cpp: when more inputs
// are pinned than the task's redundancy (11 - 6), the pinned solution bends the task (direction error, unrequested
// rotation) instead of scaling it (see the report of issue 17 for the fix).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "cocarry/control/whole_body_controller.hpp"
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

}  // namespace

// ---------------------------------------------------------------------------------------------------------------
// Task scaling inside tick
// ---------------------------------------------------------------------------------------------------------------

// A task no input combination can follow within the bounds (2 m/s at the flange when the arm may use 2 % of its
// joint speed and the wheels 2 % of theirs): the header's contract is that the task part is then scaled as a whole,
// keeping its direction (task_scale < 1, null_scale 0), and that every input stays within its bounds.
TEST(WholeBodyControllerLimits, InfeasibleTaskIsScaledKeepingItsDirection) {
  const WmmKinematics kin(test::model());
  ControllerParams p = fastParams();
  p.velocity_fraction = 0.02;
  p.max_ee_speed = 2.0;
  p.max_tracking_error = 1.0;
  p.k_x = 0;  // the twist asked is then exactly xdot_d: the direction can be compared directly
  WholeBodyController c(kin, p);
  const RobotStateData s = stateAt(test::q0Arm());
  const Eigen::Vector3d dir = Eigen::Vector3d(1.0, -0.5, 0.8).normalized();
  c.setMode(ControlMode::Track);
  c.setTrackTarget(position(kin, s) + dir, 2.0);
  const ControllerOutput& out = c.tick(input(s));
  ASSERT_EQ(out.reason, StopReason::None);
  Vector11d lo, hi;
  c.inputBounds(s, lo, hi);
  EXPECT_TRUE(((out.v.array() <= hi.array() + 1e-12) && (out.v.array() >= lo.array() - 1e-12)).all());
  const Vector6d twist = c.kinematics().jacobian * out.v;
  std::printf("[ wbc ] infeasible task: task_scale %.4f null_scale %.4f pinned %d, twist %s\n", out.task_scale,
              out.null_scale, out.pinned, [&] {
                static char b[160];
                std::snprintf(b, sizeof b, "%.4f %.4f %.4f | %.4f %.4f %.4f", twist[0], twist[1], twist[2], twist[3],
                              twist[4], twist[5]);
                return b;
              }());
  EXPECT_LT(out.task_scale, 1.0);
  EXPECT_EQ(out.null_scale, 0.0);
  // Direction kept: the achieved twist is task_scale times the asked one (position 2 m/s along dir, no rotation).
  Vector6d asked;
  asked << 2.0 * dir, Eigen::Vector3d::Zero();
  EXPECT_LT((twist - out.task_scale * asked).norm(), 1e-6 * asked.norm())
      << "achieved " << twist.transpose() << " asked " << asked.transpose();
}

// The realistic case of the same contract: default parameters, a blocked flange (the plant does not follow), a
// 0.5 m/s track. The reference leads by max_tracking_error after 100 ticks, so the task asks 0.5 + K_x 0.05 = 3 m/s
// and no rotation (the orientation error stays zero). Whatever the limits allow, the command must not rotate the
// flange nor bend the direction of its translation.
TEST(WholeBodyControllerLimits, BlockedFlangeWithDefaultParamsIsNeverCommandedToRotate) {
  const WmmKinematics kin(test::model());
  const ControllerParams p;
  WholeBodyController c(kin, p);
  const RobotStateData s = stateAt(test::q0Arm());
  const Eigen::Vector3d dir = Eigen::Vector3d(1.0, -0.5, 0.8).normalized();
  c.setMode(ControlMode::Track);
  c.setTrackTarget(position(kin, s) + dir, 0.5);
  double worst_rot = 0, worst_angle = 0;
  for (int k = 0; k < 700; ++k) {
    const ControllerOutput& out = c.tick(input(s));
    ASSERT_EQ(out.reason, StopReason::None);
    const Vector6d twist = c.kinematics().jacobian * out.v;
    const Eigen::Vector3d asked = dir * 0.5 + p.k_x * (out.x_ref - out.x);
    worst_rot = std::max(worst_rot, twist.tail<3>().norm());
    worst_angle = std::max(
        worst_angle, std::acos(std::min(1.0, twist.head<3>().dot(asked) / (twist.head<3>().norm() * asked.norm()))));
  }
  std::printf("[ wbc ] blocked flange: worst commanded rotation %.4f rad/s, worst direction error %.2f deg\n",
              worst_rot, worst_angle * 180 / M_PI);
  EXPECT_LT(worst_rot, 1e-6);
  EXPECT_LT(worst_angle, 1e-6);
}

// The plant at rest in contact with the ground (issue 16): the measured joint torques are steady and equal to the
// static torques of the model for the contact forces the plant reports, tau = g(q) - sum_i J_i^T F_i.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "cocarry/model/arm_kinematics.hpp"
#include "cocarry/model/wmm_kinematics.hpp"
#include "cocarry/sim/plant.hpp"

using namespace cocarry;
using namespace cocarry::sim;

namespace {

constexpr double kG = 9.81;

PlantConfig quietConfig() {
  PlantConfig c;
  c.ft_force_noise = 0;
  c.ft_torque_noise = 0;
  c.handle_force_noise = 0;
  return c;
}

// Static joint torques for the plant's configuration and its reported ground contacts: the motors hold gravity
// (arm, tool, a rigidly held payload at the tool point) minus what the ground carries. A contact wrench (f, m about
// the task-frame origin) on link i loads joint j <= i with z_j . (m - p_j x f).
Vector7d staticTorques(const Plant& p, double rigid_payload_kg) {
  const PlantSample& s = p.sample();
  WmmState ws;
  p.kinematics().compute(s.pose, Vector7d(s.q.tail<7>()), ws);
  Vector7d tau = p.kinematics().arm().gravityTorques(ws.arm, GravityOptions{true, rigid_payload_kg, kG});
  std::array<Vector6d, 7> w = s.truth.ground_wrench_link;
  if (rigid_payload_kg > 0) w[6] += s.truth.ground_wrench_object;  // held rigidly: its contacts load the last link
  for (int j = 0; j < 7; ++j) {
    const Eigen::Vector3d pj = ws.arm_base_world * ws.arm.joint_pos[j];
    const Eigen::Vector3d zj = ws.arm_base_world.linear() * ws.arm.joint_axis[j];
    for (int i = j; i < 7; ++i)
      tau[j] -= zj.dot(Eigen::Vector3d(w[i].tail<3>() - pj.cross(Eigen::Vector3d(w[i].head<3>()))));
  }
  return tau;
}

struct RestStats {
  double max_tick_change = 0;   // max over joints and ticks of |tau_k - tau_{k-1}| [N m]
  double max_static_error = 0;  // max over joints and ticks of |tau - staticTorques| [N m]
  double max_joint_speed = 0;   // [rad/s]
  int min_contact_points = 1 << 30;
  int sign_changes = 0;  // of any joint's torque between consecutive ticks (|tau| > 0.5 N m)
  Vector7d tau_last = Vector7d::Zero(), static_last = Vector7d::Zero();
};

RestStats observeRest(Plant& p, const PlantInput& in, int ticks, double rigid_payload_kg) {
  RestStats r;
  Vector7d prev = p.sample().tau_measured;
  for (int k = 0; k < ticks; ++k) {
    p.step(in);
    const PlantSample& s = p.sample();
    const Vector7d tau = s.tau_measured;
    const Vector7d ref = staticTorques(p, rigid_payload_kg);
    r.max_tick_change = std::max(r.max_tick_change, (tau - prev).cwiseAbs().maxCoeff());
    r.max_static_error = std::max(r.max_static_error, (tau - ref).cwiseAbs().maxCoeff());
    r.max_joint_speed = std::max(r.max_joint_speed, s.qd.tail<7>().cwiseAbs().maxCoeff());
    r.min_contact_points = std::min(r.min_contact_points, s.truth.ground_contact_points);
    for (int i = 0; i < 7; ++i)
      if (std::abs(tau[i]) > 0.5 && std::abs(prev[i]) > 0.5 && tau[i] * prev[i] < 0) ++r.sign_changes;
    prev = tau;
    r.tau_last = tau;
    r.static_last = ref;
  }
  return r;
}

void print(const char* label, const RestStats& r) {
  std::printf(
      "[%s] max tick-to-tick change %.3e N m, max |tau - static| %.3e N m, max |qd| %.2e rad/s, "
      "contact points >= %d, sign changes %d\n",
      label, r.max_tick_change, r.max_static_error, r.max_joint_speed, r.min_contact_points, r.sign_changes);
  std::printf("[%s] tau    = %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f\n", label, r.tau_last[0], r.tau_last[1],
              r.tau_last[2], r.tau_last[3], r.tau_last[4], r.tau_last[5], r.tau_last[6]);
  std::printf("[%s] static = %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f\n", label, r.static_last[0], r.static_last[1],
              r.static_last[2], r.static_last[3], r.static_last[4], r.static_last[5], r.static_last[6]);
}

// Bounds (see RELIABILITY.md, "The plant in contact"). At rest the physical torques are constant: what changes
// between ticks is the solver's rounding (single-precision Bullet: impulses up to 40 N m x 1 ms solved to a relative
// 1e-5 or so, i.e. 1e-3 N m at the largest joint, ten times that for the condition of a contact LCP) and the
// gravity torque's change with the residual motion (dg/dq ~ 50 N m/rad x 1e-4 rad/s x 1 ms, negligible).
constexpr double kMaxTickChange = 0.01;  // [N m]
// The static balance holds for a solution at rest up to the same rounding and the contact's position correction
// (a few 1e-5 m of penetration removed over many steps: a velocity change of 1e-5 m/s per step on the payload,
// 3 kg x 1e-5 m/s / 1 ms = 0.03 N at a 0.8 m lever).
constexpr double kMaxStaticError = 0.05;  // [N m]
constexpr int kTwoSeconds = 2000;         // ticks at dt = 1 ms

}  // namespace

// (a) The force-capability case: 3 kg at q0 saturates joint 2 (40 N m); the arm collapses until the payload rests on
// the ground, and stays there.
TEST(PlantContact, Collapse3kgAtQ0RestsOnTheGroundWithSteadyStaticTorques) {
  Plant p(quietConfig());
  PlantInput still;
  for (int k = 0; k < 200; ++k) p.step(still);
  p.attachObject(3.0, false);
  for (int k = 0; k < 2500; ++k) p.step(still);  // falls for about 1 s, then rests
  const RestStats r = observeRest(p, still, kTwoSeconds, 3.0);
  print("3 kg at q0, at rest", r);
  const PlantSample& s = p.sample();
  EXPECT_GT(r.min_contact_points, 0) << "the payload rests on the ground";
  EXPECT_GT(s.truth.ground_wrench_object[2], 1.0) << "the ground carries part of the load";
  EXPECT_LT(r.max_joint_speed, 1e-3);
  EXPECT_LT(s.flange_world.translation().z(), 0.0) << "the arm collapsed";
  EXPECT_EQ(r.sign_changes, 0);
  EXPECT_LT(r.max_tick_change, kMaxTickChange);
  EXPECT_LT(r.max_static_error, kMaxStaticError);
  EXPECT_EQ(s.solver_fallbacks, 0);
}

// (b) The bare gripper pressed on the ground: joint 2 lowers the arm at 0.05 rad/s until the gripper meets the
// ground, pushes on for 50 ms (about 1.5 mm into the contact's compliance), then every joint holds still: the arm
// keeps pressing with what the contact's spring returns, held by the motors.
TEST(PlantContact, GripperPressedOnTheGroundGivesSteadyStaticTorques) {
  Plant p(quietConfig());
  PlantInput down;
  down.v_ref[5] = 0.05;  // arm joint 2: lowers the flange at q0
  for (int k = 0; k < 40000 && p.sample().truth.ground_wrench_link[6][2] <= 0; ++k) p.step(down);
  ASSERT_GT(p.sample().truth.ground_wrench_link[6][2], 0.0)
      << "the gripper never met the ground: q2 = " << p.sample().q[5] << " rad";
  for (int k = 0; k < 50; ++k) p.step(down);
  const PlantInput still;
  for (int k = 0; k < 500; ++k) p.step(still);  // settle
  const RestStats r = observeRest(p, still, kTwoSeconds, 0.0);
  print("gripper pressed on the ground", r);
  const PlantSample& s = p.sample();
  std::printf("[gripper pressed on the ground] ground force on the last link %.2f %.2f %.2f N\n",
              s.truth.ground_wrench_link[6][0], s.truth.ground_wrench_link[6][1], s.truth.ground_wrench_link[6][2]);
  EXPECT_GT(r.min_contact_points, 0);
  EXPECT_GT(s.truth.ground_wrench_link[6][2], 5.0) << "the gripper presses on the ground";
  for (int i = 0; i < 7; ++i) EXPECT_FALSE(s.saturated[i]) << "joint " << i + 1;
  EXPECT_LT(r.max_joint_speed, 1e-3);
  EXPECT_EQ(r.sign_changes, 0);
  EXPECT_LT(r.max_tick_change, kMaxTickChange);
  EXPECT_LT(r.max_static_error, kMaxStaticError);
  EXPECT_EQ(s.solver_fallbacks, 0);
}

// Without contact the readout is zero, and the held payload's statics are those of the model (no regression).
TEST(PlantContact, NoContactReadsZeroAndFreeStaticsHold) {
  Plant p(quietConfig());
  p.attachObject(1.0, false);
  for (int k = 0; k < 300; ++k) p.step(PlantInput());
  const RestStats r = observeRest(p, PlantInput(), 500, 1.0);
  print("1 kg at q0, free", r);
  EXPECT_EQ(p.sample().truth.ground_contact_points, 0);
  EXPECT_EQ(p.sample().truth.ground_wrench_object.norm(), 0.0);
  for (const auto& w : p.sample().truth.ground_wrench_link) EXPECT_EQ(w.norm(), 0.0);
  EXPECT_LT(r.max_static_error, 1e-3);
}

#include "cocarry/bus/convert.hpp"

namespace cocarry::bus {

RobotStateData fromMessage(const robot_state_t& m) {
  RobotStateData s;
  s.utime = m.utime;
  s.seq = m.seq;
  for (int i = 0; i < kNumInputs; ++i) {
    s.q[i] = m.q[i];
    s.qd[i] = m.qd[i];
  }
  s.pose = PlatformPose{m.platform_pose[0], m.platform_pose[1], m.platform_pose[2]};
  s.twist = Eigen::Vector3d(m.platform_twist[0], m.platform_twist[1], m.platform_twist[2]);
  for (int i = 0; i < kNumArmJoints; ++i) {
    s.tau_measured[i] = m.tau_measured[i];
    s.tau_limit[i] = m.tau_limit[i];
    s.saturated[i] = m.saturated[i];
  }
  s.holding = m.holding;
  s.pivot_encoder = Eigen::Vector2d(m.pivot_encoder[0], m.pivot_encoder[1]);
  s.pivot_encoder_valid = m.pivot_encoder_valid;
  return s;
}

robot_state_t toMessage(const RobotStateData& s, const Eigen::Isometry3d& flange_world, int8_t plant_mode,
                        int64_t last_command_seq) {
  robot_state_t m{};
  m.utime = s.utime;
  m.seq = s.seq;
  m.last_command_seq = last_command_seq;
  copyTo(m.q, s.q);
  copyTo(m.qd, s.qd);
  m.platform_pose[0] = s.pose.x;
  m.platform_pose[1] = s.pose.y;
  m.platform_pose[2] = s.pose.yaw;
  copyTo(m.platform_twist, s.twist);
  copyTo(m.tau_measured, s.tau_measured);
  copyTo(m.tau_limit, s.tau_limit);
  for (int i = 0; i < kNumArmJoints; ++i) m.saturated[i] = s.saturated[i];
  m.plant_mode = plant_mode;
  m.holding = s.holding;
  const Eigen::Quaterniond q(flange_world.linear());
  m.ee_pose_task[0] = flange_world.translation().x();
  m.ee_pose_task[1] = flange_world.translation().y();
  m.ee_pose_task[2] = flange_world.translation().z();
  m.ee_pose_task[3] = q.w();
  m.ee_pose_task[4] = q.x();
  m.ee_pose_task[5] = q.y();
  m.ee_pose_task[6] = q.z();
  m.pivot_encoder[0] = s.pivot_encoder.x();
  m.pivot_encoder[1] = s.pivot_encoder.y();
  m.pivot_encoder_valid = s.pivot_encoder_valid;
  return m;
}

Vector6d wrenchFromMessage(const wrench_estimate_t& m) {
  Vector6d w;
  w << m.force[0], m.force[1], m.force[2], m.torque[0], m.torque[1], m.torque[2];
  return w;
}

}  // namespace cocarry::bus

#pragma once
// Inputs for whole-body controller tests: a state at an arm configuration, its controller input with a fresh wrench,
// and the kinematic integration of a command (the plant's motion without dynamics).
#include "cocarry/control/whole_body_controller.hpp"
#include "test_util.hpp"

namespace cocarry::test {

inline RobotStateData stateAt(const Vector7d& q_arm, PlatformPose pose = {}) {
  RobotStateData s;
  s.utime = 1000000;
  s.seq = 1;
  s.q.tail<7>() = q_arm;
  s.pose = pose;
  s.tau_limit = model().effortLimits();
  return s;
}

inline ControllerInput input(const RobotStateData& s) {
  ControllerInput in;
  in.state = s;
  in.wrench_valid = true;
  in.wrench_utime = s.utime;
  return in;
}

inline Eigen::Vector3d position(const WmmKinematics& kin, const RobotStateData& s) {
  return kin.flangeWorld(s.pose, s.qArm()).translation();
}

inline void integrate(const WmmKinematics& k, RobotStateData& s, const Vector11d& v, double dt) {
  s.pose = k.integratePlatform(s.pose, v.head<4>(), dt);
  s.q += v * dt;
  s.qd = v;
  s.utime += static_cast<int64_t>(dt * 1e6);
  ++s.seq;
}

}  // namespace cocarry::test

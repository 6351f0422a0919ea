#pragma once
// The robot state as the library sees it (no LCM): what a plant or hardware bridge reports each tick.
#include <array>

#include "cocarry/model/wmm_kinematics.hpp"

namespace cocarry {

struct RobotStateData {
  int64_t utime = 0;  // plant clock [us]
  int64_t seq = -1;
  Vector11d q = Vector11d::Zero();                  // wheels 0..3 [rad], arm 4..10 [rad]
  Vector11d qd = Vector11d::Zero();                 // [rad/s]
  PlatformPose pose;                                // task frame
  Eigen::Vector3d twist = Eigen::Vector3d::Zero();  // [m/s, m/s, rad/s] task frame
  Vector7d tau_measured = Vector7d::Zero();         // [N m]
  Vector7d tau_limit = Vector7d::Zero();            // [N m]
  std::array<bool, kNumArmJoints> saturated{};
  bool holding = false;
  Eigen::Vector2d pivot_encoder = Eigen::Vector2d::Zero();  // object axis azimuth, elevation in the tool frame [rad]
  bool pivot_encoder_valid = false;

  Vector7d qArm() const { return q.tail<kNumArmJoints>(); }
  Vector7d qdArm() const { return qd.tail<kNumArmJoints>(); }
};

}  // namespace cocarry

#pragma once
// Whole-body kinematics of the wheeled mobile manipulator in the task frame.
// Inputs are the 11 WMM rates v = [wheel FL, FR, RL, RR, arm q1..q7]; J = [J_b G(phi), J_m].
#include "cocarry/model/arm_kinematics.hpp"
#include "cocarry/model/mecanum.hpp"

namespace cocarry {

struct PlatformPose {
  double x = 0, y = 0, yaw = 0;  // [m, m, rad] in the task frame
};

struct WmmState {
  ArmState arm;                      // arm-base frame quantities
  Eigen::Isometry3d arm_base_world;  // arm base in the task frame
  Eigen::Isometry3d flange_world;    // flange in the task frame
  Eigen::Isometry3d tool_world;      // tool frame in the task frame
  Matrix6x7d arm_jacobian_base;      // J_m in the arm-base frame (flange)
  Matrix6x11d jacobian;              // whole-body pose Jacobian in the task frame (flange)
};

class WmmKinematics {
 public:
  explicit WmmKinematics(const RobotModel& model);

  /// One pass: FK, arm Jacobian, whole-body Jacobian (6x11, linear rows first).
  void compute(const PlatformPose& pose, const Vector7d& q_arm, WmmState& s) const;
  Eigen::Isometry3d flangeWorld(const PlatformPose& pose, const Vector7d& q_arm) const;

  const ArmKinematics& arm() const { return arm_; }
  const Mecanum& mecanum() const { return mecanum_; }
  const RobotModel& model() const { return arm_.model(); }

  /// Integrates the platform pose over dt from wheel rates (exact for constant body twist).
  PlatformPose integratePlatform(const PlatformPose& p, const Eigen::Vector4d& wheel_rates, double dt) const;

 private:
  ArmKinematics arm_;
  Mecanum mecanum_;
};

}  // namespace cocarry

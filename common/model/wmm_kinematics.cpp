#include "cocarry/model/wmm_kinematics.hpp"

#include <cmath>

namespace cocarry {

WmmKinematics::WmmKinematics(const RobotModel& model) : arm_(model), mecanum_(model.wheels) {}

void WmmKinematics::compute(const PlatformPose& pose, const Vector7d& q_arm, WmmState& s) const {
  arm_.forward(q_arm, s.arm);
  Eigen::Isometry3d platform = Eigen::Isometry3d::Identity();
  platform.linear() = Eigen::AngleAxisd(pose.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  platform.translation() = Eigen::Vector3d(pose.x, pose.y, 0.0);
  s.arm_base_world = platform * model().platform_to_arm_base;
  s.flange_world = s.arm_base_world * s.arm.flange;
  s.tool_world = s.arm_base_world * s.arm.tool;
  s.arm_jacobian_base = arm_.flangeJacobian(s.arm);

  const Eigen::Matrix3d rb = s.arm_base_world.linear();
  s.jacobian.block<3, 7>(0, 4) = rb * s.arm_jacobian_base.topRows<3>();
  s.jacobian.block<3, 7>(3, 4) = rb * s.arm_jacobian_base.bottomRows<3>();

  // Platform: planar twist [xdot, ydot, phidot] -> flange twist, then G maps wheel rates to the planar twist.
  Eigen::Matrix<double, 6, 3> jb = Eigen::Matrix<double, 6, 3>::Zero();
  const Eigen::Vector3d& pe = s.flange_world.translation();
  jb(0, 0) = 1;
  jb(1, 1) = 1;
  jb(0, 2) = -(pe.y() - pose.y);
  jb(1, 2) = pe.x() - pose.x;
  jb(5, 2) = 1;
  s.jacobian.block<6, 4>(0, 0) = jb * mecanum_.G(pose.yaw);
}

Eigen::Isometry3d WmmKinematics::flangeWorld(const PlatformPose& pose, const Vector7d& q_arm) const {
  WmmState s;
  compute(pose, q_arm, s);
  return s.flange_world;
}

PlatformPose WmmKinematics::integratePlatform(const PlatformPose& p, const Eigen::Vector4d& wheel_rates,
                                              double dt) const {
  const Eigen::Vector3d body = mecanum_.forwardMatrix() * wheel_rates;  // vx, vy (body), wz
  const double dth = body.z() * dt;
  // Exact integration of a constant body twist (SE(2) exponential).
  double a, b;
  if (std::abs(dth) < 1e-9) {
    a = dt * (1 - dth * dth / 6.0);
    b = dt * dth / 2.0;
  } else {
    a = std::sin(dth) / body.z();
    b = (1 - std::cos(dth)) / body.z();
  }
  const double dx_b = a * body.x() - b * body.y();
  const double dy_b = b * body.x() + a * body.y();
  const double c = std::cos(p.yaw), s = std::sin(p.yaw);
  PlatformPose out;
  out.x = p.x + c * dx_b - s * dy_b;
  out.y = p.y + s * dx_b + c * dy_b;
  out.yaw = p.yaw + dth;
  return out;
}

}  // namespace cocarry

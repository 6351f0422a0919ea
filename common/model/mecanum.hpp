#pragma once
// Mecanum platform kinematics (4 wheels FL, FR, RL, RR; rollers in the "X" pattern; see the URDF header).
#include <Eigen/Core>

#include "cocarry/model/robot_model.hpp"

namespace cocarry {

using Matrix3x4d = Eigen::Matrix<double, 3, 4>;
using Matrix4x3d = Eigen::Matrix<double, 4, 3>;

class Mecanum {
 public:
  explicit Mecanum(const WheelGeometry& w);
  /// Body twist [vx, vy, wz] (platform frame) from wheel rates: M (3x4).
  const Matrix3x4d& forwardMatrix() const { return m_; }
  /// Wheel rates from a body twist: the inverse kinematics (4x3), with M * inverse = I.
  const Matrix4x3d& inverseMatrix() const { return inv_; }
  /// G(phi): wheel rates -> [xdot, ydot, phidot] in the task frame.
  Matrix3x4d G(double yaw) const;
  /// The wheel-fighting mode: unit vector spanning null(M).
  Eigen::Vector4d fightingMode() const { return Eigen::Vector4d(1, 1, -1, -1) / 2.0; }

 private:
  Matrix3x4d m_;
  Matrix4x3d inv_;
};

}  // namespace cocarry

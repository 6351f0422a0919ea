#pragma once
// Rigid-body mass properties for the plant: lumping bodies (parallel-axis theorem) and principal axes.
// Bullet's btMultiBody stores a diagonal inertia per link, in a link frame centred at the COM: every URDF
// inertia tensor is therefore rotated to its principal axes and the Bullet link frame rotated with it.
#include <Eigen/Geometry>

#include "cocarry/model/robot_model.hpp"

namespace cocarry::sim {

/// `body` (given in frame B) expressed in frame A, where `a_from_b` maps B coordinates to A coordinates.
PointMass transformed(const PointMass& body, const Eigen::Isometry3d& a_from_b);

/// Two bodies in the same frame lumped into one: total mass, common COM, inertia about it (parallel axis).
PointMass combined(const PointMass& a, const PointMass& b);

struct PrincipalInertia {
  Eigen::Vector3d moments = Eigen::Vector3d::Zero();   // principal moments [kg m^2], ascending
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  // proper rotation; columns = principal axes
};

/// inertia = axes * diag(moments) * axes^T with det(axes) = +1. Throws ModelError for a non-symmetric,
/// non-finite or not positive semi-definite tensor (what you name is put in the message).
PrincipalInertia principalAxes(const Eigen::Matrix3d& inertia, const std::string& what);

}  // namespace cocarry::sim

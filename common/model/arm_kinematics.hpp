#pragma once
// Forward kinematics, geometric Jacobian and gravity torques of the 7-DOF arm, in the arm-base frame.
// Built once from a RobotModel (the URDF); evaluations allocate nothing. At construction every joint's fixed
// transform is folded into fixed-size 3x3 factors (origin * Rodrigues terms), so one joint of FK is a sincos, one
// 3x3 combination and one 3x3 product.
#include "cocarry/model/robot_model.hpp"
#include "cocarry/util/limits.hpp"

namespace cocarry {

/// Everything one pass over the chain gives, in the arm-base frame.
struct ArmState {
  std::array<Eigen::Vector3d, kNumArmJoints> joint_pos;    // joint origins [m]
  std::array<Eigen::Vector3d, kNumArmJoints> joint_axis;   // unit axes
  std::array<Eigen::Isometry3d, kNumArmJoints> link_pose;  // child link frames
  Eigen::Isometry3d flange = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
};

struct GravityOptions {
  bool include_tool = true;  // sensor + gripper bodies from the URDF
  double payload_kg = 0.0;   // point mass at the tool frame [kg]
  double g = kGravity;       // [m/s^2], acting along -z of the arm base (upright mount)
};

class ArmKinematics {
 public:
  explicit ArmKinematics(const RobotModel& model);

  void forward(const Vector7d& q, ArmState& s) const;
  Eigen::Isometry3d flangePose(const Vector7d& q) const;
  /// Geometric Jacobian of the flange (rows: linear then angular velocity, arm-base frame).
  Matrix6x7d flangeJacobian(const ArmState& s) const;
  /// Geometric Jacobian of a point given in the arm-base frame.
  Matrix6x7d pointJacobian(const ArmState& s, const Eigen::Vector3d& point) const;
  /// Joint torques the motors must supply to hold the arm still against gravity [N m].
  /// With `lever`, also h_i = sum_{j>=i} m_j (c_j - p_i) (every mass beyond joint i, about joint i's origin), so
  /// that tau_i = axis_i . (h_i x g_up): what the analytic gradients of gravity-dependent costs need.
  Vector7d gravityTorques(const ArmState& s, const GravityOptions& opt,
                          std::array<Eigen::Vector3d, kNumArmJoints>* lever = nullptr) const;
  Vector7d gravityTorques(const Vector7d& q, const GravityOptions& opt) const;

  const RobotModel& model() const { return model_; }

 private:
  RobotModel model_;
  // Joint i's transform from its parent link at angle q: rotation R_o Rot(k, q) = B0 + sin q B1 + (1 - cos q) B2
  // with B0 = R_o, B1 = R_o [k]x, B2 = R_o [k]x^2 (Rodrigues), translation origin_pos_; axis in the parent frame R_o k.
  std::array<Eigen::Matrix3d, kNumArmJoints> b0_, b1_, b2_;
  std::array<Eigen::Vector3d, kNumArmJoints> origin_pos_;
  std::array<Eigen::Vector3d, kNumArmJoints> parent_axis_;
  Eigen::Matrix3d flange_rot_, tool_rot_;
  Eigen::Vector3d flange_pos_, tool_pos_;
  PointMass tool_lumped_;  // tool bodies lumped in the last link's frame
};

}  // namespace cocarry

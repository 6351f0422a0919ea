#pragma once
// Forward kinematics, geometric Jacobian and gravity torques of the 7-DOF arm, in the arm-base frame.
// Built once from a RobotModel (the URDF); evaluations allocate nothing. At construction every joint's fixed
// transform is folded into fixed-size factors in "axis frames" (each link frame turned so that its joint axis is z:
// G_i = R_i A_i with A_i e_z = k_i), so that one joint of FK is G_i = (G_{i-1} C_i) Rz(q_i): one 3x3 product and a
// rotation of two columns; the joint axis in the base frame is then G_i's third column. For the URDF's z-axis joints
// A_i = I and G_i is the link frame itself.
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
  /// Fast path of forward() + flangeJacobian(): the flange pose and its geometric Jacobian from one pass that keeps
  /// only what they need (no link poses, no tool frame). Equal to the full path to rounding (test:
  /// ArmKinematics.FastFlangeJacobianEqualsTheFullPathAndTheUrdfChain).
  void flangePoseAndJacobian(const Vector7d& q, Eigen::Isometry3d& flange, Matrix6x7d& j) const;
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
  friend struct ArmKernels;  // the FK passes (portable and AVX2 builds), arm_kinematics.cpp
  RobotModel model_;
  // Joint i in axis frames (A_{-1} = I): G_i = G_{i-1} C_i Rz(q_i) with C_i = A_{i-1}^T R_o,i A_i, and the joint
  // origin p_i = p_{i-1} + G_{i-1} d_i with d_i = A_{i-1}^T o_i. The link rotation is R_i = G_i A_i^T (A_i = I for a
  // joint whose axis is +z, the URDF's case: then no product).
  std::array<Eigen::Matrix3d, kNumArmJoints> c_;
  std::array<Eigen::Vector3d, kNumArmJoints> d_;
  std::array<Eigen::Matrix3d, kNumArmJoints> a_t_;  // A_i^T
  std::array<bool, kNumArmJoints> a_identity_{};
  // Flange and tool in the last axis frame: R = G_6 A_6^T R_x, p = p_6 + G_6 A_6^T o_x.
  Eigen::Matrix3d flange_rot_, tool_rot_;
  Eigen::Vector3d flange_pos_, tool_pos_;
  PointMass tool_lumped_;  // tool bodies lumped in the last link's frame
};

}  // namespace cocarry

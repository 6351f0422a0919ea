#include "model/arm_kinematics.hpp"

namespace cocarry {
namespace {
// Rodrigues rotation about a unit axis.
inline Eigen::Matrix3d axisRotation(const Eigen::Vector3d& k, double angle) {
  const double c = std::cos(angle), s = std::sin(angle), v = 1.0 - c;
  Eigen::Matrix3d r;
  r << k.x() * k.x() * v + c, k.x() * k.y() * v - k.z() * s, k.x() * k.z() * v + k.y() * s,
      k.x() * k.y() * v + k.z() * s, k.y() * k.y() * v + c, k.y() * k.z() * v - k.x() * s,
      k.x() * k.z() * v - k.y() * s, k.y() * k.z() * v + k.x() * s, k.z() * k.z() * v + c;
  return r;
}
}  // namespace

ArmKinematics::ArmKinematics(const RobotModel& model) : model_(model) {
  for (int i = 0; i < kNumArmJoints; ++i) {
    origin_rot_[i] = model_.joints[i].origin.linear();
    origin_pos_[i] = model_.joints[i].origin.translation();
  }
  double m = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  for (const auto& b : model_.tool_bodies) {
    m += b.second.mass;
    first += b.second.mass * b.second.com;
  }
  tool_lumped_.mass = m;
  tool_lumped_.com = m > 0 ? Eigen::Vector3d(first / m) : Eigen::Vector3d::Zero();
}

void ArmKinematics::forward(const Vector7d& q, ArmState& s) const {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int i = 0; i < kNumArmJoints; ++i) {
    p += r * origin_pos_[i];
    r = r * origin_rot_[i];
    s.joint_pos[i] = p;
    s.joint_axis[i] = r * model_.joints[i].axis;
    r = r * axisRotation(model_.joints[i].axis, q[i]);
    s.link_pose[i].linear() = r;
    s.link_pose[i].translation() = p;
    s.link_pose[i].makeAffine();
  }
  s.flange = s.link_pose[kNumArmJoints - 1] * model_.last_link_to_flange;
  s.tool = s.link_pose[kNumArmJoints - 1] * model_.last_link_to_tool;
}

Eigen::Isometry3d ArmKinematics::flangePose(const Vector7d& q) const {
  ArmState s;
  forward(q, s);
  return s.flange;
}

Matrix6x7d ArmKinematics::pointJacobian(const ArmState& s, const Eigen::Vector3d& point) const {
  Matrix6x7d j;
  for (int i = 0; i < kNumArmJoints; ++i) {
    j.block<3, 1>(0, i) = s.joint_axis[i].cross(point - s.joint_pos[i]);
    j.block<3, 1>(3, i) = s.joint_axis[i];
  }
  return j;
}

Matrix6x7d ArmKinematics::flangeJacobian(const ArmState& s) const {
  return pointJacobian(s, s.flange.translation());
}

Vector7d ArmKinematics::gravityTorques(const ArmState& s, const GravityOptions& opt) const {
  // tau_i = axis_i . ( sum_{j>=i} (c_j - p_i) x m_j g_up ) computed by a backward sweep of mass and first moment.
  const Eigen::Vector3d g_up(0, 0, opt.g);
  Vector7d tau;
  double mass = 0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();  // sum m_j c_j
  const auto& last = s.link_pose[kNumArmJoints - 1];
  if (opt.include_tool && tool_lumped_.mass > 0) {
    mass += tool_lumped_.mass;
    moment += tool_lumped_.mass * (last * tool_lumped_.com);
  }
  if (opt.payload_kg > 0) {
    mass += opt.payload_kg;
    moment += opt.payload_kg * s.tool.translation();
  }
  for (int i = kNumArmJoints - 1; i >= 0; --i) {
    const PointMass& l = model_.joints[i].link;
    mass += l.mass;
    moment += l.mass * (s.link_pose[i] * l.com);
    tau[i] = s.joint_axis[i].dot((moment - mass * s.joint_pos[i]).cross(g_up));
  }
  return tau;
}

Vector7d ArmKinematics::gravityTorques(const Vector7d& q, const GravityOptions& opt) const {
  ArmState s;
  forward(q, s);
  return gravityTorques(s, opt);
}

}  // namespace cocarry

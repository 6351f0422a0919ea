#include "cocarry/model/arm_kinematics.hpp"

#include <cmath>

#include "cocarry/model/fast_trig.hpp"

namespace cocarry {
namespace {
inline Eigen::Matrix3d skew(const Eigen::Vector3d& k) {
  Eigen::Matrix3d m;
  m << 0, -k.z(), k.y(), k.z(), 0, -k.x(), -k.y(), k.x(), 0;
  return m;
}
}  // namespace

ArmKinematics::ArmKinematics(const RobotModel& model) : model_(model) {
  for (int i = 0; i < kNumArmJoints; ++i) {
    const Eigen::Matrix3d ro = model_.joints[i].origin.linear();
    const Eigen::Matrix3d k = skew(model_.joints[i].axis);
    b0_[i] = ro;
    b1_[i] = ro * k;
    b2_[i] = ro * k * k;
    origin_pos_[i] = model_.joints[i].origin.translation();
    parent_axis_[i] = ro * model_.joints[i].axis;
  }
  flange_rot_ = model_.last_link_to_flange.linear();
  flange_pos_ = model_.last_link_to_flange.translation();
  tool_rot_ = model_.last_link_to_tool.linear();
  tool_pos_ = model_.last_link_to_tool.translation();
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
  double sn[kNumArmJoints], cs[kNumArmJoints];
  for (int i = 0; i < kNumArmJoints; ++i) fastSinCos(q[i], sn[i], cs[i]);  // independent: they overlap
  for (int i = 0; i < kNumArmJoints; ++i) {
    const double vc = 1.0 - cs[i];
    p += r * origin_pos_[i];
    s.joint_pos[i] = p;
    s.joint_axis[i] = r * parent_axis_[i];
    const Eigen::Matrix3d local = b0_[i] + sn[i] * b1_[i] + vc * b2_[i];
    r = (r * local).eval();
    auto& m = s.link_pose[i].matrix();
    m.topLeftCorner<3, 3>() = r;
    m.topRightCorner<3, 1>() = p;
    m.row(3) << 0, 0, 0, 1;
  }
  auto& f = s.flange.matrix();
  f.topLeftCorner<3, 3>() = r * flange_rot_;
  f.topRightCorner<3, 1>() = r * flange_pos_ + p;
  f.row(3) << 0, 0, 0, 1;
  auto& t = s.tool.matrix();
  t.topLeftCorner<3, 3>() = r * tool_rot_;
  t.topRightCorner<3, 1>() = r * tool_pos_ + p;
  t.row(3) << 0, 0, 0, 1;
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

Vector7d ArmKinematics::gravityTorques(const ArmState& s, const GravityOptions& opt,
                                       std::array<Eigen::Vector3d, kNumArmJoints>* lever) const {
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
    const Eigen::Vector3d h = moment - mass * s.joint_pos[i];
    if (lever) (*lever)[i] = h;
    tau[i] = s.joint_axis[i].dot(h.cross(g_up));
  }
  return tau;
}

Vector7d ArmKinematics::gravityTorques(const Vector7d& q, const GravityOptions& opt) const {
  ArmState s;
  forward(q, s);
  return gravityTorques(s, opt);
}

}  // namespace cocarry

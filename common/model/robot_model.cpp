#include "cocarry/model/robot_model.hpp"

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <fstream>

#include "cocarry/util/paths.hpp"

namespace cocarry {
namespace {

Eigen::Isometry3d toIsometry(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  const Eigen::Quaterniond q(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z);
  t.linear() = q.normalized().toRotationMatrix();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return t;
}

PointMass toPointMass(const urdf::InertialSharedPtr& in) {
  PointMass pm;
  if (!in) return pm;
  const Eigen::Isometry3d t = toIsometry(in->origin);
  pm.mass = in->mass;
  pm.com = t.translation();
  Eigen::Matrix3d i_local;
  i_local << in->ixx, in->ixy, in->ixz, in->ixy, in->iyy, in->iyz, in->ixz, in->iyz, in->izz;
  pm.inertia = t.linear() * i_local * t.linear().transpose();
  return pm;
}

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw ModelError("robot model '" + path + "': " + what);
}

}  // namespace

std::string defaultUrdfPath() {
  return builtUrdfPath();
}

RobotModel RobotModel::load(const std::string& urdf_path, const ModelFrames& frames) {
  {
    std::ifstream probe(urdf_path);
    if (!probe) fail(urdf_path, "cannot open the file");
  }
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDFFile(urdf_path);
  if (!urdf) fail(urdf_path, "not a valid URDF (urdfdom could not parse it; its reason is printed above)");

  RobotModel m;
  m.source_path = urdf_path;
  m.robot_name = urdf->getName();
  m.frames = frames;

  auto link = [&](const std::string& name) {
    const urdf::LinkConstSharedPtr l = urdf->getLink(name);
    if (!l) fail(urdf_path, "no link named '" + name + "'");
    return l;
  };
  const auto platform = link(frames.platform_link);
  const auto arm_base = link(frames.arm_base_link);
  const auto flange = link(frames.flange_link);
  const auto tool = link(frames.tool_link);
  m.platform_body = toPointMass(platform->inertial);

  // Walk from the flange up to the arm base; collect the movable joints and fixed transforms.
  std::vector<urdf::JointConstSharedPtr> chain;  // flange -> base order
  Eigen::Isometry3d last_to_flange = Eigen::Isometry3d::Identity();
  bool seen_movable = false;
  for (urdf::LinkConstSharedPtr l = flange; l && l->name != arm_base->name; l = l->getParent()) {
    const urdf::JointConstSharedPtr j = l->parent_joint;
    if (!j) fail(urdf_path, "link '" + frames.flange_link + "' is not below '" + frames.arm_base_link + "'");
    if (j->type == urdf::Joint::FIXED) {
      if (seen_movable) fail(urdf_path, "fixed joint '" + j->name + "' inside the arm chain is not supported");
      last_to_flange = toIsometry(j->parent_to_joint_origin_transform) * last_to_flange;
    } else if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS) {
      if (!seen_movable) m.last_arm_link = l->name;
      seen_movable = true;
      chain.push_back(j);
    } else {
      fail(urdf_path, "joint '" + j->name + "' in the arm chain is neither revolute nor continuous");
    }
  }
  if (chain.size() != kNumArmJoints)
    fail(urdf_path, "arm chain has " + std::to_string(chain.size()) + " movable joints, expected 7");
  m.last_link_to_flange = last_to_flange;

  for (int i = 0; i < kNumArmJoints; ++i) {
    const auto& j = chain[kNumArmJoints - 1 - i];
    ArmJoint& aj = m.joints[i];
    aj.name = j->name;
    aj.child_link = j->child_link_name;
    aj.origin = toIsometry(j->parent_to_joint_origin_transform);
    aj.axis = Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z);
    if (aj.axis.norm() < 1e-9) fail(urdf_path, "joint '" + j->name + "' has a zero axis");
    aj.axis.normalize();
    aj.continuous = j->type == urdf::Joint::CONTINUOUS;
    if (!j->limits) fail(urdf_path, "joint '" + j->name + "' has no <limit> (effort and velocity are required)");
    aj.lower = j->limits->lower;
    aj.upper = j->limits->upper;
    aj.velocity_limit = j->limits->velocity;
    aj.effort_limit = j->limits->effort;
    if (!(aj.velocity_limit > 0) || !(aj.effort_limit > 0))
      fail(urdf_path, "joint '" + j->name + "' needs positive effort and velocity limits");
    if (!aj.continuous && !(aj.upper > aj.lower))
      fail(urdf_path, "joint '" + j->name + "' has lower limit >= upper limit");
    aj.damping = j->dynamics ? j->dynamics->damping : 0.0;
    const auto inertial = urdf->getLink(j->child_link_name)->inertial;
    if (!inertial)
      fail(urdf_path, "link '" + j->child_link_name +
                          "' has no valid <inertial> mass (missing, or urdfdom rejected its mass or inertia)");
    if (!std::isfinite(inertial->mass) || !(inertial->mass > 0))
      fail(urdf_path, "link '" + j->child_link_name + "': mass must be positive and finite, got " +
                          std::to_string(inertial->mass));
    aj.link = toPointMass(inertial);
    if (!aj.link.com.allFinite() || !aj.link.inertia.allFinite())
      fail(urdf_path, "link '" + j->child_link_name + "': non-finite centre of mass or inertia");
  }
  // The arm chain must start at the arm base.
  if (chain.back()->parent_link_name != arm_base->name)
    fail(urdf_path, "the first arm joint's parent is not '" + frames.arm_base_link + "'");

  // Platform -> arm base: fixed joints only.
  {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    urdf::LinkConstSharedPtr l = arm_base;
    for (; l && l->name != platform->name; l = l->getParent()) {
      const auto j = l->parent_joint;
      if (!j || j->type != urdf::Joint::FIXED)
        fail(urdf_path, "'" + frames.arm_base_link + "' must hang from '" + frames.platform_link + "' by fixed joints");
      t = toIsometry(j->parent_to_joint_origin_transform) * t;
    }
    if (!l) fail(urdf_path, "'" + frames.arm_base_link + "' is not below '" + frames.platform_link + "'");
    m.platform_to_arm_base = t;
  }

  // Tool bodies: every link rigidly attached (fixed joints) below the last arm link.
  std::vector<std::pair<urdf::LinkConstSharedPtr, Eigen::Isometry3d>> stack = {
      {urdf->getLink(m.last_arm_link), Eigen::Isometry3d::Identity()}};
  bool tool_found = false, ft_found = false;
  while (!stack.empty()) {
    auto [l, t] = stack.back();
    stack.pop_back();
    for (const auto& j : l->child_joints) {
      if (j->type != urdf::Joint::FIXED) fail(urdf_path, "movable joint '" + j->name + "' below the wrist");
      const Eigen::Isometry3d tc = t * toIsometry(j->parent_to_joint_origin_transform);
      const auto child = urdf->getLink(j->child_link_name);
      PointMass pm = toPointMass(child->inertial);
      if (pm.mass > 0) {
        pm.com = tc * pm.com;
        pm.inertia = tc.linear() * pm.inertia * tc.linear().transpose();
        m.tool_bodies.emplace_back(child->name, pm);
      }
      if (child->name == frames.tool_link) {
        m.last_link_to_tool = tc;
        tool_found = true;
      }
      if (child->name == frames.ft_sensor_link) {
        m.last_link_to_ft_sensor = tc;
        ft_found = true;
      }
      stack.emplace_back(child, tc);
    }
  }
  if (!tool_found) fail(urdf_path, "tool link '" + frames.tool_link + "' is not rigidly below the wrist");
  if (!ft_found) m.last_link_to_ft_sensor = m.last_link_to_flange;

  // Wheels: radius from the collision cylinder, a and b from the joint origins.
  m.wheels.joint_names = frames.wheel_joints;
  const double sx[kNumWheels] = {1, 1, -1, -1}, sy[kNumWheels] = {1, -1, 1, -1};
  double a_sum = 0, b_sum = 0;
  for (int w = 0; w < kNumWheels; ++w) {
    const auto j = urdf->getJoint(frames.wheel_joints[w]);
    if (!j) fail(urdf_path, "no wheel joint named '" + frames.wheel_joints[w] + "'");
    if (j->parent_link_name != platform->name)
      fail(urdf_path, "wheel joint '" + j->name + "' is not attached to the platform");
    const auto& p = j->parent_to_joint_origin_transform.position;
    if (p.x * sx[w] <= 0 || p.y * sy[w] <= 0)
      fail(urdf_path, "wheel joint '" + j->name + "' is not at the FL/FR/RL/RR corner its position says");
    a_sum += std::abs(p.x);
    b_sum += std::abs(p.y);
    const auto wl = urdf->getLink(j->child_link_name);
    if (!wl->collision || !wl->collision->geometry || wl->collision->geometry->type != urdf::Geometry::CYLINDER)
      fail(urdf_path, "wheel link '" + wl->name + "' needs a cylinder collision (its radius is the wheel radius)");
    const double r = std::static_pointer_cast<urdf::Cylinder>(wl->collision->geometry)->radius;
    if (w == 0) m.wheels.radius = r;
    if (std::abs(r - m.wheels.radius) > 1e-9) fail(urdf_path, "wheels have different radii");
    if (!j->limits || !(j->limits->velocity > 0))
      fail(urdf_path, "wheel joint '" + j->name + "' needs a velocity limit");
    m.wheels.velocity_limit = (w == 0) ? j->limits->velocity : std::min(m.wheels.velocity_limit, j->limits->velocity);
  }
  m.wheels.half_length = a_sum / kNumWheels;
  m.wheels.half_width = b_sum / kNumWheels;
  if (!(m.wheels.radius > 0)) fail(urdf_path, "wheel radius must be positive");
  return m;
}

double RobotModel::toolMass() const {
  double s = 0;
  for (const auto& b : tool_bodies) s += b.second.mass;
  return s;
}

Vector7d RobotModel::effortLimits() const {
  Vector7d v;
  for (int i = 0; i < kNumArmJoints; ++i) v[i] = joints[i].effort_limit;
  return v;
}

Vector7d RobotModel::velocityLimits() const {
  Vector7d v;
  for (int i = 0; i < kNumArmJoints; ++i) v[i] = joints[i].velocity_limit;
  return v;
}

}  // namespace cocarry

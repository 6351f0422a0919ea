#include "cocarry/processes/viewer/robot_frames.hpp"

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <fstream>
#include <functional>
#include <sstream>

namespace cocarry::viewer {

namespace {
Eigen::Isometry3d toIso(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  t.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).toRotationMatrix();
  return t;
}
}  // namespace

RobotFrames::RobotFrames(const std::string& urdf_path, const RobotModel& model, std::string world_frame)
    : world_(std::move(world_frame)) {
  std::ifstream in(urdf_path);
  if (!in) throw ModelError("cannot read URDF " + urdf_path);
  std::stringstream ss;
  ss << in.rdbuf();
  const urdf::ModelInterfaceSharedPtr m = urdf::parseURDF(ss.str());
  if (!m || !m->getRoot()) throw ModelError("URDF " + urdf_path + " does not parse");
  std::map<std::string, int> index;
  for (int i = 0; i < kNumWheels; ++i) index[model.wheels.joint_names[i]] = i;
  for (int i = 0; i < kNumArmJoints; ++i) index[model.joints[i].name] = kNumWheels + i;
  root_ = m->getRoot()->name;
  std::function<void(const urdf::LinkConstSharedPtr&)> walk = [&](const urdf::LinkConstSharedPtr& l) {
    links_.push_back(l->name);
    for (const auto& j : l->child_joints) {
      Joint jt;
      jt.parent = l->name;
      jt.child = j->child_link_name;
      jt.origin = toIso(j->parent_to_joint_origin_transform);
      jt.axis = Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z);
      if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS)
        jt.type = Joint::Revolute;
      else if (j->type == urdf::Joint::PRISMATIC)
        jt.type = Joint::Prismatic;
      if (jt.type != Joint::Fixed) {
        auto it = index.find(j->name);
        if (it != index.end()) jt.q_index = it->second;
        if (jt.axis.norm() > 0) jt.axis.normalize();
      }
      joints_.push_back(jt);
      walk(m->getLink(j->child_link_name));
    }
  };
  walk(m->getRoot());
  for (const auto& [name, i] : index) {
    bool found = false;
    for (const auto& j : joints_) found |= j.q_index == i;
    if (!found) throw ModelError("URDF " + urdf_path + ": joint " + name + " of the state vector is not in its tree");
  }
}

std::vector<LinkTransform> RobotFrames::transforms(const PlatformPose& pose, const Vector11d& q) const {
  std::vector<LinkTransform> out;
  out.reserve(joints_.size() + 1);
  LinkTransform base{world_, root_, Eigen::Isometry3d::Identity()};
  base.parent_to_child.linear() = Eigen::AngleAxisd(pose.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  base.parent_to_child.translation() = Eigen::Vector3d(pose.x, pose.y, 0.0);
  out.push_back(base);
  for (const auto& j : joints_) {
    LinkTransform t{j.parent, j.child, j.origin};
    const double v = j.q_index >= 0 ? q[j.q_index] : 0.0;
    if (j.type == Joint::Revolute)
      t.parent_to_child = j.origin * Eigen::AngleAxisd(v, j.axis);
    else if (j.type == Joint::Prismatic)
      t.parent_to_child = j.origin * Eigen::Translation3d(v * j.axis);
    out.push_back(t);
  }
  return out;
}

std::map<std::string, Eigen::Isometry3d> RobotFrames::worldPoses(const PlatformPose& pose, const Vector11d& q) const {
  std::map<std::string, Eigen::Isometry3d> w;
  w[world_] = Eigen::Isometry3d::Identity();
  for (const auto& t : transforms(pose, q)) w[t.child] = w.at(t.parent) * t.parent_to_child;
  return w;
}

}  // namespace cocarry::viewer

#pragma once
// Every URDF link's pose for foxglove.FrameTransform: the link tree read by urdfdom (the same file RobotModel
// reads), one transform per joint (parent link -> child link: origin, then the joint's motion about its axis), plus
// world -> root link from the platform pose (x, y, yaw; z = 0, as WmmKinematics places the platform).
// No bus here: the viewer node feeds it robot_state_t's q and platform_pose.
#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

#include "cocarry/model/robot_model.hpp"
#include "cocarry/model/wmm_kinematics.hpp"

namespace cocarry::viewer {

struct LinkTransform {
  std::string parent, child;
  Eigen::Isometry3d parent_to_child = Eigen::Isometry3d::Identity();
};

class RobotFrames {
 public:
  /// Reads `urdf_path`; throws ModelError if it cannot, or if a joint of the 11-vector (the model's wheel and arm
  /// joints) is not in the tree.
  RobotFrames(const std::string& urdf_path, const RobotModel& model, std::string world_frame = "world");
  /// One transform per link: world -> root (platform pose) and parent -> child for every joint, in tree order.
  std::vector<LinkTransform> transforms(const PlatformPose& pose, const Vector11d& q) const;
  /// Composes `transforms` into every link's pose in the world frame.
  std::map<std::string, Eigen::Isometry3d> worldPoses(const PlatformPose& pose, const Vector11d& q) const;
  const std::string& world() const { return world_; }
  const std::string& root() const { return root_; }
  const std::vector<std::string>& links() const { return links_; }

 private:
  struct Joint {
    std::string parent, child;
    Eigen::Isometry3d origin;
    Eigen::Vector3d axis;
    enum Type { Fixed, Revolute, Prismatic } type = Fixed;
    int q_index = -1;  // index into the 11-vector, -1: fixed or not driven (held at 0)
  };
  std::string world_, root_;
  std::vector<Joint> joints_;  // parents before children
  std::vector<std::string> links_;
};

}  // namespace cocarry::viewer

#pragma once
// The robot model as read from the URDF (the project's one copy of the robot's numbers).
// RobotModel::load parses the file with urdfdom and extracts what the kinematics, dynamics, plant and tools need:
// the 7-joint arm chain, the tool bodies rigidly attached to the last arm link, the flange and tool frames,
// and the mecanum platform's wheel geometry.
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "cocarry/util/error.hpp"

namespace cocarry {

constexpr int kNumWheels = 4;
constexpr int kNumArmJoints = 7;
constexpr int kNumInputs = kNumWheels + kNumArmJoints;  // 11 WMM inputs

using Vector7d = Eigen::Matrix<double, 7, 1>;
using Vector11d = Eigen::Matrix<double, 11, 1>;
using Matrix6x7d = Eigen::Matrix<double, 6, 7>;
using Matrix3x7d = Eigen::Matrix<double, 3, 7>;
using Matrix6x11d = Eigen::Matrix<double, 6, 11>;
using Matrix3x11d = Eigen::Matrix<double, 3, 11>;
using Matrix11d = Eigen::Matrix<double, 11, 11>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

/// Mass and centre of mass of a rigid body, in some link frame.
struct PointMass {
  double mass = 0.0;                                  // [kg]
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      // [m]
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // about the COM, in the link frame [kg m^2]
};

struct ArmJoint {
  std::string name;
  std::string child_link;
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // parent link frame -> joint frame at q = 0
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();           // in the joint (child) frame, unit
  bool continuous = false;
  double lower = 0.0, upper = 0.0;  // [rad], meaningful when !continuous
  double velocity_limit = 0.0;      // [rad/s]
  double effort_limit = 0.0;        // [N m]
  double damping = 0.0;             // [N m s/rad]
  PointMass link;                   // child link inertial in the child frame
};

struct WheelGeometry {
  std::array<std::string, kNumWheels> joint_names;  // FL, FR, RL, RR
  double radius = 0.0;                              // r [m]
  double half_length = 0.0;                         // a: half wheelbase along x [m]
  double half_width = 0.0;                          // b: half track along y [m]
  double velocity_limit = 0.0;                      // [rad/s]
};

/// Names of the frames the model is built around (defaults match common/urdf/cocarry_wmm.urdf).
struct ModelFrames {
  std::string platform_link = "platform_link";
  std::string arm_base_link = "base_link";
  std::string flange_link = "end_effector_link";
  std::string tool_link = "tool_frame";
  std::string ft_sensor_link = "ft_sensor_link";
  std::array<std::string, kNumWheels> wheel_joints = {"wheel_fl_joint", "wheel_fr_joint", "wheel_rl_joint",
                                                      "wheel_rr_joint"};
};

struct RobotModel {
  std::string source_path;
  std::string robot_name;
  ModelFrames frames;
  Eigen::Isometry3d platform_to_arm_base = Eigen::Isometry3d::Identity();
  PointMass platform_body;  // platform link inertial (platform frame)
  std::array<ArmJoint, kNumArmJoints> joints;
  std::string last_arm_link;
  // Bodies rigidly attached to the last arm link (sensor, gripper), in the last arm link's frame, one per link.
  std::vector<std::pair<std::string, PointMass>> tool_bodies;
  Eigen::Isometry3d last_link_to_flange = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d last_link_to_tool = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d last_link_to_ft_sensor = Eigen::Isometry3d::Identity();
  WheelGeometry wheels;

  /// Parses `urdf_path`; throws ModelError naming the file and what is missing or inconsistent.
  static RobotModel load(const std::string& urdf_path, const ModelFrames& frames = ModelFrames());

  double toolMass() const;
  Vector7d effortLimits() const;
  Vector7d velocityLimits() const;
};

/// The default URDF path compiled into the binaries (overridable with --urdf everywhere).
std::string defaultUrdfPath();

}  // namespace cocarry

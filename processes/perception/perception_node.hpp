#pragma once
// The simulated perception process's node: it observes a goal marker placed in the world and publishes GOAL
// (goal_t) as a tag or object detector on the robot would. Camera frames are taken every 1/rate_hz of the
// PLANT's clock (STATE utime: sim time in lockstep, wall time in real time), so lockstep runs are reproducible.
// A frame sees the marker if it is within range of the platform and within the field of view about the
// platform's heading (never behind the robot); a seen frame is dropped with probability dropout_prob (silence), or
// else measured with Gaussian noise and published latency_min_s..latency_max_s (uniform) of plant time later. A
// frame that cannot see the marker publishes valid = false (the detector is alive but has no goal). The marker is
// moved at run time by SIM_CONTROL ACTION_MOVE_GOAL and hidden for a while by ACTION_HIDE_GOAL (an occlusion: the
// frames publish valid = false). Every draw comes from one std::mt19937_64 seeded by `seed`.
// The camera sits on a mast on the platform. With pan_rate_rad_s > 0 it is on a pan unit that turns, at most that
// fast and within +-pan_limit_rad of the platform heading, towards the bearing of the last marker it detected: the
// field of view is about platform yaw + pan. With pan_rate_rad_s = 0 it is fixed along the platform heading.
#include <cocarry/goal_t.hpp>
#include <cocarry/robot_state_t.hpp>
#include <cocarry/sim_control_t.hpp>

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <deque>
#include <random>

#include "cocarry/bus/health.hpp"
#include "cocarry/bus/inbox.hpp"
#include "cocarry/bus/node.hpp"

namespace cocarry {

struct PerceptionOptions {
  double rate_hz = 15.0;                // camera frame rate [Hz]
  double latency_min_s = 0.05;          // observation -> publication, lower bound [s]
  double latency_max_s = 0.10;          // upper bound [s]
  double noise_std_m = 0.01;            // position noise per axis, standard deviation [m]
  double heading_noise_std_rad = 0.02;  // heading noise, standard deviation [rad]
  double dropout_prob = 0.05;           // probability a frame that sees the marker is lost [-]
  double range_m = 4.0;                 // no detection farther than this from the platform [m]
  double fov_half_angle_rad = 1.2;      // half field of view about the camera's axis [rad]
  double pan_rate_rad_s = 1.0;          // pan unit's top rate towards the last detection; 0: camera fixed [rad/s]
  double pan_limit_rad = M_PI;          // pan range about the platform heading; pi: continuous rotation [rad]
  // Closer than this to the mast the marker is in view whatever its bearing: the camera tilts down onto the ground
  // about the base (at the end of a carry the goal is under the arm, within 0.05 m of the platform centre, measured).
  double near_range_m = 0.5;                                  // [m]
  Eigen::Vector3d marker = Eigen::Vector3d(0.9, -1.35, 0.0);  // marker (placing point) in the task frame [m]
  double marker_heading = 0.0;                                // marker heading about z [rad]
  bool heading_known = false;                                 // the marker gives the carry's final heading
  int source_id = 1;                                          // marker / detector id [-]
  uint64_t seed = 0;                                          // random seed [-]
  /// Throws InputError naming the option for a bad value.
  void validate() const;
};

/// Whether a point is inside the field of view of a camera at pose (x, y, axis yaw): planar distance <= range and
/// |bearing - yaw| <= half angle, or distance < near_range_m.
bool inFieldOfView(const Eigen::Vector3d& platform_pose, const Eigen::Vector3d& point, const PerceptionOptions& o);

class PerceptionNode final : public bus::Node {
 public:
  PerceptionNode(bus::Bus& bus, bus::ProcessMonitor& monitor, const PerceptionOptions& opt);
  void start(int64_t now_us) override;
  void onTime(int64_t now_us) override;
  int64_t deadlineUs() const override;

  const Eigen::Vector3d& marker() const { return marker_; }
  int64_t framesTaken() const { return frames_; }
  int64_t framesDropped() const { return dropped_; }
  int64_t framesOutOfView() const { return out_of_view_; }
  int64_t framesHidden() const { return hidden_; }
  double pan() const { return pan_; }  // the camera's pan about the platform heading [rad]

 private:
  void onState(const robot_state_t& m);
  void onSimControl(const sim_control_t& m);
  void takeFrame(int64_t frame_us, const robot_state_t& s);
  void steerPan(const robot_state_t& s);

  bus::Bus& bus_;
  bus::ProcessMonitor& monitor_;
  PerceptionOptions opt_;
  std::mt19937_64 rng_;
  Eigen::Vector3d marker_;
  double marker_heading_;
  int64_t period_us_;
  int64_t next_frame_us_ = -1;  // plant time of the next camera frame [us]; -1 before the first state
  int64_t last_state_utime_ = -1;
  int64_t seq_ = 0;
  int64_t frames_ = 0, dropped_ = 0, out_of_view_ = 0, hidden_ = 0;
  int64_t hidden_until_us_ = -1;  // plant time until which the marker is hidden [us]
  double pan_ = 0.0;              // [rad]
  bool has_detection_ = false;
  Eigen::Vector2d last_detection_ = Eigen::Vector2d::Zero();  // what the pan unit turns towards [m]
  struct Pending {
    int64_t publish_us;  // plant time at which it is published [us]
    goal_t msg;
  };
  std::deque<Pending> pending_;  // in observation order; publication times may interleave (random latency)
  bus::Inbox<robot_state_t> states_;
  bus::Inbox<sim_control_t> controls_;
};

}  // namespace cocarry

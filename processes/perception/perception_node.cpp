#include "cocarry/processes/perception/perception_node.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "cocarry/util/error.hpp"

namespace cocarry {

void PerceptionOptions::validate() const {
  const auto need = [](bool ok, const std::string& what) {
    if (!ok) throw InputError("perception: " + what);
  };
  need(std::isfinite(rate_hz) && rate_hz > 0 && rate_hz <= 1000, "--rate-hz must be in (0, 1000]");
  need(std::isfinite(latency_min_s) && latency_min_s >= 0, "--latency-min-s must be >= 0");
  need(std::isfinite(latency_max_s) && latency_max_s >= latency_min_s, "--latency-max-s must be >= --latency-min-s");
  need(std::isfinite(noise_std_m) && noise_std_m >= 0, "--noise-std-m must be >= 0");
  need(std::isfinite(heading_noise_std_rad) && heading_noise_std_rad >= 0, "--heading-noise-std-rad must be >= 0");
  need(std::isfinite(dropout_prob) && dropout_prob >= 0 && dropout_prob < 1, "--dropout-prob must be in [0, 1)");
  need(std::isfinite(range_m) && range_m > 0, "--range-m must be > 0");
  need(std::isfinite(fov_half_angle_rad) && fov_half_angle_rad > 0 && fov_half_angle_rad <= M_PI,
       "--fov-half-angle-rad must be in (0, pi]");
  need(std::isfinite(pan_rate_rad_s) && pan_rate_rad_s >= 0 && pan_rate_rad_s <= 100,
       "--pan-rate-rad-s must be in [0, 100]");
  need(std::isfinite(near_range_m) && near_range_m >= 0 && near_range_m < range_m,
       "--near-range-m must be in [0, --range-m)");
  need(std::isfinite(pan_limit_rad) && pan_limit_rad >= 0 && pan_limit_rad <= M_PI,
       "--pan-limit-rad must be in [0, pi]");
  need(marker.allFinite() && std::isfinite(marker_heading), "the marker pose must be finite");
}

bool inFieldOfView(const Eigen::Vector3d& pose, const Eigen::Vector3d& point, const PerceptionOptions& o) {
  const double dx = point.x() - pose.x(), dy = point.y() - pose.y();
  const double d = std::hypot(dx, dy);
  if (d > o.range_m) return false;
  if (d < o.near_range_m) return true;  // the tilted camera's footprint about the mast: the bearing does not matter
  const double bearing = std::remainder(std::atan2(dy, dx) - pose.z(), 2 * M_PI);
  return std::abs(bearing) <= o.fov_half_angle_rad;
}

PerceptionNode::PerceptionNode(bus::Bus& bus, bus::ProcessMonitor& monitor, const PerceptionOptions& opt)
    : bus_(bus),
      monitor_(monitor),
      opt_((opt.validate(), opt)),
      rng_(opt.seed),
      marker_(opt.marker),
      marker_heading_(opt.marker_heading),
      period_us_(std::max<int64_t>(1, static_cast<int64_t>(std::llround(1e6 / opt.rate_hz)))),
      // Every state: frames and publications are timed by the plant clock at 1 ms resolution.
      states_(bus, monitor, bus.channels().state, bus::InboxOptions{64, false},
              [this](const robot_state_t& m) { onState(m); }),
      controls_(bus, monitor, bus.channels().sim_control, bus::InboxOptions{16, false},
                [this](const sim_control_t& m) { onSimControl(m); }) {}

void PerceptionNode::onSimControl(const sim_control_t& m) {
  if (m.action == sim_control_t::ACTION_MOVE_GOAL)
    marker_ = Eigen::Vector3d(m.goal_position[0], m.goal_position[1], m.goal_position[2]);
  if (m.action == sim_control_t::ACTION_HIDE_GOAL)  // from the plant time now (the last state) on
    hidden_until_us_ = std::max<int64_t>(last_state_utime_, 0) + static_cast<int64_t>(std::llround(m.duration_s * 1e6));
}

void PerceptionNode::steerPan(const robot_state_t& s) {
  if (opt_.pan_rate_rad_s <= 0 || !has_detection_) return;
  const double bearing = std::atan2(last_detection_.y() - s.platform_pose[1], last_detection_.x() - s.platform_pose[0]);
  const double dt = last_state_utime_ >= 0 ? std::max<int64_t>(0, s.utime - last_state_utime_) * 1e-6 : 0.0;
  const double step = opt_.pan_rate_rad_s * dt;
  const double rel = std::remainder(bearing - s.platform_pose[2], 2 * M_PI);
  if (opt_.pan_limit_rad >= M_PI) {
    // Continuous rotation (a slip ring): the short way round. With end stops at +-pi the bearing's crossing of
    // +-pi behind the base (the base turns by ~4 rad in a carry) sent the camera 2 pi round, 6 s without the goal.
    pan_ = std::remainder(pan_ + std::clamp(std::remainder(rel - pan_, 2 * M_PI), -step, step), 2 * M_PI);
  } else {
    pan_ += std::clamp(std::clamp(rel, -opt_.pan_limit_rad, opt_.pan_limit_rad) - pan_, -step, step);
  }
}

void PerceptionNode::takeFrame(int64_t frame_us, const robot_state_t& s) {
  ++frames_;
  // The camera's pose: on the platform, its axis along platform heading + pan.
  const Eigen::Vector3d pose(s.platform_pose[0], s.platform_pose[1], s.platform_pose[2] + pan_);
  goal_t g{};
  g.utime = frame_us;
  g.source_id = opt_.source_id;
  g.heading_known = opt_.heading_known;
  const double var = opt_.noise_std_m * opt_.noise_std_m;
  for (int i = 0; i < 3; ++i) g.covariance[4 * i] = var;
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  // The draws are made for every frame in the same order, so one option changed does not reshuffle the others.
  const double drop = u01(rng_);
  const double latency = opt_.latency_min_s + (opt_.latency_max_s - opt_.latency_min_s) * u01(rng_);
  double noise[4];
  for (double& n : noise) n = gauss(rng_);
  const bool hidden = frame_us < hidden_until_us_;
  if (hidden || !inFieldOfView(pose, marker_, opt_)) {
    ++(hidden ? hidden_ : out_of_view_);
    g.valid = false;
    for (int i = 0; i < 3; ++i) g.position[i] = 0.0;
    g.heading = 0.0;
  } else if (drop < opt_.dropout_prob) {
    ++dropped_;
    return;
  } else {
    g.valid = true;
    for (int i = 0; i < 3; ++i) g.position[i] = marker_(i) + opt_.noise_std_m * noise[i];
    has_detection_ = true;
    last_detection_ = Eigen::Vector2d(g.position[0], g.position[1]);
    g.heading =
        opt_.heading_known ? std::remainder(marker_heading_ + opt_.heading_noise_std_rad * noise[3], 2 * M_PI) : 0.0;
  }
  const int64_t publish_us = frame_us + static_cast<int64_t>(std::llround(latency * 1e6));
  const auto at = std::upper_bound(pending_.begin(), pending_.end(), publish_us,
                                   [](int64_t t, const Pending& p) { return t < p.publish_us; });
  pending_.insert(at, Pending{publish_us, g});
}

void PerceptionNode::onState(const robot_state_t& m) {
  if (last_state_utime_ >= 0 && m.utime < last_state_utime_) {  // plant restarted: its clock starts again
    pending_.clear();
    next_frame_us_ = -1;
    last_state_utime_ = -1;
    hidden_until_us_ = -1;
  }
  steerPan(m);  // over the plant time since the last state
  last_state_utime_ = m.utime;
  if (next_frame_us_ < 0) next_frame_us_ = m.utime;
  // At most one frame per state: a state stream slower than the camera is a degraded plant, not a burst of frames.
  if (m.utime >= next_frame_us_) {
    takeFrame(m.utime, m);
    next_frame_us_ += period_us_ * (1 + (m.utime - next_frame_us_) / period_us_);
  }
  while (!pending_.empty() && pending_.front().publish_us <= m.utime) {
    goal_t g = pending_.front().msg;
    pending_.pop_front();
    g.seq = ++seq_;
    bus_.publish(bus_.channels().goal, g);
  }
}

void PerceptionNode::start(int64_t /*now_us*/) {
  monitor_.publishHealth();
}

void PerceptionNode::onTime(int64_t /*now_us*/) {
  monitor_.tick();
}

int64_t PerceptionNode::deadlineUs() const {
  return monitor_.nextHealthUs();
}

}  // namespace cocarry

#pragma once
// What the viewer does with a decoded message, whatever its source (the bus or a log): forward it to the clients
// that subscribe (JSON, rate-capped on the 1 kHz stream channels), keep the latest of what the derived channels need,
// and at the derived rate publish one foxglove.FrameTransform per URDF link and the foxglove.SceneUpdate.
// Every encoding is done only when some client subscribes to the channel, so an unwatched viewer costs little.
#include <algorithm>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "cocarry/generated/lcm_json.hpp"
#include "cocarry/processes/viewer/channels.hpp"
#include "cocarry/processes/viewer/hub.hpp"
#include "cocarry/processes/viewer/robot_frames.hpp"
#include "cocarry/processes/viewer/scene.hpp"

namespace cocarry::viewer {

struct ViewerOptions {
  double stream_max_rate_hz = 100.0;  // forwarding cap of the 1 kHz channels per client stream [Hz] (0: every one)
  double derived_rate_hz = 50.0;      // FrameTransforms and SceneUpdate [Hz]
  std::string channel_prefix;         // the robot's prefix, e.g. "WMM1_"
  SceneOptions scene;
};

class ViewerCore {
 public:
  ViewerCore(Hub& hub, const RobotFrames& frames, ViewerOptions opt);
  /// The served channel specs (index = the `spec` argument of onMessage).
  const std::vector<ChannelSpec>& specs() const { return specs_; }
  /// The prefixed bus channel of spec i.
  std::string busChannel(size_t i) const { return opt_.channel_prefix + specs_[i].name; }
  /// The spec index of a bus channel name, or -1.
  int specOf(const std::string& bus_channel) const;

  template <class T>
  void onMessage(size_t spec, const T& m, int64_t now_us, uint64_t wall_ns);
  /// Publishes the derived channels if due.
  void tick(int64_t now_us, uint64_t wall_ns);
  int64_t nextDueUs() const { return next_derived_us_; }
  /// Forgets every latest message and path (a log seek).
  void reset();

  uint32_t frameChannel(const std::string& link) const { return tf_channels_.at(link); }
  uint32_t sceneChannel() const { return scene_channel_; }
  const RobotFrames& frames() const { return frames_; }

 private:
  Hub& hub_;
  const RobotFrames& frames_;
  ViewerOptions opt_;
  std::vector<ChannelSpec> specs_;
  std::vector<uint32_t> ids_;
  std::vector<int64_t> next_forward_us_;  // per spec: when a capped channel may forward next [us]
  std::map<std::string, uint32_t> tf_channels_;
  uint32_t scene_channel_ = 0;
  int64_t next_derived_us_ = 0;
  bool derived_dirty_ = false;
  SceneBuilder scene_;
  std::optional<cocarry::robot_state_t> state_;
  nlohmann::json ground_truth_, wrench_, task_status_, goal_;
  std::map<int, nlohmann::json> models_;  // by stage
};

template <class T>
void ViewerCore::onMessage(size_t spec, const T& m, int64_t now_us, uint64_t wall_ns) {
  const uint32_t id = ids_[spec];
  if (hub_.wanted(id)) {
    const bool capped = specs_[spec].stream && opt_.stream_max_rate_hz > 0;
    // A schedule, not a minimum gap: with messages arriving in bursts, the average stays at the cap (a lag of more
    // than one period is forgotten rather than caught up).
    if (!capped) {
      hub_.publish(id, wall_ns, gen::toJson(m).dump());
    } else if (now_us >= next_forward_us_[spec]) {
      const auto period = static_cast<int64_t>(1e6 / opt_.stream_max_rate_hz);
      int64_t& next = next_forward_us_[spec];
      next += period;
      if (next <= now_us - period) next = now_us + period;
      hub_.publish(id, wall_ns, gen::toJson(m).dump());
    }
  }
  // The wrist sensor and the demonstrator's handle share a type; only the estimate drives the scene's arrows.
  if constexpr (std::is_same_v<T, cocarry::robot_state_t>) {
    state_ = m;
    scene_.addPathPoint(m.seq, Eigen::Vector3d(m.ee_pose_task[0], m.ee_pose_task[1], m.ee_pose_task[2]));
    derived_dirty_ = true;
  } else if constexpr (std::is_same_v<T, cocarry::ground_truth_t>) {
    if (hub_.wanted(scene_channel_)) ground_truth_ = gen::toJson(m);
  } else if constexpr (std::is_same_v<T, cocarry::wrench_estimate_t>) {
    if (hub_.wanted(scene_channel_)) wrench_ = gen::toJson(m);
  } else if constexpr (std::is_same_v<T, cocarry::task_status_t>) {
    task_status_ = gen::toJson(m);
  } else if constexpr (std::is_same_v<T, cocarry::gmm_model_t>) {
    models_[m.stage] = gen::toJson(m);
  }
#ifdef COCARRY_VIEWER_HAVE_GOAL_T
  if constexpr (std::is_same_v<T, cocarry::goal_t>) goal_ = gen::toJson(m);
#endif
}

}  // namespace cocarry::viewer

#include "cocarry/processes/viewer/viewer_core.hpp"

namespace cocarry::viewer {

ViewerCore::ViewerCore(Hub& hub, const RobotFrames& frames, ViewerOptions opt)
    : hub_(hub), frames_(frames), opt_(std::move(opt)), specs_(availableChannelSpecs()), scene_(opt_.scene) {
  if (!(opt_.derived_rate_hz > 0) || opt_.derived_rate_hz > 1000)
    throw InputError("cocarry-viewer: --derived-rate-hz must be in (0, 1000]");
  if (!(opt_.stream_max_rate_hz >= 0)) throw InputError("cocarry-viewer: --stream-max-rate-hz must be >= 0");
  for (const auto& s : specs_) {
    std::string schema_name, schema;
    for (const auto& t : gen::types())
      if (s.type == t.name) schema_name = t.schema_name, schema = t.schema;
    ids_.push_back(hub_.addChannel(opt_.channel_prefix + s.name, schema_name, schema));
  }
  next_forward_us_.assign(specs_.size(), std::numeric_limits<int64_t>::min() / 2);
  for (const auto& l : frames_.links())
    tf_channels_[l] = hub_.addChannel("/tf/" + l, "foxglove.FrameTransform", frameTransformSchema());
  scene_channel_ = hub_.addChannel("/scene", "foxglove.SceneUpdate", sceneUpdateSchema());
}

int ViewerCore::specOf(const std::string& bus_channel) const {
  for (size_t i = 0; i < specs_.size(); ++i)
    if (busChannel(i) == bus_channel) return static_cast<int>(i);
  return -1;
}

void ViewerCore::tick(int64_t now_us, uint64_t wall_ns) {
  if (now_us < next_derived_us_) return;
  next_derived_us_ = now_us + static_cast<int64_t>(1e6 / opt_.derived_rate_hz);
  if (!state_ || !derived_dirty_) return;
  derived_dirty_ = false;
  const auto& s = *state_;
  const PlatformPose pose{s.platform_pose[0], s.platform_pose[1], s.platform_pose[2]};
  Vector11d q;
  for (int i = 0; i < kNumInputs; ++i) q[i] = s.q[i];
  bool any_tf = false;
  for (const auto& [l, id] : tf_channels_) any_tf |= hub_.wanted(id);
  if (any_tf)
    for (const auto& t : frames_.transforms(pose, q)) {
      const uint32_t id = tf_channels_.at(t.child);
      if (hub_.wanted(id)) hub_.publish(id, wall_ns, frameTransformJson(t, s.utime).dump());
    }
  if (hub_.wanted(scene_channel_)) {
    SceneInputs in;
    in.state = gen::toJson(s);
    in.ground_truth = ground_truth_;
    in.wrench = wrench_;
    in.task_status = task_status_;
    in.goal = goal_;
    for (const auto& [st, m] : models_) in.models.push_back(m);
    hub_.publish(scene_channel_, wall_ns, scene_.sceneUpdate(in, s.utime).dump());
  }
}

void ViewerCore::reset() {
  state_.reset();
  ground_truth_ = wrench_ = task_status_ = goal_ = nlohmann::json();
  models_.clear();
  scene_.clearPaths();
  std::fill(next_forward_us_.begin(), next_forward_us_.end(), std::numeric_limits<int64_t>::min() / 2);
}

}  // namespace cocarry::viewer

// The simulated people acting on the plant: the user at the object's far end, the demonstrator at the tool.
#include "sim/src/plant_impl.hpp"

#include <algorithm>
#include <cmath>

namespace cocarry::sim {

void Plant::Impl::start(People mode, std::uint64_t seed) {
  people = mode;
  const bool with_user = hasUser(mode);
  const bool with_demo = hasDemonstrator(mode);
  const ScriptVariation var = ScriptVariation::draw(cfg.people, seed);
  script = CarryScript(cfg.script, var);
  script_running = mode != People::None;
  script_start = time;
  demo_start = (lastLinkWorld() * model.last_link_to_tool).translation();
  user_active = with_user && object && object_is_box;
  if (user_active) user_start = objectFarEnd();
  demo_active = with_demo;
  resetFollow();
}

void Plant::Impl::resetFollow() {
  const size_t n = std::max<size_t>(1, static_cast<size_t>(std::lround(cfg.people.user_follow_delay / cfg.dt)));
  follow_history.assign(n, {s.truth.tool_pos, s.truth.tool_vel});
  follow_head = 0;
  if (object && object_is_box) follow_offset = objectFarEnd() - s.truth.tool_pos;
}

std::pair<Vector3d, Vector3d> Plant::Impl::followSample() {
  auto& slot = follow_history[follow_head];
  const std::pair<Vector3d, Vector3d> oldest = slot;
  slot = {s.truth.tool_pos, s.truth.tool_vel};
  follow_head = (follow_head + 1) % follow_history.size();
  return oldest;
}

void Plant::Impl::stop() {
  people = People::None;
  script_running = false;
  user_active = false;
  demo_active = false;
}

void Plant::Impl::applyPeople() {
  user_force.setZero();
  demo_force.setZero();
  ScriptTarget tgt;
  if (script_running) tgt = script.at(time - script_start);
  stage = script_running ? tgt.stage : 0;
  const double g = cfg.gravity;
  const ScriptVariation& var = script.variation();
  const double user_share = user_active && object ? cfg.people.user_weight_share : 0.0;

  if (user_active && object) {
    if (script_running && people == People::UserFollowing) {
      const auto [p_late, v_late] = followSample();
      user_target = p_late + cfg.people.user_follow_delay * v_late + follow_offset;
      user_target_vel = v_late;
    } else if (script_running) {
      user_target = user_start + tgt.offset;
      user_target_vel = tgt.velocity;
    } else {
      user_target = user_idle_target;
      user_target_vel.setZero();
    }
    const double k = script_running ? var.user_gain_scale : 1.0;
    user_force = personForce(cfg.people.user_stiffness * k, cfg.people.user_damping * k, user_target, user_target_vel,
                             s.truth.user_hand, s.truth.user_hand_vel, user_share * object_mass * g);
    const btVector3 rel = objectWorld().getBasis() * btVector3(btScalar(cfg.object.length / 2), 0, 0);
    object->addBaseForce(bt(user_force));
    object->addBaseTorque(rel.cross(bt(user_force)));
  }
  if (demo_active && script_running) {
    demo_target = demo_start + tgt.offset;
    demo_target_vel = tgt.velocity;
    const double ff = grasp ? (1.0 - user_share) * object_mass * g : 0.0;
    const double k = var.demonstrator_gain_scale;
    demo_force = personForce(cfg.people.demonstrator_stiffness * k, cfg.people.demonstrator_damping * k, demo_target,
                             demo_target_vel, s.truth.tool_pos, s.truth.tool_vel, ff);
    const Vector3d arm = s.truth.tool_pos - comWorld(kLastLink).translation();
    mb->addLinkForce(kLastLink, bt(demo_force));
    mb->addLinkTorque(kLastLink, bt(Vector3d(arm.cross(demo_force))));
  }
}

}  // namespace cocarry::sim

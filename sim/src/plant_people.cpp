// The simulated people acting on the plant: the user at the object's far end, the demonstrator at the tool.
#include "cocarry/sim/plant_impl.hpp"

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
  partner.clear();
  for (const PartnerBehaviour& b : cfg.partner.behaviours) {
    PartnerState ps;
    ps.b = b;
    ps.scheduled = true;
    partner.push_back(ps);
  }
  partner_lead_hold = false;
  partner_now = PartnerKind::None;
  partner_now_start = -1;
  partner_grasping = true;
  for (double& t : seen_start) t = -1;
  seen_origin = s.truth.tool_pos;
  seen_peak_z = seen_origin.z();
}

void Plant::Impl::updateSeen() {
  // Only while no behaviour acts: a partner busy stopping, letting go or stumbling does not take the robot's
  // sagging under the load for its lowering.
  if (!script_running || partner_now != PartnerKind::None) return;
  const PeopleConfig& pc = cfg.people;
  const Vector3d p = s.truth.tool_pos;
  if (seen_start[kStageLift] < 0) {
    if (p.z() - seen_origin.z() >= pc.seen_rise_m) seen_start[kStageLift] = time;
    return;
  }
  seen_peak_z = std::max(seen_peak_z, p.z());
  if (seen_start[kStageCarry] < 0) {
    if ((p - seen_origin).head<2>().norm() >= pc.seen_move_m) seen_start[kStageCarry] = time;
    return;
  }
  if (seen_start[kStageLower] < 0 && seen_peak_z - p.z() >= pc.seen_drop_m) seen_start[kStageLower] = time;
}

double Plant::Impl::stageStartFor(const PartnerBehaviour& b) const {
  PartnerTiming t = b.timing;
  // A lead is the partner's own carry: they begin it on their own clock, not when they see the robot begin (then the
  // robot is moving already, and their hand, starting its own carry from rest, would stop it abruptly: a stop).
  if (t == PartnerTiming::Auto)
    t = people == People::UserFollowing && b.kind != PartnerKind::Lead ? PartnerTiming::Seen : PartnerTiming::Script;
  if (t == PartnerTiming::Seen) return seen_start[b.stage];
  return script_start + script.stageStart(b.stage);
}

void Plant::Impl::startPartner(const PartnerBehaviour& b) {
  PartnerState ps;
  ps.b = b;
  partner.push_back(ps);
  activatePartner(partner.back());
}

void Plant::Impl::activatePartner(PartnerState& ps) {
  ps.start = time;
  ps.from = user_target;
  if (ps.b.kind == PartnerKind::Lead) {
    // The partner's own carry: from where their hand is heading now to the script's carry end point, horizontally
    // (the height they hold now is kept), at their pace; then their pause and lower to the start height.
    const ScriptConfig& sc = script.config();
    const double k = script.variation().time_scale;
    const Vector3d carry(sc.carry_dx, sc.carry_dy, 0.0);
    Vector3d end = user_start + carry;
    end.z() = ps.from.z();
    const double full = carry.norm();
    const double remaining = (end - ps.from).norm();
    const double frac = full > 1e-9 ? std::clamp(remaining / full, 0.1, 1.0) : 1.0;
    ps.lead_end = end;
    ps.lead_carry_s = ps.b.pace * sc.carry_duration * k * frac;
    ps.lead_pause_s = ps.b.pace * sc.pause * k;
    ps.lead_lower_s = ps.b.pace * sc.lower_duration * k;
    ps.lead_drop = ps.from.z() - user_start.z();
  }
  if (ps.b.kind == PartnerKind::Stop) {
    // The way the partner was going as they stopped: where following the robot took them (its tool's motion),
    // else their stage's way (the script's carry direction; up in the lift, down in the lowering).
    const ScriptConfig& sc = script.config();
    const double speed = user_target_vel.norm();
    if (speed >= cfg.people.walk_on_dir_speed)
      ps.walk_dir = user_target_vel / speed;
    else if (ps.b.stage == kStageLift)
      ps.walk_dir = Vector3d::UnitZ();
    else if (ps.b.stage == kStageLower)
      ps.walk_dir = -Vector3d::UnitZ();
    else
      ps.walk_dir = Vector3d(sc.carry_dx, sc.carry_dy, 0.0).normalized();
    // Never above the lift's height or below the placing height: the step ends where the script's stage ends.
    double step = cfg.people.walk_on_step_m;
    const double z_top = user_start.z() + sc.lift_height, z_place = user_start.z() + sc.place_dz;
    if (ps.walk_dir.z() > 1e-9) step = std::min(step, std::max(0.0, z_top - ps.from.z()) / ps.walk_dir.z());
    if (ps.walk_dir.z() < -1e-9) step = std::min(step, std::max(0.0, ps.from.z() - z_place) / -ps.walk_dir.z());
    ps.walk_step = step;
    ps.walk_set = false;
    ps.walk_out = -1;
  }
}

void Plant::Impl::walkOn(PartnerState& ps, double v, Vector3d& target, Vector3d& target_vel) {
  const double resume = ps.b.resume_s;
  if (!ps.walk_set) {
    ps.walk_tool = s.truth.tool_pos;
    ps.walk_set = true;
  }
  // The lead: built up over resume_s, held, and blended out over resume_s once the robot walked on (its tool
  // walk_on_step_m from where it stood) or the partner sees the next stage begin.
  const int next = ps.b.stage + 1;
  if (ps.walk_out < 0 && v >= resume &&
      ((s.truth.tool_pos - ps.walk_tool).norm() >= cfg.people.walk_on_step_m ||
       (next <= kStageLower && seen_start[next] >= 0 && seen_start[next] >= ps.start)))
    ps.walk_out = time;
  double lead = ps.walk_step, lead_rate = 0.0;
  if (v < resume) {
    lead = ps.walk_step * minimumJerk(v / resume);
    lead_rate = ps.walk_step * minimumJerkRate(v / resume) / resume;
  } else if (ps.walk_out >= 0) {
    const double w = time - ps.walk_out;
    if (w >= resume) return;
    lead = ps.walk_step * (1.0 - minimumJerk(w / resume));
    lead_rate = -ps.walk_step * minimumJerkRate(w / resume) / resume;
  }
  // At least `lead` on from where they stood along the way on; following the robot further takes them further.
  const double ahead = (target - ps.from).dot(ps.walk_dir);
  if (ahead >= lead) return;
  target += (lead - ahead) * ps.walk_dir;
  target_vel += (lead_rate - target_vel.dot(ps.walk_dir)) * ps.walk_dir;
}

void Plant::Impl::partnerModify(Vector3d& target, Vector3d& target_vel, double& grip, Vector3d& extra) {
  grip = 1.0;
  extra.setZero();
  partner_now = PartnerKind::None;
  partner_now_start = -1;
  partner_grasping = true;
  for (PartnerState& ps : partner) {
    if (ps.start >= 0 || !ps.scheduled || !script_running) continue;
    const double t0 = stageStartFor(ps.b);
    // 1e-9: a start time on a step boundary is not taken a step late by rounding.
    if (t0 >= 0 && time + 1e-9 >= t0 + ps.b.startDelay()) activatePartner(ps);
  }
  if (partner_lead_hold) {
    target = partner_hold;
    target_vel.setZero();
  }
  const auto report = [&](const PartnerState& ps) {
    if (ps.start >= partner_now_start) {
      partner_now = ps.b.kind;
      partner_now_start = ps.start;
    }
  };
  // In start order, so that a later behaviour acts on the target an earlier one made.
  for (PartnerState& ps : partner) {
    if (ps.start < 0) continue;
    const double u = time - ps.start;
    const PartnerBehaviour& b = ps.b;
    switch (b.kind) {
      case PartnerKind::Lead: {
        if (partner_lead_hold) break;
        const Vector3d d = ps.lead_end - ps.from;
        const Vector3d left = Vector3d::UnitZ().cross(d.norm() > 1e-9 ? Vector3d(d.normalized()) : Vector3d::UnitX());
        const double Tc = ps.lead_carry_s, Tp = ps.lead_pause_s, Tl = ps.lead_lower_s;
        if (u < Tc) {
          const double sv = minimumJerk(u / Tc), sd = minimumJerkRate(u / Tc) / Tc;
          target = ps.from + d * sv + b.curvature * std::sin(M_PI * sv) * left;
          target_vel = d * sd + b.curvature * M_PI * std::cos(M_PI * sv) * sd * left;
        } else if (u < Tc + Tp + Tl) {
          const double tau = (u - Tc - Tp) / Tl;
          target = ps.lead_end;
          target.z() -= ps.lead_drop * minimumJerk(tau);
          target_vel = Vector3d(0, 0, -ps.lead_drop * minimumJerkRate(tau) / Tl);
        } else {
          partner_lead_hold = true;
          partner_hold = ps.lead_end - Vector3d(0, 0, ps.lead_drop);
          target = partner_hold;
          target_vel.setZero();
          break;
        }
        report(ps);
        break;
      }
      case PartnerKind::Stop: {
        if (u < b.duration_s) {
          target = ps.from;
          target_vel.setZero();
          report(ps);
          break;
        }
        if (u < b.duration_s + b.resume_s) {
          const double tau = (u - b.duration_s) / b.resume_s;
          const Vector3d own = target;
          target = ps.from + (own - ps.from) * minimumJerk(tau);
          target_vel = target_vel * minimumJerk(tau) + (own - ps.from) * minimumJerkRate(tau) / b.resume_s;
        }
        if (people == People::UserFollowing) walkOn(ps, u - b.duration_s, target, target_vel);
        break;
      }
      case PartnerKind::Release: {
        const double r = b.ramp();
        const bool regrasp = b.regrasp_after_s >= 0 && u >= b.regrasp_after_s;
        if (!regrasp) {
          grip *= r > 0 ? std::clamp(1.0 - u / r, 0.0, 1.0) : 0.0;
          partner_grasping = false;
          report(ps);
          break;
        }
        if (!ps.regrasped) {
          ps.regrasped = true;
          ps.from = objectFarEnd();
          // The arm of the swing: from the robot's end of the object to the far end now, and to where the partner
          // holds it (follow_offset: level, the object's pose at the start relative to the tool).
          const Vector3d r0 = ps.from - s.truth.tool_pos;
          const Vector3d axis = follow_offset.cross(r0);
          ps.regrasp_angle = std::atan2(axis.norm(), follow_offset.dot(r0));
          ps.regrasp_axis = axis.norm() > 1e-12 ? Vector3d(axis.normalized()) : Vector3d::UnitY();
          ps.regrasp_s = std::max(b.resume_s, 1.875 * ps.regrasp_angle / cfg.people.regrasp_peak_rate);
        }
        const double v = u - b.regrasp_after_s;
        grip *= r > 0 ? std::clamp(v / r, 0.0, 1.0) : 1.0;
        if (v < ps.regrasp_s) {
          // Around the robot's end as the partner's own target carries it (own - follow_offset), the arm turned from
          // the hanging angle back to level: the angle left is regrasp_angle (1 - s(tau)).
          const double tau = v / ps.regrasp_s;
          const double left = ps.regrasp_angle * (1.0 - minimumJerk(tau));
          const double rate = -ps.regrasp_angle * minimumJerkRate(tau) / ps.regrasp_s;
          const Vector3d arm = Eigen::AngleAxisd(left, ps.regrasp_axis) * follow_offset;
          target = target - follow_offset + arm;
          target_vel = target_vel + rate * ps.regrasp_axis.cross(arm);
        }
        if (v < r) report(ps);
        break;
      }
      case PartnerKind::Impulse:
      case PartnerKind::Push: {
        if (u >= b.duration_s) break;
        const double r = b.ramp();
        double a = 1.0;
        if (r > 0) a = std::min({1.0, u / r, (b.duration_s - u) / r});
        extra += std::max(0.0, a) * b.force();
        report(ps);
        break;
      }
      case PartnerKind::None:
        break;
    }
  }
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
    double grip = 1.0;
    Vector3d extra = Vector3d::Zero();
    updateSeen();
    partnerModify(user_target, user_target_vel, grip, extra);
    const double k = script_running ? var.user_gain_scale : 1.0;
    user_force =
        grip * personForce(cfg.people.user_stiffness * k, cfg.people.user_damping * k, user_target, user_target_vel,
                           s.truth.user_hand, s.truth.user_hand_vel, user_share * object_mass * g) +
        extra;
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

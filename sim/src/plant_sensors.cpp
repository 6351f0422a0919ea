// The plant's readouts: joint state and torques, the Axia80 and handle sensors, ground truth, ground contacts.
#include "cocarry/sim/plant_impl.hpp"

#include <algorithm>

namespace cocarry::sim {

void Plant::Impl::readContacts(GroundTruth& t) const {
  for (auto& w : t.ground_wrench_link) w.setZero();
  t.ground_wrench_object.setZero();
  t.ground_contact_points = 0;
  if (s.steps == 0) return;
  for (int m = 0; m < dispatcher->getNumManifolds(); ++m) {
    const btPersistentManifold* man = dispatcher->getManifoldByIndexInternal(m);
    const bool ground0 = man->getBody0() == ground.get();
    if (!ground0 && man->getBody1() != ground.get()) continue;
    const btCollisionObject* other = ground0 ? man->getBody1() : man->getBody0();
    Vector6d* out = nullptr;
    if (object && other == objectCollisionObject()) {
      out = &t.ground_wrench_object;
    } else if (const auto* col = btMultiBodyLinkCollider::upcast(other);
               col && col->m_multiBody == mb.get() && col->m_link >= kFirstArmLink) {
      out = &t.ground_wrench_link[static_cast<size_t>(col->m_link - kFirstArmLink)];
    } else {
      continue;
    }
    const double sign = ground0 ? -1.0 : 1.0;  // the other body is body 0 (+) or body 1 (-)
    for (int k = 0; k < man->getNumContacts(); ++k) {
      const btManifoldPoint& pt = man->getContactPoint(k);
      const Vector3d impulse = eig(pt.m_normalWorldOnB) * pt.m_appliedImpulse +
                               eig(pt.m_lateralFrictionDir1) * pt.m_appliedImpulseLateral1 +
                               eig(pt.m_lateralFrictionDir2) * pt.m_appliedImpulseLateral2;
      const Vector3d f = sign * impulse / cfg.dt;
      const Vector3d p = eig(ground0 ? pt.getPositionWorldOnB() : pt.getPositionWorldOnA());
      out->head<3>() += f;
      out->tail<3>() += p.cross(f);
      ++t.ground_contact_points;
    }
  }
}

void Plant::Impl::readState(const Eigen::Vector3d& rate) {
  PlantSample& o = s;
  o.time = time;
  o.solver_fallbacks = mlcp ? static_cast<btMultiBodyMLCPConstraintSolver&>(*solver).getNumFallbacks() : 0;
  o.pose = pose;
  o.twist = rate;
  o.q.head<kNumWheels>() = wheel_angles;
  for (int i = 0; i < kNumArmJoints; ++i) {
    o.q[kNumWheels + i] = mb->getJointPos(kFirstArmLink + i);
    o.qd[kNumWheels + i] = mb->getJointVel(kFirstArmLink + i);
    const double limit = model.joints[i].effort_limit;
    o.tau_limit[i] = limit;
    // The motor's row data exist only once it has been solved (first step).
    o.tau_measured[i] = s.steps > 0 ? motors[kFirstArmLink + i]->getAppliedImpulse(0) / cfg.dt : 0.0;
    o.saturated[i] = std::abs(o.tau_measured[i]) >= 0.999 * limit;
  }
  const Eigen::Isometry3d last = lastLinkWorld();
  o.flange_world = last * model.last_link_to_flange;
  o.tool_world = last * model.last_link_to_tool;
  const Eigen::Vector3d p_sensor = (last * model.last_link_to_ft_sensor).translation();
  const Eigen::Vector3d p_tool = o.tool_world.translation();

  std::array<Vector3d, kNumLinks> w, v;
  linkVelocities(w, v);
  const Vector3d com_last = comWorld(kLastLink).translation();

  GroundTruth& t = o.truth;
  t.tool_pos = p_tool;
  t.tool_vel = v[kLastLink] + w[kLastLink].cross(p_tool - com_last);
  t.object_present = static_cast<bool>(object);
  t.attached = static_cast<bool>(grasp);
  t.payload_kg = grasp ? object_mass : 0.0;
  t.object_pose = object ? eig(objectWorld()) : Eigen::Isometry3d::Identity();
  if (object && object_is_box) {
    t.user_hand = objectFarEnd();
    t.user_hand_vel = objectFarEndVel();
  } else {
    t.user_hand.setZero();
    t.user_hand_vel.setZero();
  }
  t.user_active = user_active && object;
  t.demonstrator_active = demo_active && script_running;
  t.people = people;
  t.stage = stage;
  t.script_time = script_running ? time - script_start : 0.0;
  t.user_force = user_force;
  t.partner_force = user_force;
  t.partner_behaviour = partner_now;
  t.partner_behaviour_start = partner_now == PartnerKind::None ? -1.0 : partner_now_start;
  t.partner_grasping = t.user_active && partner_grasping;
  t.demonstrator_force = demo_force;
  t.user_target = t.user_active ? user_target : Vector3d::Zero();
  t.user_target_vel = t.user_active ? user_target_vel : Vector3d::Zero();
  t.demonstrator_target = t.demonstrator_active ? demo_target : Vector3d::Zero();
  t.demonstrator_target_vel = t.demonstrator_active ? demo_target_vel : Vector3d::Zero();

  // Wrench on the robot at the tool point, task frame.
  Vector6d obj = Vector6d::Zero();
  if (grasp && s.steps > 0) {
    for (int r = 0; r < 3; ++r) {
      // btMultiBodyPoint2Point's rows act on the robot along -row (the fixed constraint's along +row).
      obj[r] = (grasp_fixed ? 1.0 : -1.0) * grasp->getAppliedImpulse(r) / cfg.dt;
      if (grasp_fixed) obj.tail<3>() += grasp_axes_pre.col(r) * (grasp->getAppliedImpulse(3 + r) / cfg.dt);
    }
  }
  t.object_wrench_tool = obj;
  t.wrench_tool = obj;
  t.wrench_tool.head<3>() += demo_force;
  const auto moved = [&](const Vector3d& point) {
    Vector6d out = t.wrench_tool;
    out.tail<3>() += (p_tool - point).cross(Vector3d(t.wrench_tool.head<3>()));
    return out;
  };
  t.wrench_flange = moved(o.flange_world.translation());

  readContacts(t);

  o.ft_wrist = moved(p_sensor);
  for (int i = 0; i < 3; ++i) o.ft_wrist[i] += cfg.ft_force_noise * noise.gaussian();
  for (int i = 3; i < 6; ++i) o.ft_wrist[i] += cfg.ft_torque_noise * noise.gaussian();
  o.demo_handle_force = demo_force;
  for (int i = 0; i < 3; ++i) o.demo_handle_force[i] += cfg.handle_force_noise * noise.gaussian();
  o.pivot_encoder_valid = object && object_is_box && grasp && !grasp_fixed;
  if (o.pivot_encoder_valid) {
    const Vector3d a = o.tool_world.linear().transpose() * eig(objectWorld().getBasis() * btVector3(1, 0, 0));
    o.pivot_encoder = Eigen::Vector2d(std::atan2(a.y(), a.x()), std::asin(std::clamp(a.z(), -1.0, 1.0)));
    for (int i = 0; i < 2; ++i) o.pivot_encoder[i] += cfg.pivot_encoder_noise * encoder_noise.gaussian();
  } else {
    o.pivot_encoder.setZero();
  }
}

}  // namespace cocarry::sim

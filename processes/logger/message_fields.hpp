#pragma once
// Field lists of the fixed-layout cocarry messages, for CSV export: visit(msg, v) calls v(name, field) for every
// field in .lcm order. Arrays are expanded by the visitor as name_0..name_n.
#include <cocarry/controller_mode_t.hpp>
#include <cocarry/ft_sensor_t.hpp>
#include <cocarry/goal_t.hpp>
#include <cocarry/ground_truth_t.hpp>
#include <cocarry/robot_command_t.hpp>
#include <cocarry/robot_state_t.hpp>
#include <cocarry/sim_control_t.hpp>
#include <cocarry/task_status_t.hpp>
#include <cocarry/wrench_estimate_t.hpp>

namespace cocarry::logger {

template <class V>
void visit(const robot_state_t& m, V& v) {
  v("utime", m.utime);
  v("seq", m.seq);
  v("last_command_seq", m.last_command_seq);
  v("q", m.q);
  v("qd", m.qd);
  v("platform_pose", m.platform_pose);
  v("platform_twist", m.platform_twist);
  v("tau_measured", m.tau_measured);
  v("tau_limit", m.tau_limit);
  v("saturated", m.saturated);
  v("plant_mode", m.plant_mode);
  v("holding", m.holding);
  v("ee_pose_task", m.ee_pose_task);
  v("pivot_encoder", m.pivot_encoder);
  v("pivot_encoder_valid", m.pivot_encoder_valid);
}

template <class V>
void visit(const robot_command_t& m, V& v) {
  v("utime", m.utime);
  v("seq", m.seq);
  v("state_seq", m.state_seq);
  v("v_ref", m.v_ref);
  v("mode", m.mode);
}

template <class V>
void visit(const wrench_estimate_t& m, V& v) {
  v("utime", m.utime);
  v("state_seq", m.state_seq);
  v("force", m.force);
  v("torque", m.torque);
  v("residual_norm", m.residual_norm);
  v("valid", m.valid);
}

template <class V>
void visit(const ft_sensor_t& m, V& v) {
  v("utime", m.utime);
  v("seq", m.seq);
  v("sensor_id", m.sensor_id);
  v("force", m.force);
  v("torque", m.torque);
  v("force_noise_std", m.force_noise_std);
}

template <class V>
void visit(const ground_truth_t& m, V& v) {
  v("utime", m.utime);
  v("state_seq", m.state_seq);
  v("ext_force", m.ext_force);
  v("ext_torque", m.ext_torque);
  v("demo_force", m.demo_force);
  v("user_force", m.user_force);
  v("user_target", m.user_target);
  v("object_pose", m.object_pose);
  v("payload_kg", m.payload_kg);
  v("object_attached", m.object_attached);
  v("script_stage", m.script_stage);
  v("partner_force", m.partner_force);
  v("partner_behaviour", m.partner_behaviour);
  v("partner_behaviour_start_utime", m.partner_behaviour_start_utime);
  v("partner_grasping", m.partner_grasping);
  v("far_end_position", m.far_end_position);
  v("far_end_velocity", m.far_end_velocity);
}

template <class V>
void visit(const task_status_t& m, V& v) {
  v("utime", m.utime);
  v("mode", m.mode);
  v("stage", m.stage);
  v("ee_position", m.ee_position);
  v("ee_velocity", m.ee_velocity);
  v("stage_target", m.stage_target);
  v("stage_time_s", m.stage_time_s);
  v("stage_max_s", m.stage_max_s);
  v("sigma", m.sigma);
  v("sigma1", m.sigma1);
  v("sigma2", m.sigma2);
  v("support_force", m.support_force);
  v("model_versions", m.model_versions);
  v("faulted", m.faulted);
  v("anomaly_score", m.anomaly_score);
  v("anomaly_threshold", m.anomaly_threshold);
  v("anomaly_nll", m.anomaly_nll);
  v("anomaly_nll_threshold", m.anomaly_nll_threshold);
  v("phase", m.phase);
  v("phase_rate", m.phase_rate);
  v("event", m.event);
  v("goal_state", m.goal_state);
  v("goal_reason", m.goal_reason);
  v("goal_position", m.goal_position);
}

template <class V>
void visit(const controller_mode_t& m, V& v) {
  v("utime", m.utime);
  v("seq", m.seq);
  v("mode", m.mode);
  v("nullspace", m.nullspace);
  v("x_target", m.x_target);
  v("max_speed", m.max_speed);
}

template <class V>
void visit(const sim_control_t& m, V& v) {
  v("utime", m.utime);
  v("seq", m.seq);
  v("action", m.action);
  v("payload_kg", m.payload_kg);
  v("people", m.people);
  v("seed", m.seed);
  v("behaviour", m.behaviour);
  v("duration_s", m.duration_s);
  v("pace", m.pace);
  v("curvature", m.curvature);
  v("regrasp_after_s", m.regrasp_after_s);
  v("force_n", m.force_n);
}

template <class V>
void visit(const goal_t& m, V& v) {
  v("utime", m.utime);
  v("seq", m.seq);
  v("position", m.position);
  v("covariance", m.covariance);
  v("heading", m.heading);
  v("heading_known", m.heading_known);
  v("source_id", m.source_id);
  v("valid", m.valid);
}

}  // namespace cocarry::logger

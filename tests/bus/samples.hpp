#pragma once
// One valid message of every cocarry type, and encode helpers.
#include <cocarry/controller_mode_t.hpp>
#include <cocarry/fault_t.hpp>
#include <cocarry/ft_sensor_t.hpp>
#include <cocarry/gmm_model_t.hpp>
#include <cocarry/goal_t.hpp>
#include <cocarry/ground_truth_t.hpp>
#include <cocarry/health_t.hpp>
#include <cocarry/robot_command_t.hpp>
#include <cocarry/robot_state_t.hpp>
#include <cocarry/sim_control_t.hpp>
#include <cocarry/task_status_t.hpp>
#include <cocarry/wrench_estimate_t.hpp>
#include <cstdint>
#include <vector>

#include "cocarry/bus/bus.hpp"

namespace cocarry::test {

using bus::encode;

template <class T>
T sample();

template <>
inline robot_state_t sample<robot_state_t>() {
  robot_state_t s{};
  s.utime = 123456;
  s.seq = 7;
  s.last_command_seq = -1;
  for (int i = 0; i < 11; ++i) {
    s.q[i] = 0.1 * i;
    s.qd[i] = -0.05 * i;
  }
  for (int i = 0; i < 3; ++i) s.platform_pose[i] = s.platform_twist[i] = 0.3 * i;
  for (int i = 0; i < 7; ++i) {
    s.tau_measured[i] = 1.5 * i;
    s.tau_limit[i] = 39;
    s.saturated[i] = i == 2;
    s.ee_pose_task[i] = i == 3 ? 1.0 : 0.1;
  }
  s.plant_mode = robot_state_t::PLANT_LOCKSTEP;
  s.holding = 1;
  return s;
}
template <>
inline robot_command_t sample<robot_command_t>() {
  robot_command_t c{};
  c.utime = 10;
  c.seq = 3;
  c.state_seq = 2;
  for (int i = 0; i < 11; ++i) c.v_ref[i] = 0.01 * i;
  c.mode = robot_command_t::MODE_ADMITTANCE;
  return c;
}
template <>
inline wrench_estimate_t sample<wrench_estimate_t>() {
  wrench_estimate_t w{};
  w.utime = 5;
  w.state_seq = 4;
  w.force[2] = -9.8;
  w.torque[0] = 0.2;
  w.residual_norm = 0.01;
  w.valid = 1;
  return w;
}
template <>
inline ft_sensor_t sample<ft_sensor_t>() {
  ft_sensor_t f{};
  f.utime = 6;
  f.seq = 1;
  f.sensor_id = ft_sensor_t::SENSOR_WRIST;
  f.force[1] = 3;
  f.torque[2] = -1;
  f.force_noise_std = 0.1;
  return f;
}
template <>
inline ground_truth_t sample<ground_truth_t>() {
  ground_truth_t g{};
  g.utime = 7;
  g.state_seq = 6;
  g.ext_force[2] = -20;
  g.object_pose[3] = 1;
  g.payload_kg = 2;
  g.object_attached = 1;
  g.script_stage = 2;
  return g;
}
template <>
inline task_status_t sample<task_status_t>() {
  task_status_t t{};
  t.utime = 8;
  t.mode = robot_command_t::MODE_REPRODUCE;
  t.stage = gmm_model_t::STAGE_CARRY;
  t.ee_position[0] = 0.5;
  t.sigma = 0.3;
  for (auto& v : t.model_versions) v = -1;
  return t;
}
template <>
inline controller_mode_t sample<controller_mode_t>() {
  controller_mode_t m{};
  m.utime = 9;
  m.seq = 1;
  m.mode = robot_command_t::MODE_TRACK;
  m.nullspace = 1;
  m.x_target[0] = 1;
  m.max_speed = 0.1;
  return m;
}
template <>
inline sim_control_t sample<sim_control_t>() {
  sim_control_t s{};
  s.utime = 11;
  s.seq = 2;
  s.action = sim_control_t::ACTION_ATTACH_PAYLOAD;
  s.payload_kg = 3;
  s.people = sim_control_t::PEOPLE_USER;
  s.seed = 42;
  return s;
}
template <>
inline goal_t sample<goal_t>() {
  goal_t g{};
  g.utime = 13;
  g.seq = 3;
  g.position[0] = 0.9;
  g.position[1] = -1.35;
  for (int i = 0; i < 3; ++i) g.covariance[4 * i] = 1e-4;
  g.source_id = 1;
  g.valid = true;
  return g;
}
template <>
inline fault_t sample<fault_t>() {
  fault_t f{};
  f.utime = 12;
  f.source = "cocarry-plant";
  f.code = fault_t::REASON_STALE_STATE;
  f.reason = "stale_state";
  f.detail = "no state for 0.2 s";
  f.active = 1;
  return f;
}
template <>
inline health_t sample<health_t>() {
  health_t h{};
  h.utime = 13;
  h.process = "cocarry-observer";
  h.pid = 1234;
  h.uptime_s = 3.5;
  h.num_channels = 2;
  h.channels = {"STATE", "FT_SENSOR"};
  h.accepted = {100, 50};
  h.rejected_decode = {1, 0};
  h.rejected_invalid = {0, 2};
  h.last_reject_reason = {"type hash mismatch", ""};
  h.active_faults = 0;
  return h;
}
template <>
inline gmm_model_t sample<gmm_model_t>() {
  gmm_model_t g{};
  g.utime = 14;
  g.version = 1;
  g.stage = gmm_model_t::STAGE_LIFT;
  g.dim = 2;
  g.num_components = 2;
  g.dim_names = {"z", "f_z"};
  g.dim_units = {"m", "N"};
  g.priors = {0.4, 0.6};
  g.means = {{0.0, 1.0}, {0.5, -2.0}};
  g.cov_size = 4;
  g.covariances = {{1.0, 0.1, 0.1, 2.0}, {0.5, 0.0, 0.0, 0.5}};
  g.num_stiffness = 2;
  g.stiffness = {100, 200};
  g.num_inputs = 1;
  g.inputs = {0};
  g.num_outputs = 1;
  g.outputs = {1};
  g.norm_offset = {0.0, 0.0};
  g.norm_scale = {1.0, 10.0};
  g.target[2] = 0.3;
  g.duration_s = 2.5;
  g.num_demonstrations = 5;
  g.mean_log_likelihood = -1.2;
  return g;
}

}  // namespace cocarry::test

#pragma once
// Shared by the fault-injection tools (cocarry-junk, cocarry-fault-probe, cocarry-fault-models) and the fuzz corpus
// seeder: the channel -> type table, plausible valid messages of every type, the double fields of each type (to
// poison with NaN / inf), and three stage models (lift / carry / lower) that pass every check on their way into the
// controller (bus validation, learning::GmmModel::validate, ReproductionPolicy).
#include <cocarry/controller_mode_t.hpp>
#include <cocarry/fault_t.hpp>
#include <cocarry/ft_sensor_t.hpp>
#include <cocarry/gmm_model_t.hpp>
#include <cocarry/ground_truth_t.hpp>
#include <cocarry/health_t.hpp>
#include <cocarry/robot_command_t.hpp>
#include <cocarry/robot_state_t.hpp>
#include <cocarry/sim_control_t.hpp>
#include <cocarry/task_status_t.hpp>
#include <cocarry/wrench_estimate_t.hpp>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "cocarry/bus/bus.hpp"

namespace cocarry::faults {

using bus::encode;

/// The message types, in a fixed order (the fuzz targets and the junk injector index them).
enum class Type {
  State,
  Command,
  Wrench,
  Ft,
  GroundTruth,
  Gmm,
  TaskStatus,
  Fault,
  Health,
  Mode,
  SimControl,
};
constexpr int kNumTypes = 11;

struct ChannelInfo {
  std::string name;  // with the prefix
  Type type;
};

/// Every channel of the cocarry bus with its type (DEMO_HANDLE_FT and FT_SENSOR share ft_sensor_t).
inline std::vector<ChannelInfo> allChannels(const std::string& prefix) {
  const bus::Channels c(prefix);
  return {{c.state, Type::State},   {c.command, Type::Command},        {c.wrench_estimate, Type::Wrench},
          {c.ft_sensor, Type::Ft},  {c.demo_handle_ft, Type::Ft},      {c.ground_truth, Type::GroundTruth},
          {c.gmm_model, Type::Gmm}, {c.task_status, Type::TaskStatus}, {c.fault, Type::Fault},
          {c.health, Type::Health}, {c.controller_mode, Type::Mode},   {c.sim_control, Type::SimControl}};
}

inline const char* typeName(Type t) {
  switch (t) {
    case Type::State:
      return "robot_state_t";
    case Type::Command:
      return "robot_command_t";
    case Type::Wrench:
      return "wrench_estimate_t";
    case Type::Ft:
      return "ft_sensor_t";
    case Type::GroundTruth:
      return "ground_truth_t";
    case Type::Gmm:
      return "gmm_model_t";
    case Type::TaskStatus:
      return "task_status_t";
    case Type::Fault:
      return "fault_t";
    case Type::Health:
      return "health_t";
    case Type::Mode:
      return "controller_mode_t";
    case Type::SimControl:
      return "sim_control_t";
  }
  return "?";
}

inline int64_t typeHash(Type t) {
  switch (t) {
    case Type::State:
      return robot_state_t::getHash();
    case Type::Command:
      return robot_command_t::getHash();
    case Type::Wrench:
      return wrench_estimate_t::getHash();
    case Type::Ft:
      return ft_sensor_t::getHash();
    case Type::GroundTruth:
      return ground_truth_t::getHash();
    case Type::Gmm:
      return gmm_model_t::getHash();
    case Type::TaskStatus:
      return task_status_t::getHash();
    case Type::Fault:
      return fault_t::getHash();
    case Type::Health:
      return health_t::getHash();
    case Type::Mode:
      return controller_mode_t::getHash();
    case Type::SimControl:
      return sim_control_t::getHash();
  }
  return 0;
}

// ---- stage models that every check accepts --------------------------------------------------------------------

/// Lift (stage 1) or lower (stage 3): dims z, dz, f_z; impedance model (inputs {0}, outputs {2}, stiffness per K).
inline gmm_model_t stageModelZ(int8_t stage, int64_t version) {
  gmm_model_t g{};
  g.utime = bus::wallTimeUs();
  g.version = version;
  g.stage = stage;
  g.dim = 3;
  g.num_components = 2;
  g.dim_names = {"z", "dz", "f_z"};
  g.dim_units = {"m", "m/s", "N"};
  g.priors = {0.5, 0.5};
  const bool lift = stage == gmm_model_t::STAGE_LIFT;
  g.means = {{0.33, lift ? 0.03 : -0.03, 5.0}, {0.45, 0.0, 3.0}};
  g.cov_size = 9;
  g.covariances = {{1e-3, 0, 0, 0, 1e-4, 0, 0, 0, 1.0}, {2e-3, 0, 0, 0, 1e-4, 0, 0, 0, 2.0}};
  g.num_stiffness = 2;
  g.stiffness = {100.0, 50.0};
  g.num_inputs = 1;
  g.inputs = {0};
  g.num_outputs = 1;
  g.outputs = {2};
  g.norm_offset = {0.0, 0.0, 0.0};
  g.norm_scale = {0.1, 0.05, 5.0};
  g.target[0] = 0.64;
  g.target[1] = -0.02;
  g.target[2] = lift ? 0.49 : 0.33;
  g.start[0] = 0.64;
  g.start[1] = -0.02;
  g.start[2] = lift ? 0.33 : 0.49;
  g.duration_s = 6.0;
  g.num_demonstrations = 3;
  g.mean_log_likelihood = -1.5;
  return g;
}

/// Carry (stage 2): dims x, y, dx, dy; GMR from (x, y) to (dx, dy), no stiffness.
inline gmm_model_t stageModelCarry(int64_t version) {
  gmm_model_t g{};
  g.utime = bus::wallTimeUs();
  g.version = version;
  g.stage = gmm_model_t::STAGE_CARRY;
  g.dim = 4;
  g.num_components = 2;
  g.dim_names = {"x", "y", "dx", "dy"};
  g.dim_units = {"m", "m", "m/s", "m/s"};
  g.priors = {0.4, 0.6};
  g.means = {{0.8, -0.3, 0.02, -0.03}, {1.3, -1.0, 0.01, -0.02}};
  g.cov_size = 16;
  g.covariances = {{0.04, 0, 0.001, 0, 0, 0.04, 0, 0.001, 0.001, 0, 1e-4, 0, 0, 0.001, 0, 1e-4},
                   {0.05, 0, 0, 0, 0, 0.05, 0, 0, 0, 0, 1e-4, 0, 0, 0, 0, 1e-4}};
  g.num_stiffness = 0;
  g.num_inputs = 2;
  g.inputs = {0, 1};
  g.num_outputs = 2;
  g.outputs = {2, 3};
  g.norm_offset = {1.0, -0.6, 0.0, 0.0};
  g.norm_scale = {0.3, 0.4, 0.02, 0.02};
  g.target[0] = 1.54;
  g.target[1] = -1.37;
  g.target[2] = 0.49;
  g.start[0] = 0.64;
  g.start[1] = -0.02;
  g.start[2] = 0.49;
  g.duration_s = 50.0;
  g.num_demonstrations = 3;
  g.mean_log_likelihood = 2.0;
  return g;
}

inline gmm_model_t stageModel(int8_t stage, int64_t version) {
  return stage == gmm_model_t::STAGE_CARRY ? stageModelCarry(version) : stageModelZ(stage, version);
}

// ---- plausible valid messages ---------------------------------------------------------------------------------

inline double uni(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

template <class T>
T plausible(std::mt19937_64& rng);

template <>
inline robot_state_t plausible<robot_state_t>(std::mt19937_64& rng) {
  robot_state_t s{};
  s.utime = static_cast<int64_t>(rng() % 100000000);
  s.seq = static_cast<int64_t>(rng() % 100000);
  s.last_command_seq = s.seq - 1;
  for (int i = 0; i < 11; ++i) {
    s.q[i] = uni(rng, -2, 2);
    s.qd[i] = uni(rng, -0.5, 0.5);
  }
  for (int i = 0; i < 3; ++i) {
    s.platform_pose[i] = uni(rng, -1, 1);
    s.platform_twist[i] = uni(rng, -0.1, 0.1);
  }
  for (int i = 0; i < 7; ++i) {
    s.tau_limit[i] = i < 4 ? 39 : 9;
    s.tau_measured[i] = uni(rng, -5, 5);
    s.saturated[i] = 0;
  }
  s.plant_mode = robot_state_t::PLANT_REALTIME;
  for (int i = 0; i < 3; ++i) s.ee_pose_task[i] = uni(rng, -1, 1);
  s.ee_pose_task[3] = 1.0;
  return s;
}
template <>
inline robot_command_t plausible<robot_command_t>(std::mt19937_64& rng) {
  robot_command_t c{};
  c.utime = static_cast<int64_t>(rng() % 100000000);
  c.seq = static_cast<int64_t>(rng() % 100000);
  c.state_seq = c.seq;
  for (double& v : c.v_ref) v = uni(rng, -0.2, 0.2);
  c.mode = robot_command_t::MODE_TRACK;
  return c;
}
template <>
inline wrench_estimate_t plausible<wrench_estimate_t>(std::mt19937_64& rng) {
  wrench_estimate_t w{};
  w.utime = static_cast<int64_t>(rng() % 100000000);
  w.state_seq = static_cast<int64_t>(rng() % 100000);
  for (int i = 0; i < 3; ++i) {
    w.force[i] = uni(rng, -30, 30);
    w.torque[i] = uni(rng, -3, 3);
  }
  w.residual_norm = uni(rng, 0, 0.1);
  w.valid = 1;
  return w;
}
template <>
inline ft_sensor_t plausible<ft_sensor_t>(std::mt19937_64& rng) {
  ft_sensor_t f{};
  f.utime = static_cast<int64_t>(rng() % 100000000);
  f.seq = static_cast<int64_t>(rng() % 100000);
  f.sensor_id = ft_sensor_t::SENSOR_WRIST;
  for (int i = 0; i < 3; ++i) {
    f.force[i] = uni(rng, -30, 30);
    f.torque[i] = uni(rng, -3, 3);
  }
  f.force_noise_std = 0.05;
  return f;
}
template <>
inline ground_truth_t plausible<ground_truth_t>(std::mt19937_64& rng) {
  ground_truth_t g{};
  g.utime = static_cast<int64_t>(rng() % 100000000);
  g.state_seq = static_cast<int64_t>(rng() % 100000);
  for (int i = 0; i < 3; ++i) g.ext_force[i] = uni(rng, -30, 30);
  g.object_pose[3] = 1;
  g.payload_kg = 1;
  g.object_attached = 1;
  return g;
}
template <>
inline gmm_model_t plausible<gmm_model_t>(std::mt19937_64& rng) {
  const int8_t stage = static_cast<int8_t>(1 + rng() % 3);
  return stageModel(stage, static_cast<int64_t>(rng() % 1000));
}
template <>
inline task_status_t plausible<task_status_t>(std::mt19937_64& rng) {
  task_status_t t{};
  t.utime = static_cast<int64_t>(rng() % 100000000);
  t.mode = robot_command_t::MODE_TRACK;
  for (int i = 0; i < 3; ++i) t.ee_position[i] = uni(rng, -1, 1);
  for (auto& v : t.model_versions) v = -1;
  return t;
}
template <>
inline fault_t plausible<fault_t>(std::mt19937_64& rng) {
  fault_t f{};
  f.utime = static_cast<int64_t>(rng() % 100000000);
  f.source = "cocarry-plant";
  f.code = fault_t::REASON_COMMAND_TIMEOUT;
  f.reason = "command_timeout";
  f.detail = "junk";
  f.active = 1;
  return f;
}
template <>
inline health_t plausible<health_t>(std::mt19937_64& rng) {
  health_t h{};
  h.utime = static_cast<int64_t>(rng() % 100000000);
  h.process = "cocarry-junk-health";
  h.pid = 1;
  h.uptime_s = 1;
  h.num_channels = 2;
  h.channels = {"STATE", "COMMAND"};
  h.accepted = {1, 2};
  h.rejected_decode = {0, 0};
  h.rejected_invalid = {0, 0};
  h.last_reject_reason = {"", ""};
  h.active_faults = 0;
  return h;
}
template <>
inline controller_mode_t plausible<controller_mode_t>(std::mt19937_64& rng) {
  controller_mode_t m{};
  m.utime = static_cast<int64_t>(rng() % 100000000);
  m.seq = static_cast<int64_t>(rng() % 1000);
  m.mode = robot_command_t::MODE_IDLE;
  return m;
}
template <>
inline sim_control_t plausible<sim_control_t>(std::mt19937_64& rng) {
  sim_control_t s{};
  s.utime = static_cast<int64_t>(rng() % 100000000);
  s.seq = static_cast<int64_t>(rng() % 1000);
  s.action = sim_control_t::ACTION_STOP_SCRIPT;
  return s;
}

// ---- the double fields of each type (to poison) ----------------------------------------------------------------

template <size_t N>
void addAll(std::vector<double*>& v, double (&a)[N]) {
  for (size_t i = 0; i < N; ++i) v.push_back(&a[i]);
}

inline std::vector<double*> doubleFields(robot_state_t& m) {
  std::vector<double*> v;
  addAll(v, m.q);
  addAll(v, m.qd);
  addAll(v, m.platform_pose);
  addAll(v, m.platform_twist);
  addAll(v, m.tau_measured);
  addAll(v, m.tau_limit);
  addAll(v, m.ee_pose_task);
  return v;
}
inline std::vector<double*> doubleFields(robot_command_t& m) {
  std::vector<double*> v;
  addAll(v, m.v_ref);
  return v;
}
inline std::vector<double*> doubleFields(wrench_estimate_t& m) {
  std::vector<double*> v;
  addAll(v, m.force);
  addAll(v, m.torque);
  v.push_back(&m.residual_norm);
  return v;
}
inline std::vector<double*> doubleFields(ft_sensor_t& m) {
  std::vector<double*> v;
  addAll(v, m.force);
  addAll(v, m.torque);
  return v;
}
inline std::vector<double*> doubleFields(ground_truth_t& m) {
  std::vector<double*> v;
  addAll(v, m.ext_force);
  addAll(v, m.ext_torque);
  addAll(v, m.demo_force);
  addAll(v, m.user_force);
  addAll(v, m.object_pose);
  v.push_back(&m.payload_kg);
  return v;
}
inline std::vector<double*> doubleFields(gmm_model_t& m) {
  std::vector<double*> v;
  for (double& p : m.priors) v.push_back(&p);
  for (auto& mu : m.means)
    for (double& x : mu) v.push_back(&x);
  for (auto& c : m.covariances)
    for (double& x : c) v.push_back(&x);
  for (double& s : m.stiffness) v.push_back(&s);
  for (double& s : m.norm_offset) v.push_back(&s);
  for (double& s : m.norm_scale) v.push_back(&s);
  addAll(v, m.target);
  addAll(v, m.start);
  v.push_back(&m.duration_s);
  return v;
}
inline std::vector<double*> doubleFields(task_status_t& m) {
  std::vector<double*> v;
  addAll(v, m.ee_position);
  addAll(v, m.ee_velocity);
  return v;
}
inline std::vector<double*> doubleFields(fault_t&) {
  return {};
}
inline std::vector<double*> doubleFields(health_t& m) {
  return {&m.uptime_s};
}
inline std::vector<double*> doubleFields(controller_mode_t& m) {
  std::vector<double*> v;
  addAll(v, m.x_target);
  v.push_back(&m.max_speed);
  return v;
}
inline std::vector<double*> doubleFields(sim_control_t& m) {
  return {&m.payload_kg};
}

/// Patches a big-endian int32 into an encoded buffer.
inline void putI32(std::vector<uint8_t>& b, size_t off, uint32_t v) {
  if (off + 4 > b.size()) return;
  for (int i = 0; i < 4; ++i) b[off + static_cast<size_t>(i)] = static_cast<uint8_t>(v >> (24 - 8 * i));
}

/// Offsets of the count / string-length fields of the variable-size types in an encoded message (after the
/// 8-byte hash), so a valid message can be given absurd lengths behind its valid hash.
inline std::vector<size_t> countOffsets(const gmm_model_t& g) {
  // hash 8, utime 8, version 8, stage 1 -> dim at 25, num_components at 29, first dim_names length at 33.
  std::vector<size_t> o = {25, 29, 33};
  size_t off = 33;
  for (const auto& s : g.dim_names) off += 4 + s.size() + 1;
  o.push_back(off);  // first dim_units length
  for (const auto& s : g.dim_units) off += 4 + s.size() + 1;
  off += 8 * g.priors.size() + 8 * g.priors.size() * static_cast<size_t>(g.dim);
  o.push_back(off);  // cov_size
  off += 4 + 8 * g.priors.size() * static_cast<size_t>(g.cov_size);
  o.push_back(off);  // num_stiffness
  off += 4 + 8 * g.stiffness.size();
  o.push_back(off);  // num_inputs
  off += 4 + 4 * g.inputs.size();
  o.push_back(off);  // num_outputs
  return o;
}
inline std::vector<size_t> countOffsets(const fault_t& f) {
  // hash 8, utime 8 -> source length at 16; code; reason length; detail length.
  const size_t src = 16, code = src + 4 + f.source.size() + 1, reason = code + 4,
               detail = reason + 4 + f.reason.size() + 1;
  return {src, reason, detail};
}
inline std::vector<size_t> countOffsets(const health_t& h) {
  // hash 8, utime 8 -> process length at 16; pid; uptime; num_channels; first channel name length.
  const size_t proc = 16, pid = proc + 4 + h.process.size() + 1, nch = pid + 4 + 8;
  return {proc, nch, nch + 4};
}

}  // namespace cocarry::faults

#pragma once
// The system's shared words, taken from the message types (lcmtypes/) so that each is defined once: the task's
// stages (gmm_model_t STAGE_*) and the controller's modes (robot_command_t MODE_*), each with its one name.
// Only the messages' constants are used: nothing here links LCM.
#include <cocarry/gmm_model_t.hpp>
#include <cocarry/robot_command_t.hpp>
#include <string>

namespace cocarry {

/// Task stages. A model is of LIFT, CARRY or LOWER; the reproduction (task_status_t) and the simulated people's
/// script (ground_truth_t) are also IDLE (not started) and DONE.
enum Stage : int {
  kStageIdle = gmm_model_t::STAGE_IDLE,
  kStageLift = gmm_model_t::STAGE_LIFT,
  kStageCarry = gmm_model_t::STAGE_CARRY,
  kStageLower = gmm_model_t::STAGE_LOWER,
  kStageDone = gmm_model_t::STAGE_DONE,
};
/// "idle", "lift", "carry", "lower", "done"; "?" for any other code.
const char* stageName(int stage);
/// The stage named `name` (as stageName spells it); -1 if none is.
int stageFromName(const std::string& name);

/// Controller modes, as robot_command_t::mode and controller_mode_t::mode carry them.
enum class ControlMode : int {
  Idle = robot_command_t::MODE_IDLE,
  Admittance = robot_command_t::MODE_ADMITTANCE,
  Track = robot_command_t::MODE_TRACK,
  Reconfigure = robot_command_t::MODE_RECONFIGURE,
  Reproduce = robot_command_t::MODE_REPRODUCE,
  SafeStop = robot_command_t::MODE_SAFE_STOP,
};
/// "idle", "admittance", "track", "reconfigure", "reproduce", "safe_stop"; "unknown" for any other code.
const char* modeName(int mode);
inline const char* modeName(ControlMode m) {
  return modeName(static_cast<int>(m));
}
/// The mode named `name` (as modeName spells it); -1 if none is.
int modeFromName(const std::string& name);

}  // namespace cocarry

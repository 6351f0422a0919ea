#include "cocarry/processes/viewer/channels.hpp"

#include "cocarry/generated/lcm_json.hpp"

namespace cocarry::viewer {

const std::vector<ChannelSpec>& allChannelSpecs() {
  static const std::vector<ChannelSpec> s = {
      {"STATE", "robot_state_t", true},
      {"GROUND_TRUTH", "ground_truth_t", true},
      {"WRENCH_ESTIMATE", "wrench_estimate_t", true},
      {"FT_SENSOR", "ft_sensor_t", true},
      {"DEMO_HANDLE_FT", "ft_sensor_t", true},
      {"COMMAND", "robot_command_t", true},
      {"TASK_STATUS", "task_status_t", false},
      {"FAULT", "fault_t", false},
      {"HEALTH", "health_t", false},
      {"GMM_MODEL", "gmm_model_t", false},
      {"CONTROLLER_MODE", "controller_mode_t", false},
      {"GOAL", "goal_t", false},
  };
  return s;
}

std::vector<ChannelSpec> availableChannelSpecs() {
  std::vector<ChannelSpec> out;
  for (const auto& c : allChannelSpecs())
    for (const auto& t : gen::types())
      if (c.type == t.name) out.push_back(c);
  return out;
}

}  // namespace cocarry::viewer

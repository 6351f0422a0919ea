#pragma once
// The channels the viewer serves: data, not code. An entry whose type has no .lcm file in this build (e.g. GOAL
// before lcmtypes/goal_t.lcm exists) is left out; adding the .lcm file adds the channel at the next build.
#include <string>
#include <vector>

namespace cocarry::viewer {

struct ChannelSpec {
  std::string name;  // unprefixed channel name, e.g. "STATE"
  std::string type;  // lcm type name, e.g. "robot_state_t"
  bool stream;       // one per state (1 kHz): latest-only inbox and rate-capped forwarding
};

/// Every channel the viewer may serve, in advertise order.
const std::vector<ChannelSpec>& allChannelSpecs();
/// Those whose type exists in this build (the generated schemas).
std::vector<ChannelSpec> availableChannelSpecs();

}  // namespace cocarry::viewer

#pragma once
// Conversions between LCM messages and library types. Messages are validated before they get here.
#include <cocarry/robot_command_t.hpp>
#include <cocarry/robot_state_t.hpp>
#include <cocarry/wrench_estimate_t.hpp>

#include "cocarry/model/robot_state.hpp"

namespace cocarry::bus {

RobotStateData fromMessage(const robot_state_t& m);
/// Fills a state message (the ee pose is computed by the caller's kinematics and passed in).
robot_state_t toMessage(const RobotStateData& s, const Eigen::Isometry3d& flange_world, int8_t plant_mode,
                        int64_t last_command_seq);
Vector6d wrenchFromMessage(const wrench_estimate_t& m);

template <size_t N, class V>
void copyTo(double (&dst)[N], const V& src) {
  for (size_t i = 0; i < N; ++i) dst[i] = src[static_cast<Eigen::Index>(i)];
}

}  // namespace cocarry::bus

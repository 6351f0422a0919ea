#pragma once
// The system's limits and shared defaults, each stated once. Structs take their defaults from here, checks compare
// against these, and a value that must agree between two places (a process's loop period and the plant's step)
// starts from the same constant.
#include <cstdint>

namespace cocarry {

/// Heaviest object the plant attaches and sim_control_t may ask for [kg] (the box and grasp model are validated up
/// to this).
constexpr double kMaxObjectMass = 8.0;

/// The control period: the plant's step, the observer's sample period, the controller's and its admittance's loop
/// period [s] (1 kHz).
constexpr double kControlDt = 1e-3;

/// Gravity [m/s^2], along -z of the task frame (the plant's scenario key plant.gravity, the observer's and the
/// models' default).
constexpr double kGravity = 9.81;

/// Socket receive buffer a subscriber asks for when it needs every message of the 1 kHz streams (udpm; the kernel
/// caps it at net.core.rmem_max, Debian's default 4 MB) [bytes].
constexpr int64_t kRecvBufBytes = int64_t{4} << 20;
/// The same for a subscriber that keeps several 1 kHz streams whole (the live learner) [bytes].
constexpr int64_t kLargeRecvBufBytes = int64_t{8} << 20;

}  // namespace cocarry

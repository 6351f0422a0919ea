#pragma once
// Real-time scheduling of a control-loop process (plant, observer, controller): `--rt-priority N` runs it under
// SCHED_FIFO at priority N, as a robot's control loop runs (ros2_control's controller manager does the same), so that
// no ordinary work on the machine delays its wake-ups. The processes block between messages and ticks, and the
// kernel's real-time throttling (sched_rt_runtime_us) keeps 5 % of every CPU for everything else.
#include <CLI/CLI.hpp>
#include <string>

namespace cocarry::bus {

struct SchedOptions {
  int rt_priority = 0;  // SCHED_FIFO priority 1..99; 0: the ordinary scheduler (SCHED_OTHER), left as it is
};

void addSchedOptions(CLI::App& app, SchedOptions& opt);

/// Applies `opt` to the calling thread (call it before the bus starts: LCM's receive thread inherits it). Throws
/// std::runtime_error naming what is missing when the process may not use SCHED_FIFO (root or CAP_SYS_NICE, or an
/// RLIMIT_RTPRIO of at least the priority). Returns a line for the process's start-up message ("" for priority 0).
std::string applySched(const SchedOptions& opt);

/// Whether this process may run at SCHED_FIFO `priority` (root or CAP_SYS_NICE, or RLIMIT_RTPRIO >= priority).
bool mayUseFifo(int priority);

}  // namespace cocarry::bus

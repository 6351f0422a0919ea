#pragma once
// Starts processes in order (each waits for the previous to be up), restarts those with restart: on-failure,
// fails loudly when a critical one dies, and stops everything in reverse order. No LCM: the bus is reached through
// hooks, so this runs in unit tests with fake health.
#include <cstdint>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "cocarry/tools/launch/launch_file.hpp"
#include "cocarry/tools/launch/process_group.hpp"

namespace cocarry::launch {

/// Launcher exit codes: util/error.hpp's kExitOk, kExitFailure, kExitBadInput (besides --until NAME, which returns
/// NAME's status, 128 + signal if it was killed).
using cocarry::ExitCode;
using cocarry::kExitBadInput;
using cocarry::kExitFailure;
using cocarry::kExitOk;

struct SupervisorOptions {
  std::string until;     // if set: exit with this process's status when it ends
  double poll_s = 0.02;  // loop period while nothing happens
  StopPolicy stop;
};

struct SupervisorHooks {
  /// Waits up to `seconds` for bus traffic (handling it). Default: sleeps.
  std::function<void(double seconds)> pump;
  /// True if a HEALTH message with process == name arrived at or after `since_us` (steadyUs clock).
  std::function<bool(const std::string& name, int64_t since_us)> health_seen;
  /// Non-zero: the signal that asks the launcher to stop (SIGINT, SIGTERM).
  std::function<int()> stop_requested;
  /// Optional: the process names HEALTH was seen from, for the health-timeout error.
  std::function<std::vector<std::string>()> health_names;
};

/// Monotonic microseconds (the clock health_seen's since_us is on).
int64_t steadyUs();

class Supervisor {
 public:
  Supervisor(std::vector<ProcSpec> specs, SupervisorOptions opt, SupervisorHooks hooks, std::ostream& log);
  /// Runs until the end (see ExitCode); all children are stopped when it returns.
  int run();
  /// Restarts performed per process (by spec order), for tests and the summary.
  const std::vector<int>& restarts() const { return restarts_; }

 private:
  enum class State { Pending, Starting, Up, Backoff, Done };
  bool spawn(size_t i, int& result);
  int onExit(const ExitEvent& ev);
  bool settledBefore(size_t n) const;
  std::string seenNames() const;
  std::vector<ProcSpec> specs_;
  SupervisorOptions opt_;
  SupervisorHooks hooks_;
  std::ostream& log_;
  ProcessGroup group_;
  std::vector<State> state_;
  std::vector<int64_t> started_us_, restart_at_us_;
  std::vector<int> restarts_;
};

}  // namespace cocarry::launch

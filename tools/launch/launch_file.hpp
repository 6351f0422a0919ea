#pragma once
// What to launch: a YAML launch file and/or --proc arguments, checked with errors that name the file, the
// process and the key. No LCM here.
#include <string>
#include <vector>

namespace cocarry::launch {

enum class Restart { Never, OnFailure };

struct LaunchDefaults {
  double timeout_s = 10.0;  // how long to wait for a process's first HEALTH
  int max_restarts = 3;     // restart: on-failure gives up after this many restarts
  double backoff_s = 0.5;   // first restart delay; doubles with each further restart
};

struct ProcSpec {
  std::string name;
  std::vector<std::string> cmd;  // argv; cmd[0] is looked up on PATH (the launcher's bin dir comes first)
  bool wait_health = true;       // wait for a HEALTH message with process == name before starting the next
  double timeout_s = 10.0;
  Restart restart = Restart::Never;
  bool critical = true;  // its death stops everything and makes the launcher fail
  int max_restarts = 3;
  double backoff_s = 0.5;
};

/// Reads a launch file: either a list of processes, or a map with key `processes:` holding that list.
/// Each entry: {name, cmd: [argv...], wait_health, timeout_s, restart: never|on-failure, critical,
/// max_restarts, backoff_s}. Throws InputError naming file, line, process and key on any mistake.
std::vector<ProcSpec> loadLaunchFile(const std::string& path, const LaunchDefaults& defaults);

/// Parses a command-line process: "NAME[:OPT,OPT...]=COMMAND LINE". The command line runs as `sh -c 'exec ...'`.
/// OPTs: nowait (no HEALTH wait), optional (not critical), restart (on-failure).
ProcSpec parseProcArg(const std::string& arg, const LaunchDefaults& defaults);

/// Names unique and non-empty, commands non-empty, numbers in range. Throws InputError.
void checkSpecs(const std::vector<ProcSpec>& specs);

}  // namespace cocarry::launch

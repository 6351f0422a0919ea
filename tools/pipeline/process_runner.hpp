#pragma once
// Runs one child process to its end from an argument vector (fork/exec through launch::ProcessGroup, no shell).
#include <functional>
#include <string>
#include <vector>

#include "cocarry/tools/launch/process_group.hpp"

namespace cocarry::pipeline {

/// Starts `argv` (argv[0] a path, or a name looked up in PATH) and waits for it to end, checking `interrupted`
/// every 20 ms. Returns how it ended. Throws launch::LaunchError if it cannot be started, and std::runtime_error
/// ("interrupted") when `interrupted()` turns true first; the child is then stopped (SIGINT, SIGTERM, SIGKILL).
launch::ExitStatus runToEnd(const std::string& name, const std::vector<std::string>& argv,
                            const std::function<bool()>& interrupted);

/// The argument vector as one line, for messages ("a b c"; no quoting: it is never run by a shell).
std::string describeArgv(const std::vector<std::string>& argv);

}  // namespace cocarry::pipeline

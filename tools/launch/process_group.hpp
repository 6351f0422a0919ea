#pragma once
// A group of child processes started in order and stopped in reverse order. No LCM here.
// Each child runs in its own process group, so a terminal's Ctrl-C reaches only the launcher, which then stops
// the children in the order it chooses; signals go to the child's whole group (a `sh -c` wrapper and its children).
#include <sys/types.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "cocarry/util/error.hpp"

namespace cocarry::launch {

using cocarry::LaunchError;

/// How a child ended.
struct ExitStatus {
  bool signaled = false;
  int code = 0;    // exit code when !signaled
  int signal = 0;  // terminating signal when signaled
  bool success() const { return !signaled && code == 0; }
  /// Shell convention: the code, or 128 + signal.
  int shellCode() const { return signaled ? 128 + signal : code; }
  /// "exit status 3" / "killed by signal 9 (Killed)".
  std::string describe() const;
  static ExitStatus fromWaitStatus(int wstatus);
};

struct StopPolicy {
  double sigint_grace_s = 3.0;   // after SIGINT, wait this long before SIGTERM
  double sigterm_grace_s = 2.0;  // after SIGTERM, wait this long before SIGKILL
};

struct ExitEvent {
  int index;
  std::string name;
  ExitStatus status;
};

/// Makes the calling process a child subreaper (orphaned grandchildren are re-parented to it) and reaps with
/// waitpid(-1): use one ProcessGroup per process, and fork no other children in that process.
class ProcessGroup {
 public:
  explicit ProcessGroup(StopPolicy policy = {});
  ~ProcessGroup();  // stops whatever still runs
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;

  /// Adds a slot for a named process (not started). Returns its index.
  int add(const std::string& name, const std::vector<std::string>& argv);
  /// Starts (or restarts) slot `index`. Throws LaunchError naming the process if fork or exec fails
  /// (e.g. "cannot execute 'foo': No such file or directory").
  void start(int index);
  /// Reaps children that have ended, without blocking.
  std::vector<ExitEvent> poll();
  bool running(int index) const;
  pid_t pid(int index) const;
  const std::string& name(int index) const;
  int size() const { return static_cast<int>(procs_.size()); }
  /// Sends `sig` to the process group of slot `index` if it runs.
  void signal(int index, int sig);
  /// Stops one child: SIGINT, then SIGTERM after the grace period, then SIGKILL. Returns how it ended.
  ExitStatus stop(int index);
  /// Stops all running children in reverse start order. Returns their exit events.
  std::vector<ExitEvent> stopAll();

 private:
  struct Proc {
    std::string name;
    std::vector<std::string> argv;
    pid_t pid = -1;
    int64_t start_seq = -1;  // order of the latest start, for reverse-order stopping
    ExitStatus last;         // how the latest run ended
  };
  void reap(std::vector<ExitEvent>* out);
  bool waitFor(int index, double seconds, ExitStatus& st);
  bool waitGroupGone(pid_t pgid, double seconds);
  bool groupAlive(pid_t pgid) const;
  StopPolicy policy_;
  std::vector<Proc> procs_;
  int64_t starts_ = 0;
};

}  // namespace cocarry::launch

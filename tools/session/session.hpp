#pragma once
// A session: processes started in order (each awaited on HEALTH), observed on the bus, stopped in reverse order.
// A process that dies while the session runs ends it with an error naming the process and how it ended.
#include <cocarry/fault_t.hpp>
#include <cocarry/health_t.hpp>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "cocarry/bus/health.hpp"
#include "cocarry/bus/inbox.hpp"
#include "cocarry/tools/launch/cpu_lease.hpp"
#include "cocarry/tools/launch/process_group.hpp"

namespace cocarry::session {

using cocarry::SessionError;

/// Directory of the running executable (where the sibling cocarry binaries are).
std::string binDir();
/// Re-executes this program inside a private network namespace (cocarry-netns) unless already in one.
/// Returns only when already inside; otherwise execs (or throws SessionError).
void ensureNetns(int argc, char** argv);

struct ProcSpec {
  std::string name;               // process name as it appears in HEALTH (cocarry-xxx), or a label
  std::vector<std::string> argv;  // argv[0] without '/' is resolved in binDir() first, then PATH
  bool wait_health = true;        // wait for HEALTH from `name` before starting the next
  bool may_exit = false;          // exiting (status 0) ends nothing by itself
};

class Session {
 public:
  Session(bus::Bus& bus, bus::ProcessMonitor& monitor, double health_timeout_s = 10.0,
          launch::StopPolicy stop_policy = {});
  ~Session();
  void add(const ProcSpec& spec);
  /// Runs the session's processes (and this one while it lasts) on one core, leased in `lease_dir`
  /// (launch::CpuLease; for a lockstep loop, which loses nothing on one core). Call before start(); an empty
  /// directory leaves them where the kernel puts them. A lease that cannot be taken is reported on stderr and the
  /// session runs unpinned.
  /// `only_when_shared`: hold the lease but stay where the kernel puts the processes while no other lease is held
  /// (a loop alone ran 10.8x real time unpinned against 9.85x on one core: BENCHMARKS.md "Session 19"), pinned
  /// while another is (two loops side by side ran faster each on a core of its own), checked with the rebalance.
  void pinToOneCore(const std::string& lease_dir, bool only_when_shared = false) {
    lease_dir_ = lease_dir;
    only_when_shared_ = only_when_shared;
  }
  /// The core the session runs on (-1: unpinned).
  int pinnedCpu() const { return lease_ && pinned_ ? lease_->cpu() : -1; }
  /// Starts every process in order. Throws SessionError if one fails to start or to report health in time.
  void start();
  /// Handles the bus and watches the processes until `done()` is true (returns true), the timeout (wall) passes
  /// (returns false), or a process exits (returns true if it is `until` and exited 0, else throws).
  bool runUntil(const std::function<bool()>& done, double timeout_s, const std::string& until = "");
  /// Stops what still runs, in reverse start order; returns how each of those ended.
  std::vector<launch::ExitEvent> stop();
  /// Faults seen on the bus (active raises), as "source: reason (detail)".
  const std::vector<std::string>& faults() const { return faults_; }
  launch::ProcessGroup& group() { return group_; }

 private:
  /// How often a pinned session looks for a core with two fewer leases than its own [us].
  static constexpr int64_t kRebalanceUs = 500000;
  void rebalance();
  bus::Bus& bus_;
  double health_timeout_s_;
  launch::ProcessGroup group_;
  std::vector<ProcSpec> specs_;
  std::set<std::string> healthy_;
  std::vector<std::string> faults_;
  bus::Inbox<health_t> health_;
  bus::Inbox<fault_t> fault_;
  std::string lease_dir_;
  std::unique_ptr<launch::CpuLease> lease_;
  std::vector<int> unpinned_cpus_;  // this process's cores before the lease
  bool only_when_shared_ = false;
  bool pinned_ = false;  // the session's processes are on the lease's core now
  void applyLease();     // pins or unpins to what the lease and only_when_shared_ ask for now
  int64_t next_rebalance_us_ = 0;
};

}  // namespace cocarry::session

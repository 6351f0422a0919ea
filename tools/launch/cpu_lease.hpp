#pragma once
// One core for one lockstep loop. A lockstep loop (plant -> observer -> controller -> plant) runs one process at a
// time, so it loses nothing on a single core, and on this VM every wake-up that crosses cores costs an
// inter-processor interrupt: measured with bench/loop/run-demo-cpu.sh, two loops side by side took 125 us of CPU per
// tick and 6.9-8.8x real time unpinned, 100-106 us and 9.4-9.8x each on a core of its own (BENCHMARKS.md,
// "Session 17"). Loops started by independent processes (cocarry-run's workers, each in a namespace of its own, the
// goals run, IV-B) share the cores through leases: lock files in one directory, one per held lease, counted under
// a lock of the directory. A lease goes to the allowed core with the fewest leases, and moves when another core has
// two fewer (a loop ended there). flock(2) releases a dead holder's lease with its descriptor. No LCM here.
#include <sys/types.h>

#include <memory>
#include <string>
#include <vector>

#include "cocarry/util/error.hpp"

namespace cocarry::launch {

class CpuLease {
 public:
  /// Takes a lease in `dir` (created if missing) on the core, among those this process may run on, with the fewest
  /// leases held (ties: the lowest number). Returns nullptr when fewer than two cores are allowed (nothing to
  /// choose). Throws LaunchError naming the directory if it cannot be created or locked.
  static std::unique_ptr<CpuLease> acquire(const std::string& dir);
  ~CpuLease();
  CpuLease(const CpuLease&) = delete;
  CpuLease& operator=(const CpuLease&) = delete;

  int cpu() const { return cpu_; }
  /// Leases held on each allowed core now (this one included), in the order of cpus().
  std::vector<int> counts() const;
  const std::vector<int>& cpus() const { return cpus_; }
  /// Moves this lease to the core with the fewest leases if that has at least two fewer than this one's (one loop
  /// moved evens them). Returns true if it moved (cpu() is then the new core).
  bool rebalance();

  /// Pins `pid`'s threads and those of its descendants to `cpu` (pid 0: this process). Processes that end while it
  /// runs are skipped. Returns how many threads it pinned.
  static int pinTree(pid_t pid, int cpu);
  /// Sets `pid`'s threads and descendants' back to `cpus` (what the process was allowed before it was pinned).
  static int unpinTree(pid_t pid, const std::vector<int>& cpus);

 private:
  CpuLease(std::string dir, std::vector<int> cpus);
  /// Under the directory's lock: leases per allowed core (excluding this one's own when `exclude_own`).
  std::vector<int> countLocked(bool exclude_own) const;
  /// Takes a free slot on `cpu` (the directory's lock held); returns its descriptor.
  int takeSlot(int cpu);
  int lockDir() const;  // the directory's lock (blocking); returns its descriptor
  std::string dir_;
  std::vector<int> cpus_;
  int cpu_ = -1;
  int slot_fd_ = -1;
  std::string slot_path_;
};

/// The cores this process may run on (sched_getaffinity), ascending.
std::vector<int> allowedCpus();

}  // namespace cocarry::launch

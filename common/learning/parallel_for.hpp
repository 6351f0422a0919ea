#pragma once
// Fork-join over threads (internal to cocarry_learning): the E-step's parallel chunks.
#include <thread>
#include <vector>

namespace cocarry::learning::detail {

/// Threads for a requested count: `requested` if > 0, else std::thread::hardware_concurrency() (at least 1).
int threadCount(int requested);

/// Runs worker(t) for every t in [0, n): t = 0 on the calling thread, the others each on a thread of its own; returns
/// when all have finished. n <= 1 runs worker(0) only, on the calling thread.
template <class Worker>
void runOnThreads(int n, const Worker& worker) {
  if (n <= 1) {
    worker(0);
    return;
  }
  std::vector<std::thread> pool;
  for (int t = 1; t < n; ++t) pool.emplace_back(worker, t);
  worker(0);
  for (auto& th : pool) th.join();
}

}  // namespace cocarry::learning::detail

#pragma once
// Per-channel counts of accepted and rejected messages, health publication at 1 Hz, and named faults.
#include <cocarry/fault_t.hpp>
#include <cocarry/health_t.hpp>
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "cocarry/bus/bus.hpp"

namespace cocarry::bus {

struct ChannelStats {
  std::string channel;
  int64_t accepted = 0;
  int64_t rejected_decode = 0;
  int64_t rejected_invalid = 0;
  std::string last_reject_reason;
};

/// Names one process on the bus: publishes health_t at 1 Hz and fault_t on every raise and clear.
class ProcessMonitor {
 public:
  ProcessMonitor(Bus& bus, std::string process_name);
  ChannelStats& channel(const std::string& name);
  /// Call often; publishes health when a second has passed.
  void tick();
  /// When tick() next publishes [us, bus clock]: a node's deadline includes it.
  int64_t nextHealthUs() const { return last_health_us_ + kHealthPeriodUs; }
  static constexpr int64_t kHealthPeriodUs = 1000000;
  void publishHealth();
  /// Raises a fault once (repeated raises with the same code while active are not re-published).
  void raise(int32_t code, const std::string& reason, const std::string& detail);
  void clear(int32_t code);
  bool active(int32_t code) const;
  int activeCount() const;
  const std::string& name() const { return name_; }
  const std::deque<std::unique_ptr<ChannelStats>>& stats() const { return stats_; }

 private:
  Bus& bus_;
  std::string name_;
  int64_t start_us_;
  int64_t last_health_us_ = 0;
  std::deque<std::unique_ptr<ChannelStats>> stats_;  // stable addresses
  std::map<int32_t, std::string> active_;            // code -> reason
};

}  // namespace cocarry::bus

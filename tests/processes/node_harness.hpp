#pragma once
// In-process harness for node unit tests: a ManualClock, an in-process bus (memq://) carrying it, a monitor, and
// typed captures of what the node publishes. Nothing leaves the process and nothing waits on the wall clock.
#include <cocarry/fault_t.hpp>
#include <lcm/lcm-cpp.hpp>

#include <string>
#include <vector>

#include "cocarry/bus/bus.hpp"
#include "cocarry/bus/clock.hpp"
#include "cocarry/bus/health.hpp"
#include "cocarry/bus/node.hpp"

namespace cocarry::test {

/// Every message of one channel, decoded.
template <class T>
class Capture {
 public:
  Capture(bus::Bus& bus, const std::string& channel) : lcm_(bus.lcm()) {
    sub_ = lcm_.subscribe(channel, &Capture::onMessage, this);
    sub_->setQueueCapacity(100000);
  }
  ~Capture() { lcm_.unsubscribe(sub_); }
  Capture(const Capture&) = delete;
  Capture& operator=(const Capture&) = delete;
  std::vector<T> all;
  const T& last() const { return all.back(); }
  size_t size() const { return all.size(); }

 private:
  void onMessage(const lcm::ReceiveBuffer*, const std::string&, const T* m) { all.push_back(*m); }
  lcm::LCM& lcm_;
  lcm::Subscription* sub_ = nullptr;
};

/// The clock and the in-process bus of one test.
struct InProcessBus {
  explicit InProcessBus(const std::string& process = "test-node")
      : bus(bus::BusOptions{"memq://", false, ""}, clock), monitor(bus, process), faults(bus, bus.channels().fault) {}
  /// Delivers everything published so far (to the node's Inboxes and to the captures), then lets the node act.
  void pump(bus::Node& node) {
    while (bus.handleOnce(0)) {
    }
    node.onTime(clock.monotonicUs());
    while (bus.handleOnce(0)) {
    }
  }
  /// Advances the clock by dt_us and lets the node act on the new time (and on what it published).
  void advance(bus::Node& node, int64_t dt_us) {
    clock.advanceUs(dt_us);
    pump(node);
  }
  template <class T>
  void publish(const std::string& channel, const T& m) {
    bus.publish(channel, m);
  }
  /// True if a FAULT with this reason was raised (active) and, if `cleared`, later cleared.
  bool faultRaised(const std::string& reason) const {
    for (const auto& f : faults.all)
      if (f.reason == reason && f.active) return true;
    return false;
  }
  bool faultCleared(const std::string& reason) const {
    for (const auto& f : faults.all)
      if (f.reason == reason && !f.active) return true;
    return false;
  }

  bus::ManualClock clock;
  bus::Bus bus;
  bus::ProcessMonitor monitor;
  Capture<fault_t> faults;
};

}  // namespace cocarry::test

#include "cocarry/bus/health.hpp"

#include <unistd.h>

#include <iostream>

namespace cocarry::bus {

ProcessMonitor::ProcessMonitor(Bus& bus, std::string process_name)
    : bus_(bus), name_(std::move(process_name)), start_us_(bus.clock().monotonicUs()) {}

ChannelStats& ProcessMonitor::channel(const std::string& name) {
  for (auto& s : stats_)
    if (s->channel == name) return *s;
  stats_.push_back(std::make_unique<ChannelStats>());
  stats_.back()->channel = name;
  return *stats_.back();
}

void ProcessMonitor::tick() {
  const int64_t now = bus_.clock().monotonicUs();
  if (now - last_health_us_ >= kHealthPeriodUs) {
    last_health_us_ = now;
    publishHealth();
  }
}

void ProcessMonitor::publishHealth() {
  health_t h;
  h.utime = bus_.clock().wallUs();
  h.process = name_;
  h.pid = static_cast<int32_t>(getpid());
  h.uptime_s = (bus_.clock().monotonicUs() - start_us_) * 1e-6;
  h.num_channels = static_cast<int32_t>(stats_.size());
  for (const auto& s : stats_) {
    h.channels.push_back(s->channel);
    h.accepted.push_back(s->accepted);
    h.rejected_decode.push_back(s->rejected_decode);
    h.rejected_invalid.push_back(s->rejected_invalid);
    h.last_reject_reason.push_back(s->last_reject_reason);
  }
  h.active_faults = activeCount();
  bus_.publish(bus_.channels().health, h);
}

void ProcessMonitor::raise(int32_t code, const std::string& reason, const std::string& detail) {
  if (active_.count(code)) return;
  active_[code] = reason;
  fault_t f;
  f.utime = bus_.clock().wallUs();
  f.source = name_;
  f.code = code;
  f.reason = reason;
  f.detail = detail;
  f.active = true;
  bus_.publish(bus_.channels().fault, f);
  std::cerr << name_ << ": FAULT " << reason << ": " << detail << std::endl;
}

void ProcessMonitor::clear(int32_t code) {
  const auto it = active_.find(code);
  if (it == active_.end()) return;
  fault_t f;
  f.utime = bus_.clock().wallUs();
  f.source = name_;
  f.code = code;
  f.reason = it->second;
  f.detail = "cleared";
  f.active = false;
  active_.erase(it);
  bus_.publish(bus_.channels().fault, f);
  std::cerr << name_ << ": cleared " << f.reason << std::endl;
}

bool ProcessMonitor::active(int32_t code) const {
  return active_.count(code) > 0;
}
int ProcessMonitor::activeCount() const {
  return static_cast<int>(active_.size());
}

}  // namespace cocarry::bus

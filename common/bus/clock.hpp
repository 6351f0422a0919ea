#pragma once
// The one source of time for nodes. A node never reads a clock of its own or sleeps: it is handed the time by the
// run loop (run_loop.hpp), and the Inbox stamps receipts with the bus's clock. SystemClock is the real one;
// ManualClock is advanced by hand (unit tests of timing rules: watchdogs, timeouts, stale inputs).
#include <cstdint>

namespace cocarry::bus {

class Clock {
 public:
  virtual ~Clock() = default;
  /// Monotonic time [us], for timeouts and receipt times.
  virtual int64_t monotonicUs() const = 0;
  /// Wall time [us] (CLOCK_REALTIME, as LCM's log timestamps), for utime stamps of events.
  virtual int64_t wallUs() const = 0;
  /// Blocks until monotonicUs() >= t_us. Only the run loop calls it.
  virtual void sleepUntilUs(int64_t t_us) = 0;
  /// True for a clock that advances by itself (the run loop may then block on the bus until a deadline).
  virtual bool advancesByItself() const = 0;
};

class SystemClock final : public Clock {
 public:
  int64_t monotonicUs() const override;
  int64_t wallUs() const override;
  void sleepUntilUs(int64_t t_us) override;
  bool advancesByItself() const override { return true; }
};

/// The process-wide real clock.
SystemClock& systemClock();

/// A clock that stands still until it is set or advanced; sleeping jumps to the wake-up time.
class ManualClock final : public Clock {
 public:
  explicit ManualClock(int64_t start_us = 1000000) : now_us_(start_us) {}
  int64_t monotonicUs() const override { return now_us_; }
  int64_t wallUs() const override { return kWallOffsetUs + now_us_; }
  void sleepUntilUs(int64_t t_us) override {
    if (t_us > now_us_) now_us_ = t_us;
  }
  bool advancesByItself() const override { return false; }
  void advanceUs(int64_t dt_us) { now_us_ += dt_us; }
  void advance(double dt_s) { now_us_ += static_cast<int64_t>(dt_s * 1e6 + (dt_s >= 0 ? 0.5 : -0.5)); }

 private:
  static constexpr int64_t kWallOffsetUs = 1700000000000000;  // a plausible epoch time, so wall stamps look real
  int64_t now_us_;
};

}  // namespace cocarry::bus

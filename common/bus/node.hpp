#pragma once
// A process's logic as a clocked state machine. Messages reach a node through the callbacks of its Inboxes (during
// Bus::handleOnce); time reaches it only through onTime(now). It never reads a clock or sleeps, so a unit test
// drives it with a ManualClock and an in-process bus (memq://), and every timing rule is tested deterministically.
// The run loop (run_loop.hpp) is the one place that waits: on the bus until the node's next deadline.
#include <cstdint>
#include <limits>

namespace cocarry::bus {

class Node {
 public:
  /// No deadline: wake only for messages.
  static constexpr int64_t kNever = std::numeric_limits<int64_t>::max();

  virtual ~Node() = default;
  /// Called once by the run loop before anything else (first publication, first deadline).
  virtual void start(int64_t /*now_us*/) {}
  /// Fires what is due at now_us (monotonic [us]): steps, timeouts, periodic publications. Called at deadlines and
  /// after every message handled; a call with nothing due does nothing.
  virtual void onTime(int64_t now_us) = 0;
  /// The monotonic time [us] at which onTime must be called again even if no message arrives (kNever: none).
  virtual int64_t deadlineUs() const = 0;
  /// True when the node has finished its job (the process then exits with exitCode()).
  virtual bool finished() const { return false; }
  virtual int exitCode() const { return 0; }
};

}  // namespace cocarry::bus

#pragma once
// The one run loop every process uses: hands the node its messages and the time, and waits on the bus until the
// node's next deadline. With a clock that advances by itself (SystemClock) it waits on the bus's socket until a
// message is ready or the deadline comes, to the microsecond; with a ManualClock it drains the in-process bus and
// jumps the clock to the deadline (deterministic unit tests).
#include <functional>

#include "cocarry/bus/bus.hpp"
#include "cocarry/bus/node.hpp"

namespace cocarry::bus {

struct RunLoopOptions {
  int max_block_ms = 100;  // longest single wait in the bus, so a stop request is seen within this [ms]
};

class RunLoop {
 public:
  using StopPredicate = std::function<bool()>;
  RunLoop(Bus& bus, Node& node, RunLoopOptions opt = {});
  /// Runs until stop() is true or the node has finished; returns the node's exit code.
  int run(const StopPredicate& stop);
  /// One iteration: fire what is due, then wait for a message or the next deadline (or cap_us), whichever is first.
  void iterate(int64_t cap_us = Node::kNever);
  /// Runs iterations until the clock has reached t_us (ManualClock tests) or the node finished.
  void runUntil(int64_t t_us);

 private:
  void waitUntil(int64_t due_us);

  Bus& bus_;
  Node& node_;
  RunLoopOptions opt_;
  bool started_ = false;
};

}  // namespace cocarry::bus

#include "bus/run_loop.hpp"

#include <algorithm>

namespace cocarry::bus {

RunLoop::RunLoop(Bus& bus, Node& node, RunLoopOptions opt) : bus_(bus), node_(node), opt_(opt) {}

void RunLoop::iterate(int64_t cap_us) {
  Clock& clock = bus_.clock();
  if (!started_) {
    started_ = true;
    node_.start(clock.monotonicUs());
  }
  node_.onTime(clock.monotonicUs());
  if (node_.finished()) return;
  waitUntil(std::min(node_.deadlineUs(), cap_us));
}

void RunLoop::waitUntil(int64_t due_us) {
  Clock& clock = bus_.clock();
  if (!clock.advancesByItself()) {
    // In-process bus: take everything queued; only when nothing is left does time move on to the deadline.
    bool any = false;
    while (bus_.handleOnce(0)) any = true;
    if (!any && due_us != Node::kNever) clock.sleepUntilUs(due_us);
    return;
  }
  const int64_t now = clock.monotonicUs();
  const int64_t left_us = due_us == Node::kNever ? int64_t{opt_.max_block_ms} * 1000 : due_us - now;
  if (left_us <= 0) {
    while (bus_.handleOnce(0)) {
    }
  } else if (left_us >= 1000) {
    // LCM waits in whole milliseconds: block until a message or the last millisecond before the deadline.
    bus_.handleOnce(static_cast<int>(std::min<int64_t>(left_us / 1000, opt_.max_block_ms)));
  } else {
    clock.sleepUntilUs(due_us);  // the last fraction of a millisecond, exactly
    while (bus_.handleOnce(0)) {
    }
  }
}

int RunLoop::run(const StopPredicate& stop) {
  while (!stop() && !node_.finished()) iterate();
  return node_.exitCode();
}

void RunLoop::runUntil(int64_t t_us) {
  while (!node_.finished() && bus_.clock().monotonicUs() < t_us) iterate(t_us);
}

}  // namespace cocarry::bus

#include "cocarry/bus/run_loop.hpp"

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
  const int64_t max_us = int64_t{opt_.max_block_ms} * 1000;
  const int64_t left_us = due_us == Node::kNever ? max_us : std::min(due_us - now, max_us);
  // Wait on the bus's socket with a microsecond timeout: a message is handled as soon as it is ready, and the node
  // is called again at its deadline to the microsecond (a real-time plant's 1 kHz tick).
  if (left_us <= 0) {
    while (bus_.handleOnce(0)) {
    }
  } else if (bus_.waitReadable(left_us)) {
    bus_.handleReady();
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

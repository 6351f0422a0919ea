#include "cocarry/processes/logger/record_node.hpp"

#include <algorithm>

namespace cocarry::logger {
namespace {
int64_t us(double s) {
  return static_cast<int64_t>(s * 1e6);
}
}  // namespace

RecordNode::RecordNode(bus::ProcessMonitor& monitor, Recorder& recorder, const RecordTiming& timing)
    : monitor_(monitor), rec_(recorder), timing_(timing) {}

void RecordNode::start(int64_t now_us) {
  t0_us_ = last_flush_us_ = last_event_us_ = now_us;
  monitor_.publishHealth();
}

void RecordNode::onTime(int64_t now_us) {
  if (finished_) return;
  if (rec_.totalEvents() != events_seen_) {
    events_seen_ = rec_.totalEvents();
    last_event_us_ = now_us;
  }
  if (!draining_) {
    if (stop_requested_ || (timing_.duration_s > 0 && now_us - t0_us_ >= us(timing_.duration_s))) {
      draining_ = true;
      drain_start_us_ = last_event_us_ = now_us;
    } else {
      monitor_.tick();
      if (now_us - last_flush_us_ > us(timing_.flush_s)) {
        rec_.flush();
        last_flush_us_ = now_us;
      }
      return;
    }
  }
  // Draining: what is already queued is still recorded; stop after drain_s without an event, max_drain_s in all.
  if (now_us - last_event_us_ >= us(timing_.drain_s) || now_us - drain_start_us_ >= us(timing_.max_drain_s)) {
    rec_.flush();
    end_us_ = now_us;
    finished_ = true;
  }
}

int64_t RecordNode::deadlineUs() const {
  if (finished_) return kNever;
  if (draining_) return std::min(last_event_us_ + us(timing_.drain_s), drain_start_us_ + us(timing_.max_drain_s));
  if (stop_requested_) return 0;
  int64_t due = std::min(monitor_.nextHealthUs(), last_flush_us_ + us(timing_.flush_s) + 1);
  if (timing_.duration_s > 0) due = std::min(due, t0_us_ + us(timing_.duration_s));
  return due;
}

void runBatched(RecordNode& node, Recorder& rec, MulticastSource& source, bus::Clock& clock,
                const std::function<bool()>& stop, const RecordTiming& timing) {
  const auto sink = [&rec](const WireMessage& m) { rec.record(*m.channel, m.data, m.size, m.recv_utime); };
  node.start(clock.monotonicUs());
  const int64_t max_batch_us = us(timing.batch_s);
  int64_t batch_us = max_batch_us;
  for (;;) {
    if (stop()) node.requestStop();
    node.onTime(clock.monotonicUs());
    if (node.finished()) break;
    const int64_t now = clock.monotonicUs();
    const int64_t due = node.deadlineUs();
    int64_t left = std::min(due == bus::Node::kNever ? us(timing.max_block_s) : due - now, us(timing.max_block_s));
    const int64_t release = source.heldReleaseInUs(clock.wallUs());
    if (release >= 0) left = std::min(left, release);  // held messages are written on time, traffic or not
    if (left > 0 && source.waitReadable(left)) {
      // Something is queued: let more arrive, then take it all in one pass (the saving per message).
      if (batch_us > 0) clock.sleepUntilUs(std::min(clock.monotonicUs() + batch_us, due));
    }
    // One write(2) per batch: the file is at most a batch (and the reorder window) behind the bus, so a logger
    // killed with SIGKILL loses that much, not a stdio buffer's worth.
    if (source.drain(clock.wallUs(), false, sink) > 0) rec.flush();
    if (source.lastFill() > timing.max_fill)
      batch_us /= 2;  // 1 us halves to 0: then every datagram is taken as it comes
    else if (source.lastFill() < timing.max_fill / 4 && batch_us < max_batch_us)
      batch_us = std::min(max_batch_us, std::max<int64_t>(2 * batch_us, 1));
  }
  source.drain(clock.wallUs(), true, sink);
  rec.flush();
}

}  // namespace cocarry::logger

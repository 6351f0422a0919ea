#pragma once
// The recording logger as a clocked state machine (bus::Node): the Recorder takes every event of the chosen
// channels; the node flushes periodically, ends at its duration or on a stop request, then drains what is still
// queued (until drain_s without an event, max_drain_s in all) and finishes.
#include <functional>

#include "cocarry/bus/clock.hpp"
#include "cocarry/bus/node.hpp"
#include "cocarry/processes/logger/multicast_source.hpp"
#include "cocarry/processes/logger/recorder.hpp"

namespace cocarry::logger {

struct RecordTiming {
  double duration_s = 0;     // stop recording after this long (0: until requestStop) [s]
  double flush_s = 1.0;      // flush the file at this period [s]
  double drain_s = 0.2;      // on stop, keep recording until this long without an event [s]
  double max_drain_s = 5.0;  // on stop, drain for at most this long [s]
  // Reading the sockets directly (MulticastSource): after the first datagram is queued, sleep this long and then
  // take everything queued at once. Bounded by the socket receive buffer: batch_s * (datagrams/s) * (kernel bytes
  // per datagram, ~1.3 KB for a 450 B STATE) must stay well below it (BENCHMARKS.md "Session 9": 5 ms fill ~3 % of
  // 8 MiB at a lockstep demonstration's ~34 000 datagrams/s). The loop enforces it: the interval halves whenever a
  // drain finds a buffer fuller than max_fill, and grows back (doubling, up to batch_s) below max_fill / 4 [s].
  double batch_s = 0.005;
  double max_fill = 0.25;    // receive-buffer fill at a drain above which the batch interval is halved [0..1]
  double max_block_s = 0.1;  // longest single wait for a datagram, so a stop request is seen within it [s]
};

class RecordNode final : public bus::Node {
 public:
  RecordNode(bus::ProcessMonitor& monitor, Recorder& recorder, const RecordTiming& timing);
  void start(int64_t now_us) override;
  void onTime(int64_t now_us) override;
  int64_t deadlineUs() const override;
  bool finished() const override { return finished_; }
  /// Ends the recording phase at the next onTime (SIGINT/SIGTERM); the drain follows.
  void requestStop() { stop_requested_ = true; }
  bool draining() const { return draining_; }
  /// Time from start to the end of the drain [us].
  int64_t elapsedUs() const { return end_us_ - t0_us_; }

 private:
  bus::ProcessMonitor& monitor_;
  Recorder& rec_;
  RecordTiming timing_;
  int64_t t0_us_ = 0, last_flush_us_ = 0, drain_start_us_ = 0, last_event_us_ = 0, end_us_ = 0;
  int64_t events_seen_ = 0;
  bool stop_requested_ = false, draining_ = false, finished_ = false;
};

/// Runs `node` over `source` until it has finished: waits for a datagram (or the node's next deadline), sleeps
/// the batch interval (never past the deadline; adapted to the buffer fill as RecordTiming says), hands every
/// message queued to the recorder (flushing the file after each batch), and calls the node on time;
/// `stop()` is polled on every wake-up (SIGINT/SIGTERM) and starts the node's drain. At the end everything still
/// held (ordering) or queued is recorded and the file flushed.
void runBatched(RecordNode& node, Recorder& rec, MulticastSource& source, bus::Clock& clock,
                const std::function<bool()>& stop, const RecordTiming& timing);

}  // namespace cocarry::logger

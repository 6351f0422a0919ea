#pragma once
// THE guarded subscription path every process uses: raw bytes -> structural wire check -> decode inside try ->
// semantic validation -> (optional) sequence check -> accepted. Every rejection is counted per channel and reason
// (published by ProcessMonitor on HEALTH). Command/state channels keep only the latest message
// (queue capacity 1); bulk channels (models) get a deep queue and a callback per message.
#include <lcm/lcm-cpp.hpp>

#include <functional>
#include <optional>
#include <string>

#include "cocarry/bus/bus.hpp"
#include "cocarry/bus/health.hpp"
#include "cocarry/bus/validate.hpp"
#include "cocarry/bus/wire_check.hpp"

namespace cocarry::bus {

struct InboxOptions {
  int queue_capacity = 1;                 // 1 = latest only (command / state convention)
  bool require_increasing_seq = false;    // reject messages whose seq (else state_seq) does not increase (replays)
  int64_t seq_reset_silence_us = 500000;  // a lower seq is accepted as a restarted sender after this silence
};

/// Decodes one raw buffer through the guarded path, without a bus. Returns the reason on failure.
template <class T>
bool guardedDecode(const void* data, size_t size, T& out, std::string& why, bool& decode_error) {
  decode_error = true;
  if (!wireCheck<T>(static_cast<const uint8_t*>(data), size, why)) return false;
  try {
    if (out.decode(data, 0, static_cast<int>(size)) != static_cast<int>(size)) {
      why = "decode failed";
      return false;
    }
  } catch (const std::exception& e) {
    why = std::string("decode threw: ") + e.what();
    return false;
  }
  decode_error = false;
  return validate<T>(out, why);
}

template <class T>
class Inbox {
 public:
  using Callback = std::function<void(const T&)>;
  Inbox(Bus& bus, ProcessMonitor& monitor, const std::string& channel, InboxOptions opt = {}, Callback cb = {})
      : stats_(monitor.channel(channel)), opt_(opt), cb_(std::move(cb)), clock_(bus.clock()), bus_(bus) {
    sub_ = bus.subscribe(channel, opt.queue_capacity,
                         [this](const uint8_t* data, size_t size, const std::string&) { onRaw(data, size); });
  }
  ~Inbox() { bus_.unsubscribe(sub_); }
  Inbox(const Inbox&) = delete;
  Inbox& operator=(const Inbox&) = delete;

  bool has() const { return received_; }
  const T& latest() const { return latest_; }
  /// Monotonic receipt time of the latest accepted message [us], on the bus's clock.
  int64_t receiptUs() const { return receipt_us_; }
  /// Number of accepted messages since the last call (and resets it).
  int64_t takeNewCount() {
    const int64_t n = new_count_;
    new_count_ = 0;
    return n;
  }
  const ChannelStats& stats() const { return stats_; }
  /// Whether a message on this channel wakes the node's wait (Bus::setWake; all do by default). Off, the channel's
  /// messages are taken whenever another one wakes it (a rate-matched input read at its trigger's arrival), and the
  /// receipt time is when they were taken, at most one wake-up after their arrival.
  void setWake(bool wake) { bus_.setWake(sub_, wake); }

 private:
  void onRaw(const uint8_t* data, size_t size) {
    T msg;
    std::string why;
    bool decode_error = false;
    if (!guardedDecode<T>(data, size, msg, why, decode_error)) {
      (decode_error ? stats_.rejected_decode : stats_.rejected_invalid)++;
      stats_.last_reject_reason = why;
      return;
    }
    if constexpr (hasSeq<T>(0) || hasStateSeq<T>(0)) {
      if (opt_.require_increasing_seq && received_ && orderKey(msg) <= orderKey(latest_) &&
          clock_.monotonicUs() - receipt_us_ < opt_.seq_reset_silence_us) {
        stats_.rejected_invalid++;
        stats_.last_reject_reason = "old sequence number " + std::to_string(orderKey(msg));
        return;
      }
    }
    latest_ = msg;
    received_ = true;
    receipt_us_ = clock_.monotonicUs();
    ++new_count_;
    ++stats_.accepted;
    if (cb_) cb_(latest_);
  }
  template <class U>
  static constexpr auto hasSeq(int) -> decltype(std::declval<U>().seq, bool()) {
    return true;
  }
  template <class U>
  static constexpr bool hasSeq(...) {
    return false;
  }
  // Messages computed from a state (wrench_estimate_t, ground_truth_t) carry no seq of their own: their order is the
  // seq of that state, so a replayed old estimate is refused like a replayed old state (accepted, it would replace
  // the current estimate and zero the admittance controller as if the observer were stale).
  template <class U>
  static constexpr auto hasStateSeq(int) -> decltype(std::declval<U>().state_seq, bool()) {
    return true;
  }
  template <class U>
  static constexpr bool hasStateSeq(...) {
    return false;
  }
  static int64_t orderKey(const T& m) {
    if constexpr (hasSeq<T>(0))
      return m.seq;
    else
      return m.state_seq;
  }

  ChannelStats& stats_;
  InboxOptions opt_;
  Callback cb_;
  const Clock& clock_;
  Bus& bus_;
  int sub_ = 0;
  T latest_{};
  bool received_ = false;
  int64_t receipt_us_ = 0;
  int64_t new_count_ = 0;
};

}  // namespace cocarry::bus

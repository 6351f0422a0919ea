#pragma once
// LCM bus set-up with loud failures, channel names, and clocks.
#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "cocarry/bus/clock.hpp"
#include "cocarry/util/error.hpp"

namespace cocarry::bus {

/// The LCM wire encoding of a message (what publish sends, what a log event holds).
template <class T>
std::vector<uint8_t> encode(const T& m) {
  std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

using cocarry::BusError;

/// The default URL keeps traffic on this host (ttl=0).
constexpr const char* kDefaultUrl = "udpm://239.255.76.67:7667?ttl=0";

/// Multi-port multicast (LCM's mpudpm provider): channel C goes to UDP port base + djb2(C) % nports, so the kernel
/// delivers a datagram only to the processes subscribed to its channel, where udpm wakes every process on the group
/// for every message. Regex subscribers (lcm-logger) learn the ports from the channel-map broadcasts every mpudpm
/// process sends when it first subscribes to or publishes on a channel (and every ~5 s): the datagram of a first
/// publication follows its broadcast at once, so a logger misses the first message of a channel no process has
/// subscribed to yet (in a run: FT_SENSOR, DEMO_HANDLE_FT). LCM's Java library, and with it lcm-spy, has no mpudpm: its
/// traffic is invisible to lcm-spy. nports is LCM's default 500: no two of the unprefixed channel names share a port
/// (test bus.MultiPortUrl). The base port 7668 (the channel-map port) keeps it apart from udpm's 7667 in one namespace:
/// an mpudpm process would otherwise receive every udpm datagram on its channel-map socket.
constexpr const char* kMultiPortUrl = "mpudpm://239.255.76.67:7668?ttl=0";

struct BusOptions {
  std::string url;             // empty: $LCM_DEFAULT_URL, else kDefaultUrl
  bool allow_network = false;  // a ttl > 0 URL needs this explicit opt-in
  std::string channel_prefix;  // e.g. "WMM1_": lets two robots share a network without crosstalk
  // udpm/mpudpm subscriptions through liblcm's receive thread instead of the sockets read directly
  // (bus/direct_receiver.hpp); also set by $COCARRY_LCM_RECEIVE=liblcm.
  bool lcm_receive = false;
  // The direct path: bytes all fragmented messages being reassembled may hold (bus/lcm_wire.hpp, DefragOptions).
  int64_t max_partial_bytes = int64_t{1} << 27;
};

class DirectReceiver;

/// Channel names (UPPER_CASE, one type per channel), with the robot prefix applied.
struct Channels {
  explicit Channels(const std::string& prefix = "");
  std::string state, command, wrench_estimate, ft_sensor, demo_handle_ft, ground_truth, gmm_model, task_status, fault,
      health, controller_mode, sim_control;
  std::string goal;         // GOAL (goal_t): the placing point seen by perception
  std::string tpgmm_model;  // TPGMM_MODEL (tpgmm_model_t): the task-parameterised carry model
};

/// Owns the lcm::LCM instance; throws BusError with a remedy when LCM cannot start (e.g. no multicast route).
/// Carries the clock of everything on it (receipt times, health): the system clock, or a ManualClock in tests
/// (with `memq://`, an in-process bus, the whole node runs deterministically).
class Bus {
 public:
  explicit Bus(const BusOptions& opt, Clock& clock = systemClock());
  ~Bus();
  /// The LCM instance, for what the bus does not wrap (raw publications, regex subscriptions). A caller may
  /// subscribe on it: from the first call on, the bus also waits on and handles liblcm's own queue.
  lcm::LCM& lcm() {
    lcm_used_ = true;
    return *lcm_;
  }
  /// Raw bytes of every message on `channel` (one literal name; a regex goes through liblcm), at most
  /// queue_capacity queued (the oldest dropped beyond: 1 = the latest only), handed on in handleOnce(). On
  /// udpm/mpudpm the sockets are read directly (bus/direct_receiver.hpp) unless BusOptions::lcm_receive; otherwise,
  /// and for a regex, through liblcm. Returns an id for unsubscribe(). Throws BusError if the socket cannot be set up.
  using RawHandler = std::function<void(const uint8_t* data, size_t size, const std::string& channel)>;
  int subscribe(const std::string& channel, int queue_capacity, RawHandler handler);
  void unsubscribe(int id);
  /// Whether messages of subscription `id` wake waitReadable() (all do, from subscribe()). On the direct path a
  /// subscription that does not wake is read whenever another one wakes the bus (DirectReceiver::setWake); through
  /// liblcm (regex, tcpq://, memq://, --lcm-receive) every subscription wakes it and this does nothing.
  void setWake(int id, bool wake);
  /// True if this bus reads the multicast sockets itself (udpm/mpudpm, not BusOptions::lcm_receive).
  bool directReceive() const { return direct_ != nullptr; }
  /// The direct receiver (nullptr if not directReceive()): its counts, for tests and health.
  const DirectReceiver* directReceiver() const { return direct_.get(); }
  Clock& clock() const { return clock_; }
  const Channels& channels() const { return channels_; }
  const std::string& url() const { return url_; }
  /// Handles at most one message, waiting up to timeout_ms. Returns true if one was handled.
  bool handleOnce(int timeout_ms);
  /// Waits until a message is ready to be handled or timeout_us has passed (microsecond precision, unlike LCM's
  /// millisecond timeout). Returns true if one is ready.
  bool waitReadable(int64_t timeout_us);
  /// After waitReadable() returned true: handles every message ready now, without waiting; returns how many. On the
  /// direct path this reads only the sockets the wait found ready (no further system call: a message arriving
  /// meanwhile is found by the next wait).
  int handleReady();
  template <class T>
  void publish(const std::string& channel, const T& msg) {
    if (lcm_->publish(channel, &msg) != 0) ++publish_failures_;
  }
  long publishFailures() const { return publish_failures_; }

 private:
  struct LcmSub;  // a subscription through liblcm
  bool pollBoth(int64_t timeout_us, bool* direct_ready, bool* lcm_ready);
  std::unique_ptr<lcm::LCM> lcm_;
  std::unique_ptr<DirectReceiver> direct_;
  std::map<int, std::unique_ptr<LcmSub>> lcm_subs_;
  bool lcm_used_ = false;  // liblcm has (or may have) subscriptions: its queue is waited on and handled too
  int next_id_ = -1;       // liblcm subscriptions' ids (negative; the direct receiver's are positive)
  Clock& clock_;
  Channels channels_;
  std::string url_;
  long publish_failures_ = 0;
};

/// The system clock's wall time in microseconds (CLOCK_REALTIME, as LCM's log timestamps), for tools; a node takes
/// its time from the run loop instead.
int64_t wallTimeUs();
/// The system clock's monotonic time in microseconds, for tools' timeouts.
int64_t monotonicUs();

/// Resolves the URL from options and environment and enforces the ttl rule. Exposed for tests.
std::string resolveUrl(const BusOptions& opt, std::string* warning);

/// Adds ?recv_buf_size=BYTES (or &...) to a udpm:// or mpudpm:// URL that has none; other URLs are returned unchanged.
/// For a subscriber that needs every message of a 1 kHz stream: the kernel's default socket buffer (208 KB) overflows
/// in bursts and drops datagrams silently. The kernel caps the request at net.core.rmem_max.
std::string withRecvBuffer(const std::string& url, int64_t bytes);

}  // namespace cocarry::bus

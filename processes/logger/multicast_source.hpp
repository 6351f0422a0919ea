#pragma once
// LCM's udpm:// and mpudpm:// traffic read straight from the multicast sockets, in batches (recvmmsg), without
// liblcm's receive thread: the recorder sleeps a bounded interval, then takes everything queued in the kernel at
// once. Per message that saves the two wake-ups (LCM's receive thread, then its main thread through a pipe) and
// the per-message system calls. Pure POSIX sockets and LCM's wire format (no liblcm):
//   short message  "LC02" seqno(u32) channel NUL payload
//   fragment       "LC03" seqno(u32) msg_size(u32) fragment_offset(u32) fragment_no(u16) fragments_in_msg(u16),
//                  then, in fragment 0 only, channel NUL, then payload bytes  (all big-endian)
// udpm sends every channel to one port; mpudpm sends channel C to port base + djb2(C) % nports (or the port a
// channel-map broadcast gave it, always in that range), so a receiver bound to every port of the range sees every
// channel from its first message on, without taking part in mpudpm's channel-map protocol. Channels starting
// with "#!" are mpudpm's internal ones (channel map, self test) and are not messages: they are skipped.
// Receive time is the kernel's arrival stamp (SO_TIMESTAMPNS, CLOCK_REALTIME; LCM stamps the same clock with
// SO_TIMESTAMP, in microseconds as the log holds it): exact however long a datagram waited in the socket. Messages are
// handed on in receive-time order (several sockets merged; on one socket, datagrams stamped on two CPUs can be queued a
// few microseconds out of stamp order).
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

namespace cocarry::logger {

/// Where LCM's udpm/mpudpm traffic of a URL arrives.
struct MulticastEndpoint {
  std::string group;           // IPv4 multicast address
  uint16_t port = 0;           // udpm: the port; mpudpm: the first port of the range
  int nports = 1;              // udpm: 1; mpudpm: ?nports= (LCM's default 500)
  int64_t recv_buf_bytes = 0;  // ?recv_buf_size= (0: the kernel's default)
};

/// The endpoint of a udpm:// or mpudpm:// URL (LCM's defaults for what it omits); nullopt for other providers.
/// Throws cocarry::InputError for a malformed multicast URL.
std::optional<MulticastEndpoint> multicastEndpoint(const std::string& url);

struct MulticastSourceOptions {
  int batch_datagrams = 64;         // datagrams per recvmmsg call
  int64_t reorder_us = 20000;       // a message is handed on once the wall clock is this far past its receive
                                    // stamp, so a datagram stamped earlier (on another socket, or on another
                                    // CPU, still in the kernel's softirq path) is put before it [us]
  int max_partial_messages = 1000;  // fragmented messages being reassembled at once; the oldest is dropped beyond
  int64_t max_message_bytes = int64_t{1} << 28;  // LCM's own limit (LCM_MAX_MESSAGE_SIZE)
};

/// One complete LCM message as received.
struct WireMessage {
  const std::string* channel;
  const uint8_t* data;
  size_t size;
  int64_t recv_utime;  // kernel arrival stamp (the last fragment's for a fragmented message) [us, CLOCK_REALTIME]
};

/// Reassembles LCM datagrams into messages (the wire format alone; testable without sockets).
class LcmDefragmenter {
 public:
  struct Counts {
    int64_t datagrams = 0, messages = 0, bad = 0, incomplete_dropped = 0, internal = 0;
  };
  explicit LcmDefragmenter(const MulticastSourceOptions& opt = {}) : opt_(opt) {}
  /// One datagram from `sender` (address, port, and the destination port: a fragment key) received at `stamp`
  /// (any unit); calls `done` with a message when one is complete, stamped with its last datagram's stamp.
  using Done = std::function<void(std::string&& channel, std::vector<uint8_t>&& data, int64_t stamp)>;
  void feed(const uint8_t* p, size_t n, uint64_t sender, int64_t stamp, const Done& done);
  const Counts& counts() const { return counts_; }
  size_t partialMessages() const { return partial_.size(); }

 private:
  struct Partial {
    std::string channel;
    std::vector<uint8_t> data;
    uint32_t fragments_left = 0;
    uint32_t fragments = 0;
    int64_t first_stamp = 0;
    std::vector<bool> seen;
  };
  MulticastSourceOptions opt_;
  std::map<std::pair<uint64_t, uint32_t>, Partial> partial_;  // (sender, seqno)
  Counts counts_;
};

class MulticastSource {
 public:
  /// Opens one non-blocking socket per port (SO_REUSEADDR, the group joined, SO_TIMESTAMP, the receive buffer
  /// asked for). Throws cocarry::BusError if a socket cannot be set up.
  MulticastSource(const MulticastEndpoint& ep, const MulticastSourceOptions& opt = {});
  ~MulticastSource();
  MulticastSource(const MulticastSource&) = delete;
  MulticastSource& operator=(const MulticastSource&) = delete;

  /// Blocks until a datagram is queued on any socket or timeout_us passed; true if one is queued.
  bool waitReadable(int64_t timeout_us) const;
  using Sink = std::function<void(const WireMessage&)>;
  /// Reads every datagram queued now and hands complete messages to `sink` in receive-time order: those stamped
  /// at least reorder_us before now_wall_us (the rest wait for the next call), all of them if `all` or if a stamp
  /// is ahead of now_wall_us by more than reorder_us (the wall clock was stepped back). Returns the number of
  /// messages handed on.
  size_t drain(int64_t now_wall_us, bool all, const Sink& sink);
  /// The socket receive buffer the kernel granted (SO_RCVBUF as read back, per socket) [bytes].
  int64_t kernelRecvBufBytes() const { return kernel_rbuf_; }
  size_t sockets() const { return fds_.size(); }
  const LcmDefragmenter::Counts& counts() const { return defrag_.counts(); }
  /// Messages held for ordering.
  size_t held() const { return held_.size(); }
  /// How long until the earliest held message may be handed on, from now_wall_us [us]; -1 if none is held. A
  /// reader waiting for datagrams waits at most this long, so the last messages before a quiet spell are not
  /// kept until the next datagram.
  int64_t heldReleaseInUs(int64_t now_wall_us) const;
  /// How full the fullest socket's receive buffer was when the last drain() began reading it, and the most over
  /// the whole run (kernel bytes queued / SO_RCVBUF; at 1 the kernel drops) [0..1].
  double lastFill() const { return last_fill_; }
  double peakFill() const { return peak_fill_; }

 private:
  struct Held {
    int64_t stamp_ns;
    uint64_t order;  // arrival order of the drain, so equal stamps keep it
    std::string channel;
    std::vector<uint8_t> data;
  };
  void readSocket(int fd, uint16_t port);
  MulticastEndpoint ep_;
  MulticastSourceOptions opt_;
  std::vector<int> fds_;
  std::vector<uint16_t> ports_;
  int epfd_ = -1;
  int64_t kernel_rbuf_ = 0;
  LcmDefragmenter defrag_;
  std::vector<Held> held_;
  uint64_t order_ = 0;
  double last_fill_ = 0, peak_fill_ = 0;
  // recvmmsg buffers: batch_datagrams of 64 KiB (the largest UDP datagram) with their control and address parts.
  // Not zero-filled: pages are touched only as datagrams fill them (a fast start-up).
  std::unique_ptr<uint8_t[]> bufs_;
  std::vector<uint8_t> ctrl_;
  std::vector<uint8_t> addrs_;
};

}  // namespace cocarry::logger

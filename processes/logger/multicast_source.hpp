#pragma once
// LCM's udpm:// and mpudpm:// traffic read straight from the multicast sockets, in batches (recvmmsg), without
// liblcm's receive thread: the recorder sleeps a bounded interval, then takes everything queued in the kernel at
// once. Per message that saves the two wake-ups (LCM's receive thread, then its main thread through a pipe) and
// the per-message system calls. Pure POSIX sockets and LCM's wire format (bus/lcm_wire.hpp, no liblcm). A receiver
// bound to every port of an mpudpm range sees every channel from its first message on, without taking part in
// mpudpm's channel-map protocol; mpudpm's internal channels ("#!...") are skipped.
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

#include "cocarry/bus/lcm_wire.hpp"

namespace cocarry::logger {

using bus::LcmDefragmenter;
using bus::MulticastEndpoint;
using bus::multicastEndpoint;

struct MulticastSourceOptions : bus::DefragOptions {
  int batch_datagrams = 64;    // datagrams per recvmmsg call
  int64_t reorder_us = 20000;  // a message is handed on once the wall clock is this far past its receive
                               // stamp, so a datagram stamped earlier (on another socket, or on another
                               // CPU, still in the kernel's softirq path) is put before it [us]
};

/// One complete LCM message as received.
struct WireMessage {
  const std::string* channel;
  const uint8_t* data;
  size_t size;
  int64_t recv_utime;  // kernel arrival stamp (the last fragment's for a fragmented message) [us, CLOCK_REALTIME]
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
  bus::DatagramBatch batch_;  // recvmmsg: batch_datagrams of up to 64 KiB per call
};

}  // namespace cocarry::logger

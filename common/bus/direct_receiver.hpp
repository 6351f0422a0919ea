#pragma once
// The bus's direct receive path on udpm:// and mpudpm://: the subscribed channels' datagrams read from the multicast
// sockets by the thread that handles them, instead of through liblcm's receive thread (which reads each datagram,
// queues it and wakes the handling thread through a pipe: two wake-ups and a hand-off per message). A process then
// wakes once per datagram. On mpudpm only the subscribed channels' ports are bound, so the kernel still delivers
// each process only its channels' datagrams (a port several channels share is filtered here by name); on udpm every
// datagram of the group arrives, as with liblcm. Per subscription, messages queue up to its capacity and the oldest
// is dropped beyond it (liblcm's setQueueCapacity); they are handed on one per handleOne() call, in the order the
// kernel stamped their arrival (SO_TIMESTAMPNS), across sockets too, as liblcm's receive thread queues them: after a
// stall, a state is not handed on before an estimate that arrived before it.
// Publishing stays with liblcm (the wire format is the same, so lcm-spy, lcm-logger and liblcm subscribers see every
// message): nothing changes on the wire.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "cocarry/bus/lcm_wire.hpp"

namespace cocarry::bus {

class DirectReceiver {
 public:
  using Handler = std::function<void(const uint8_t* data, size_t size, const std::string& channel)>;
  struct Counts {
    int64_t datagrams = 0;      // read from the sockets
    int64_t delivered = 0;      // messages handed to a subscriber
    int64_t other_channel = 0;  // messages of a channel nobody here subscribed (a shared port, or udpm)
    int64_t queue_dropped = 0;  // messages dropped for a full subscription queue (the oldest first)
    int64_t bad = 0;            // datagrams that are not LCM's wire format
  };

  /// Opens nothing yet: sockets are opened as channels are subscribed. Throws cocarry::BusError if epoll fails.
  explicit DirectReceiver(const MulticastEndpoint& ep, const DefragOptions& defrag = {});
  ~DirectReceiver();
  DirectReceiver(const DirectReceiver&) = delete;
  DirectReceiver& operator=(const DirectReceiver&) = delete;

  /// Subscribes a literal channel name (not a regex: the caller keeps those with liblcm); binds its port if no
  /// subscription has yet. queue_capacity >= 1. Returns an id for unsubscribe(). Throws cocarry::BusError if the
  /// socket cannot be set up (e.g. no multicast route).
  int subscribe(const std::string& channel, int queue_capacity, Handler handler);
  /// Removes a subscription and its queued messages; closes its port's socket when no subscription uses it.
  void unsubscribe(int id);
  /// Whether this subscription's datagrams wake wait() (every subscription does, from subscribe()). A socket none of
  /// whose subscriptions wakes is left out of the wait and read, without waiting, whenever the receiver reads
  /// (handleReady(), handleOne()): a loop that needs a channel's latest message only when another one arrives (the
  /// controller's wrench estimate, at each state) does not wake for it. Its messages keep their kernel arrival
  /// stamps, so they are handed on in arrival order with the rest. On a shared socket (udpm: one port for every
  /// channel) a waking subscription keeps the socket in the wait. Throws cocarry::BusError if epoll refuses.
  void setWake(int id, bool wake);

  /// The epoll descriptor that is readable when a datagram is queued on any socket (for poll()).
  int fd() const { return epfd_; }
  /// True if a message is queued for a subscriber (read from the sockets, not yet handed on).
  bool hasPending() const { return !pending_.empty(); }
  /// Waits until a datagram is queued on a socket or timeout_us passed (microseconds: epoll_pwait2); remembers
  /// which sockets are ready, so the next read takes them without asking the kernel again. True if one is ready
  /// (or a message is already pending).
  bool wait(int64_t timeout_us);
  /// Reads what the sockets hold now into the subscriptions' queues (the sockets the last wait() found ready, else
  /// every ready one), then hands on the oldest queued message. Returns true if one was handed on.
  bool handleOne();
  /// After a wait() that returned true: reads the ready sockets and hands on every queued message; returns how
  /// many. No system call beyond one read per ready socket (a loop's tick: wait, read, handle, and back to wait).
  int handleReady();
  const Counts& counts() const { return counts_; }
  /// Sockets bound now (one per port in use).
  size_t sockets() const { return sockets_.size(); }
  /// The receive buffer the kernel granted the last socket opened (SO_RCVBUF as read back) [bytes].
  int64_t kernelRecvBufBytes() const { return kernel_rbuf_; }

 private:
  struct Sub {
    std::string channel;
    uint16_t port;
    int capacity;
    Handler handler;
    int queued = 0;
    bool wake = true;
  };
  struct Socket {
    int fd;
    int users;
    int waking = 0;         // subscriptions on it that wake the wait
    bool in_epoll = false;  // registered with the wait (waking > 0)
  };
  struct Pending {
    int sub;
    int64_t stamp_ns;                                  // the kernel's arrival stamp (SO_TIMESTAMPNS)
    std::shared_ptr<const std::vector<uint8_t>> data;  // one copy for every subscriber of the channel
  };
  void readAll();
  void readReady();
  void readPassive();  // the sockets left out of the wait
  void updateEpoll(uint16_t port, Socket& s);
  void readSocket(int fd, uint16_t port);
  bool dispatchOne();
  void enqueue(const std::string& channel, std::vector<uint8_t>&& data, int64_t stamp_ns);

  MulticastEndpoint ep_;
  int epfd_ = -1;
  int next_id_ = 1;
  std::map<int, Sub> subs_;
  std::map<uint16_t, Socket> sockets_;
  std::deque<Pending> pending_;
  LcmDefragmenter defrag_;
  DatagramBatch batch_;          // recvmmsg: a few datagrams per call
  std::vector<uint16_t> ready_;  // ports the last wait() found readable, not yet read
  bool pwait2_ = true;           // epoll_pwait2 available (Linux >= 5.11), else ppoll + epoll_wait
  int64_t kernel_rbuf_ = 0;
  Counts counts_;
};

}  // namespace cocarry::bus

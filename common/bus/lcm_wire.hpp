#pragma once
// LCM's udpm:// and mpudpm:// wire format and sockets, without liblcm: what a process needs to read the multicast
// traffic itself (the bus's direct receive path, bus/direct_receiver.hpp, and the recorder's batched reader,
// processes/logger/multicast_source.hpp). Pure POSIX sockets:
//   short message  "LC02" seqno(u32) channel NUL payload
//   fragment       "LC03" seqno(u32) msg_size(u32) fragment_offset(u32) fragment_no(u16) fragments_in_msg(u16),
//                  then, in fragment 0 only, channel NUL, then payload bytes  (all big-endian)
// udpm sends every channel to one port; mpudpm sends channel C to port base + djb2(C) % nports (every mpudpm process
// computes the same port; its channel-map broadcasts only tell regex subscribers which channels exist). Channels
// starting with "#!" are mpudpm's internal ones (channel map, self test) and are not messages.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace cocarry::bus {

/// Where LCM's udpm/mpudpm traffic of a URL arrives.
struct MulticastEndpoint {
  std::string group;           // IPv4 multicast address
  uint16_t port = 0;           // udpm: the port; mpudpm: the first port of the range
  int nports = 1;              // udpm: 1; mpudpm: ?nports= (LCM's default 500)
  bool multi_port = false;     // mpudpm
  int64_t recv_buf_bytes = 0;  // ?recv_buf_size= (0: the kernel's default)
};

/// The endpoint of a udpm:// or mpudpm:// URL (LCM's defaults for what it omits); nullopt for other providers.
/// Throws cocarry::InputError for a malformed multicast URL.
std::optional<MulticastEndpoint> multicastEndpoint(const std::string& url);

/// The UDP port a channel's datagrams go to: udpm's one port, or mpudpm's base + djb2(channel) % nports (LCM's
/// map_channel_to_port).
uint16_t channelPort(const MulticastEndpoint& ep, const std::string& channel);

/// True if LCM would treat the subscription string as a regular expression (anything but letters, digits and
/// _ - / : is taken as one here: such a subscription stays with liblcm, which matches regexes).
bool isRegexChannel(const std::string& channel);

/// A non-blocking UDP socket bound to `port` on every address (SO_REUSEADDR, as LCM on Linux: the group's datagrams
/// reach every such socket), the group joined, the receive buffer asked for (SO_RCVBUFFORCE where permitted, else
/// SO_RCVBUF, which the kernel caps at net.core.rmem_max), SO_TIMESTAMPNS if `timestamps`. Throws cocarry::BusError
/// with the reason (and the remedy for a missing multicast route). `granted_rcvbuf` gets SO_RCVBUF as read back.
int openMulticastSocket(const MulticastEndpoint& ep, uint16_t port, bool timestamps, int64_t* granted_rcvbuf);

/// recvmmsg buffers for up to `batch` datagrams of up to 64 KiB, each with its sender and the kernel's arrival stamp
/// (the socket opened with timestamps). Pages are touched only as datagrams fill them.
class DatagramBatch {
 public:
  explicit DatagramBatch(size_t batch);
  ~DatagramBatch();
  DatagramBatch(const DatagramBatch&) = delete;
  DatagramBatch& operator=(const DatagramBatch&) = delete;
  /// Reads what `fd` holds now (MSG_DONTWAIT), at most capacity() datagrams; returns how many (0: empty, or an error
  /// the next wait reports again).
  int receive(int fd);
  size_t capacity() const { return batch_; }
  const uint8_t* data(int k) const;
  size_t size(int k) const;
  /// The fragment key of datagram k: sender address and port, and the port it arrived on.
  uint64_t sender(int k, uint16_t port) const;
  /// The kernel's arrival stamp (SO_TIMESTAMPNS), else the time it was read [ns, CLOCK_REALTIME].
  int64_t stampNs(int k) const { return stamps_[static_cast<size_t>(k)]; }

 private:
  struct Impl;
  size_t batch_;
  Impl* impl_;
  std::vector<int64_t> stamps_;
};

struct DefragOptions {
  int max_partial_messages = 1000;               // fragmented messages being reassembled at once; the oldest is
                                                 // dropped beyond
  int64_t max_message_bytes = int64_t{1} << 28;  // LCM's own limit (LCM_MAX_MESSAGE_SIZE)
  // The bytes all messages being reassembled may hold at once: the oldest are dropped to make room for a new one,
  // and a message declaring more is refused (counted bad). A junk fragment header cannot make a process allocate
  // more than this (liblcm bounds its fragment buffers the same way).
  int64_t max_partial_bytes = int64_t{1} << 27;
};

/// Reassembles LCM datagrams into messages (the wire format alone; testable without sockets).
class LcmDefragmenter {
 public:
  struct Counts {
    int64_t datagrams = 0, messages = 0, bad = 0, incomplete_dropped = 0, internal = 0;
  };
  explicit LcmDefragmenter(const DefragOptions& opt = {}) : opt_(opt) {}
  /// One datagram from `sender` (address, port, and the destination port: a fragment key) received at `stamp`
  /// (any unit); calls `done` with a message when one is complete, stamped with its last datagram's stamp.
  using Done = std::function<void(std::string&& channel, std::vector<uint8_t>&& data, int64_t stamp)>;
  void feed(const uint8_t* p, size_t n, uint64_t sender, int64_t stamp, const Done& done);
  const Counts& counts() const { return counts_; }
  size_t partialMessages() const { return partial_.size(); }
  /// Bytes held by the messages being reassembled.
  int64_t partialBytes() const { return partial_bytes_; }

 private:
  struct Partial {
    std::string channel;
    std::vector<uint8_t> data;
    uint32_t fragments_left = 0;
    uint32_t fragments = 0;
    int64_t first_stamp = 0;
    std::vector<bool> seen;
  };
  using Key = std::pair<uint64_t, uint32_t>;  // (sender, seqno)
  void erase(std::map<Key, Partial>::iterator it);
  void dropOldest();
  DefragOptions opt_;
  std::map<Key, Partial> partial_;
  int64_t partial_bytes_ = 0;
  Counts counts_;
};

}  // namespace cocarry::bus

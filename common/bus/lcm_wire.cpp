#include "cocarry/bus/lcm_wire.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <ctime>
#include <memory>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>

#include "cocarry/util/error.hpp"

namespace cocarry::bus {

namespace {
constexpr uint32_t kMagicShort = 0x4c433032;  // "LC02"
constexpr uint32_t kMagicLong = 0x4c433033;   // "LC03"
constexpr size_t kShortHeader = 8;
constexpr size_t kLongHeader = 20;
constexpr size_t kMaxChannel = 63;  // LCM_MAX_CHANNEL_NAME_LENGTH

uint32_t be32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | p[3];
}
uint16_t be16(const uint8_t* p) {
  return static_cast<uint16_t>((p[0] << 8) | p[1]);
}
// The channel NUL-terminated at p (at most n bytes); empty optional if there is no NUL or it is too long.
std::optional<std::string> channelAt(const uint8_t* p, size_t n) {
  const void* nul = std::memchr(p, 0, std::min(n, kMaxChannel + 1));
  if (!nul) return std::nullopt;
  return std::string(reinterpret_cast<const char*>(p), static_cast<const uint8_t*>(nul) - p);
}
bool internal(const std::string& channel) {
  return channel.rfind("#!", 0) == 0;
}
std::string urlArg(const std::string& args, const std::string& key) {
  // LCM splits provider arguments on '&' and ','; the last occurrence wins.
  std::string v;
  size_t i = 0;
  while (i <= args.size()) {
    const size_t j = std::min(args.find_first_of("&,", i), args.size());
    const std::string kv = args.substr(i, j - i);
    if (kv.rfind(key + "=", 0) == 0) v = kv.substr(key.size() + 1);
    i = j + 1;
  }
  return v;
}
int64_t toInt(const std::string& url, const std::string& what, const std::string& v) {
  char* end = nullptr;
  const long long x = std::strtoll(v.c_str(), &end, 0);
  if (v.empty() || *end != 0) throw InputError("LCM URL '" + url + "': " + what + " '" + v + "' is not a number");
  return x;
}
}  // namespace

std::optional<MulticastEndpoint> multicastEndpoint(const std::string& url) {
  const bool mp = url.rfind("mpudpm://", 0) == 0;
  if (!mp && url.rfind("udpm://", 0) != 0) return std::nullopt;
  const std::string rest = url.substr(mp ? 9 : 7);
  const size_t q = rest.find('?');
  const std::string net = rest.substr(0, q);
  const std::string args = q == std::string::npos ? "" : rest.substr(q + 1);
  MulticastEndpoint ep;
  // LCM's defaults: 239.255.76.67:7667, mpudpm with 500 ports.
  const size_t colon = net.find(':');
  ep.group = net.empty() ? "239.255.76.67" : net.substr(0, colon);
  const int64_t port = colon == std::string::npos ? 7667 : toInt(url, "port", net.substr(colon + 1));
  in_addr a{};
  if (inet_aton(ep.group.c_str(), &a) == 0 || !IN_MULTICAST(ntohl(a.s_addr)))
    throw InputError("LCM URL '" + url + "': '" + ep.group + "' is not an IPv4 multicast address");
  const std::string np = urlArg(args, "nports");
  ep.nports = mp ? static_cast<int>(np.empty() ? 500 : toInt(url, "nports", np)) : 1;
  if (ep.nports < 1) ep.nports = 1;  // LCM's rule
  if (port < 1 || port + ep.nports - 1 > 65535) throw InputError("LCM URL '" + url + "': port range out of 1..65535");
  ep.port = static_cast<uint16_t>(port);
  ep.multi_port = mp;
  const std::string rb = urlArg(args, "recv_buf_size");
  ep.recv_buf_bytes = rb.empty() ? 0 : toInt(url, "recv_buf_size", rb);
  return ep;
}

uint16_t channelPort(const MulticastEndpoint& ep, const std::string& channel) {
  if (!ep.multi_port) return ep.port;
  uint32_t hash = 5381;  // djb2, over the channel's chars as LCM's C code reads them (char)
  for (const char c : channel) hash += (hash << 5) + static_cast<uint32_t>(static_cast<int>(c));
  return static_cast<uint16_t>(ep.port + hash % static_cast<uint32_t>(ep.nports));
}

bool isRegexChannel(const std::string& channel) {
  if (channel.empty()) return true;
  return std::any_of(channel.begin(), channel.end(), [](char c) {
    return !(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '/' || c == ':');
  });
}

int openMulticastSocket(const MulticastEndpoint& ep, uint16_t port, bool timestamps, int64_t* granted_rcvbuf) {
  in_addr group{};
  if (inet_aton(ep.group.c_str(), &group) == 0) throw BusError("'" + ep.group + "' is not an IPv4 address");
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) throw BusError(std::string("socket: ") + std::strerror(errno));
  const int one = 1;
  auto fail = [&](const char* what) {
    const int e = errno;
    close(fd);
    throw BusError(std::string(what) + " on " + ep.group + ":" + std::to_string(port) + ": " + std::strerror(e) +
                   (e == ENODEV ? " (no multicast route: run inside tools/netns/cocarry-netns)" : ""));
  };
  if (setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0) fail("SO_REUSEADDR");
  if (ep.recv_buf_bytes > 0) {
    const int rb = static_cast<int>(std::min<int64_t>(ep.recv_buf_bytes, INT32_MAX / 2));
    // SO_RCVBUFFORCE (CAP_NET_ADMIN: root, or a test's namespace) is not capped at net.core.rmem_max.
    if (setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &rb, sizeof rb) != 0 &&
        setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rb, sizeof rb) != 0)
      fail("SO_RCVBUF");
  }
  if (timestamps && setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) != 0) fail("SO_TIMESTAMPNS");
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_ANY);
  addr.sin_port = htons(port);
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) fail("bind");
  ip_mreq mreq{};
  mreq.imr_multiaddr = group;
  mreq.imr_interface.s_addr = htonl(INADDR_ANY);
  if (setsockopt(fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) != 0) fail("IP_ADD_MEMBERSHIP");
  if (granted_rcvbuf) {
    int granted = 0;
    socklen_t len = sizeof granted;
    getsockopt(fd, SOL_SOCKET, SO_RCVBUF, &granted, &len);
    *granted_rcvbuf = granted;
  }
  return fd;
}

namespace {
constexpr size_t kMaxDatagram = 65536;
}  // namespace

struct DatagramBatch::Impl {
  explicit Impl(size_t n)
      : bufs(new uint8_t[n * kMaxDatagram]), msgs(n), iov(n), addrs(n), ctrl(n * CMSG_SPACE(sizeof(timespec))) {}
  std::unique_ptr<uint8_t[]> bufs;
  std::vector<mmsghdr> msgs;
  std::vector<iovec> iov;
  std::vector<sockaddr_in> addrs;
  std::vector<uint8_t> ctrl;
};

DatagramBatch::DatagramBatch(size_t batch) : batch_(std::max<size_t>(batch, 1)), impl_(new Impl(batch_)) {
  stamps_.resize(batch_);
}

DatagramBatch::~DatagramBatch() {
  delete impl_;
}

int DatagramBatch::receive(int fd) {
  const size_t cs = CMSG_SPACE(sizeof(timespec));
  for (size_t k = 0; k < batch_; ++k) {
    impl_->iov[k] = {impl_->bufs.get() + k * kMaxDatagram, kMaxDatagram};
    msghdr& h = impl_->msgs[k].msg_hdr;
    h = {};
    h.msg_iov = &impl_->iov[k];
    h.msg_iovlen = 1;
    h.msg_name = &impl_->addrs[k];
    h.msg_namelen = sizeof(sockaddr_in);
    h.msg_control = impl_->ctrl.data() + k * cs;
    h.msg_controllen = cs;
  }
  const int got = recvmmsg(fd, impl_->msgs.data(), static_cast<unsigned>(batch_), MSG_DONTWAIT, nullptr);
  if (got <= 0) return 0;
  int64_t now = -1;
  for (int k = 0; k < got; ++k) {
    msghdr& h = impl_->msgs[static_cast<size_t>(k)].msg_hdr;
    int64_t t = -1;
    for (cmsghdr* c = CMSG_FIRSTHDR(&h); c; c = CMSG_NXTHDR(&h, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
        t = int64_t{ts.tv_sec} * 1000000000 + ts.tv_nsec;
      }
    }
    if (t < 0) {  // no kernel stamp: the time it was read
      if (now < 0) {
        timespec ts{};
        clock_gettime(CLOCK_REALTIME, &ts);
        now = int64_t{ts.tv_sec} * 1000000000 + ts.tv_nsec;
      }
      t = now;
    }
    stamps_[static_cast<size_t>(k)] = t;
  }
  return got;
}

const uint8_t* DatagramBatch::data(int k) const {
  return static_cast<const uint8_t*>(impl_->iov[static_cast<size_t>(k)].iov_base);
}

size_t DatagramBatch::size(int k) const {
  return impl_->msgs[static_cast<size_t>(k)].msg_len;
}

uint64_t DatagramBatch::sender(int k, uint16_t port) const {
  const sockaddr_in& from = impl_->addrs[static_cast<size_t>(k)];
  return (uint64_t{ntohl(from.sin_addr.s_addr)} << 32) | (uint64_t{ntohs(from.sin_port)} << 16) | port;
}

void LcmDefragmenter::erase(std::map<Key, Partial>::iterator it) {
  partial_bytes_ -= static_cast<int64_t>(it->second.data.size());
  partial_.erase(it);
}

void LcmDefragmenter::dropOldest() {
  auto oldest = std::min_element(partial_.begin(), partial_.end(), [](const auto& a, const auto& b) {
    return a.second.first_stamp < b.second.first_stamp;
  });
  erase(oldest);
  ++counts_.incomplete_dropped;
}

void LcmDefragmenter::feed(const uint8_t* p, size_t n, uint64_t sender, int64_t stamp, const Done& done) {
  ++counts_.datagrams;
  if (n < kShortHeader) {
    ++counts_.bad;
    return;
  }
  const uint32_t magic = be32(p);
  const uint32_t seqno = be32(p + 4);
  if (magic == kMagicShort) {
    auto ch = channelAt(p + kShortHeader, n - kShortHeader);
    if (!ch) {
      ++counts_.bad;
      return;
    }
    if (internal(*ch)) {
      ++counts_.internal;
      return;
    }
    const uint8_t* d = p + kShortHeader + ch->size() + 1;
    ++counts_.messages;
    done(std::move(*ch), std::vector<uint8_t>(d, p + n), stamp);
    return;
  }
  if (magic != kMagicLong || n < kLongHeader) {
    ++counts_.bad;
    return;
  }
  const uint32_t size = be32(p + 8);
  const uint32_t offset = be32(p + 12);
  const uint16_t frag_no = be16(p + 16);
  const uint16_t frags = be16(p + 18);
  const uint8_t* d = p + kLongHeader;
  size_t dn = n - kLongHeader;
  std::optional<std::string> ch;
  if (frag_no == 0) {
    ch = channelAt(d, dn);
    if (!ch) {
      ++counts_.bad;
      return;
    }
    d += ch->size() + 1;
    dn -= ch->size() + 1;
  }
  if (size > opt_.max_message_bytes || int64_t{size} > opt_.max_partial_bytes || frags == 0 || frag_no >= frags) {
    ++counts_.bad;
    return;
  }
  const auto key = std::make_pair(sender, seqno);
  auto it = partial_.find(key);
  if (it != partial_.end() && (it->second.data.size() != size || it->second.fragments != frags)) {
    // A new message reusing a sequence number (wrapped, or a restarted sender): the old one is incomplete.
    erase(it);
    ++counts_.incomplete_dropped;
    it = partial_.end();
  }
  if (it == partial_.end()) {
    while (!partial_.empty() && (static_cast<int>(partial_.size()) >= opt_.max_partial_messages ||
                                 partial_bytes_ + int64_t{size} > opt_.max_partial_bytes))
      dropOldest();
    Partial fresh;
    fresh.data.resize(size);
    partial_bytes_ += int64_t{size};
    fresh.fragments = fresh.fragments_left = frags;
    fresh.first_stamp = stamp;
    fresh.seen.assign(frags, false);
    it = partial_.emplace(key, std::move(fresh)).first;
  }
  Partial& m = it->second;
  if (uint64_t{offset} + dn > m.data.size()) {
    erase(it);
    ++counts_.bad;
    ++counts_.incomplete_dropped;
    return;
  }
  if (m.seen[frag_no]) return;  // a duplicate fragment
  m.seen[frag_no] = true;
  std::memcpy(m.data.data() + offset, d, dn);
  if (ch) m.channel = std::move(*ch);
  if (--m.fragments_left > 0) return;
  std::string channel = std::move(m.channel);
  partial_bytes_ -= static_cast<int64_t>(m.data.size());
  std::vector<uint8_t> data = std::move(m.data);
  partial_.erase(it);
  if (internal(channel)) {
    ++counts_.internal;
    return;
  }
  ++counts_.messages;
  done(std::move(channel), std::move(data), stamp);
}

}  // namespace cocarry::bus

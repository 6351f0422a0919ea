#include "cocarry/processes/logger/multicast_source.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <linux/sock_diag.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <time.h>
#include <algorithm>
#include <cerrno>
#include <cstring>

#include "cocarry/util/error.hpp"

namespace cocarry::logger {

namespace {
constexpr uint32_t kMagicShort = 0x4c433032;  // "LC02"
constexpr uint32_t kMagicLong = 0x4c433033;   // "LC03"
constexpr size_t kShortHeader = 8;
constexpr size_t kLongHeader = 20;
constexpr size_t kMaxChannel = 63;  // LCM_MAX_CHANNEL_NAME_LENGTH
constexpr size_t kMaxDatagram = 65536;
constexpr int kMaxEpollEvents = 64;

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
  const std::string rb = urlArg(args, "recv_buf_size");
  ep.recv_buf_bytes = rb.empty() ? 0 : toInt(url, "recv_buf_size", rb);
  return ep;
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
  if (size > opt_.max_message_bytes || frags == 0 || frag_no >= frags) {
    ++counts_.bad;
    return;
  }
  const auto key = std::make_pair(sender, seqno);
  auto it = partial_.find(key);
  if (it != partial_.end() && (it->second.data.size() != size || it->second.fragments != frags)) {
    // A new message reusing a sequence number (wrapped, or a restarted sender): the old one is incomplete.
    partial_.erase(it);
    ++counts_.incomplete_dropped;
    it = partial_.end();
  }
  if (it == partial_.end()) {
    if (static_cast<int>(partial_.size()) >= opt_.max_partial_messages) {
      auto oldest = std::min_element(partial_.begin(), partial_.end(), [](const auto& a, const auto& b) {
        return a.second.first_stamp < b.second.first_stamp;
      });
      partial_.erase(oldest);
      ++counts_.incomplete_dropped;
    }
    Partial fresh;
    fresh.data.resize(size);
    fresh.fragments = fresh.fragments_left = frags;
    fresh.first_stamp = stamp;
    fresh.seen.assign(frags, false);
    it = partial_.emplace(key, std::move(fresh)).first;
  }
  Partial& m = it->second;
  if (uint64_t{offset} + dn > m.data.size()) {
    partial_.erase(it);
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
  std::vector<uint8_t> data = std::move(m.data);
  partial_.erase(it);
  if (internal(channel)) {
    ++counts_.internal;
    return;
  }
  ++counts_.messages;
  done(std::move(channel), std::move(data), stamp);
}

MulticastSource::MulticastSource(const MulticastEndpoint& ep, const MulticastSourceOptions& opt)
    : ep_(ep), opt_(opt), defrag_(opt) {
  if (opt_.batch_datagrams < 1) throw InputError("batch_datagrams must be at least 1");
  in_addr group{};
  inet_aton(ep_.group.c_str(), &group);
  epfd_ = epoll_create1(EPOLL_CLOEXEC);
  if (epfd_ < 0) throw BusError(std::string("epoll_create1: ") + std::strerror(errno));
  for (int i = 0; i < ep_.nports; ++i) {
    const uint16_t port = static_cast<uint16_t>(ep_.port + i);
    const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) throw BusError(std::string("socket: ") + std::strerror(errno));
    fds_.push_back(fd);
    ports_.push_back(port);
    const int one = 1;
    auto fail = [&](const char* what) {
      throw BusError(std::string(what) + " on port " + std::to_string(port) + ": " + std::strerror(errno) +
                     (errno == ENODEV ? " (no multicast route: run in cocarry-netns)" : ""));
    };
    if (setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) != 0) fail("SO_REUSEADDR");
    if (ep_.recv_buf_bytes > 0) {
      const int rb = static_cast<int>(std::min<int64_t>(ep_.recv_buf_bytes, INT32_MAX));
      if (setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rb, sizeof rb) != 0) fail("SO_RCVBUF");
    }
    if (setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof one) != 0) fail("SO_TIMESTAMPNS");
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_ANY);  // as LCM on Linux: the group's datagrams reach every such socket
    addr.sin_port = htons(port);
    if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) fail("bind");
    ip_mreq mreq{};
    mreq.imr_multiaddr = group;
    mreq.imr_interface.s_addr = htonl(INADDR_ANY);
    if (setsockopt(fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) != 0) fail("IP_ADD_MEMBERSHIP");
    int granted = 0;
    socklen_t len = sizeof granted;
    getsockopt(fd, SOL_SOCKET, SO_RCVBUF, &granted, &len);
    kernel_rbuf_ = granted;
    epoll_event ev{};
    ev.events = EPOLLIN;
    ev.data.u32 = static_cast<uint32_t>(i);
    if (epoll_ctl(epfd_, EPOLL_CTL_ADD, fd, &ev) != 0) fail("epoll_ctl");
  }
  const size_t b = static_cast<size_t>(opt_.batch_datagrams);
  bufs_.reset(new uint8_t[b * kMaxDatagram]);
  ctrl_.resize(b * CMSG_SPACE(sizeof(timespec)));
  addrs_.resize(b * sizeof(sockaddr_in));
}

MulticastSource::~MulticastSource() {
  for (int fd : fds_) close(fd);
  if (epfd_ >= 0) close(epfd_);
}

bool MulticastSource::waitReadable(int64_t timeout_us) const {
  pollfd p{epfd_, POLLIN, 0};
  const int64_t t = std::max<int64_t>(timeout_us, 0);
  timespec ts{static_cast<time_t>(t / 1000000), static_cast<long>((t % 1000000) * 1000)};
  return ppoll(&p, 1, &ts, nullptr) > 0 && (p.revents & POLLIN);
}

void MulticastSource::readSocket(int fd, uint16_t port) {
  uint32_t mem[SK_MEMINFO_VARS] = {};
  socklen_t mem_len = sizeof mem;
  if (getsockopt(fd, SOL_SOCKET, SO_MEMINFO, mem, &mem_len) == 0 && mem[SK_MEMINFO_RCVBUF] > 0)
    last_fill_ = std::max(last_fill_, double(mem[SK_MEMINFO_RMEM_ALLOC]) / mem[SK_MEMINFO_RCVBUF]);
  const size_t b = static_cast<size_t>(opt_.batch_datagrams);
  const size_t cs = CMSG_SPACE(sizeof(timespec));
  std::vector<mmsghdr> msgs(b);
  std::vector<iovec> iov(b);
  for (;;) {
    for (size_t k = 0; k < b; ++k) {
      iov[k] = {bufs_.get() + k * kMaxDatagram, kMaxDatagram};
      msgs[k].msg_hdr = {};
      msgs[k].msg_hdr.msg_iov = &iov[k];
      msgs[k].msg_hdr.msg_iovlen = 1;
      msgs[k].msg_hdr.msg_name = addrs_.data() + k * sizeof(sockaddr_in);
      msgs[k].msg_hdr.msg_namelen = sizeof(sockaddr_in);
      msgs[k].msg_hdr.msg_control = ctrl_.data() + k * cs;
      msgs[k].msg_hdr.msg_controllen = cs;
    }
    const int got = recvmmsg(fd, msgs.data(), static_cast<unsigned>(b), MSG_DONTWAIT, nullptr);
    if (got <= 0) return;  // EAGAIN: the socket is empty
    int64_t now = -1;
    for (int k = 0; k < got; ++k) {
      msghdr& h = msgs[k].msg_hdr;
      int64_t t = -1;  // [ns]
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
      const auto* from = static_cast<const sockaddr_in*>(h.msg_name);
      const uint64_t sender =
          (uint64_t{ntohl(from->sin_addr.s_addr)} << 32) | (uint64_t{ntohs(from->sin_port)} << 16) | port;
      defrag_.feed(static_cast<const uint8_t*>(iov[k].iov_base), msgs[k].msg_len, sender, t,
                   [this](std::string&& ch, std::vector<uint8_t>&& data, int64_t stamp_ns) {
                     held_.push_back(Held{stamp_ns, order_++, std::move(ch), std::move(data)});
                   });
    }
    if (static_cast<size_t>(got) < b) return;  // fewer than asked: nothing more was queued
  }
}

int64_t MulticastSource::heldReleaseInUs(int64_t now_wall_us) const {
  if (held_.empty()) return -1;
  // held_ is sorted by stamp after every drain (only drain() adds to it): the front is the earliest.
  return std::max<int64_t>(0, held_.front().stamp_ns / 1000 + opt_.reorder_us - now_wall_us);
}

size_t MulticastSource::drain(int64_t now_wall_us, bool all, const Sink& sink) {
  epoll_event evs[kMaxEpollEvents];
  last_fill_ = 0;
  for (;;) {
    const int n = epoll_wait(epfd_, evs, kMaxEpollEvents, 0);
    if (n <= 0) break;
    for (int i = 0; i < n; ++i) readSocket(fds_[evs[i].data.u32], ports_[evs[i].data.u32]);
    if (n < kMaxEpollEvents) break;
  }
  peak_fill_ = std::max(peak_fill_, last_fill_);
  if (held_.empty()) return 0;
  // In receive-stamp order (nanoseconds; arrival order among equal stamps), holding back the last reorder_us.
  std::sort(held_.begin(), held_.end(), [](const Held& a, const Held& b) {
    return a.stamp_ns < b.stamp_ns || (a.stamp_ns == b.stamp_ns && a.order < b.order);
  });
  size_t ready = held_.size();
  // A stamp ahead of the wall clock means the clock was stepped back: waiting for it could take that long.
  const bool stepped_back = held_.back().stamp_ns > (now_wall_us + opt_.reorder_us) * 1000;
  if (!all && !stepped_back) {
    const int64_t horizon_ns = (now_wall_us - opt_.reorder_us) * 1000;
    ready = static_cast<size_t>(
        std::partition_point(held_.begin(), held_.end(), [&](const Held& h) { return h.stamp_ns <= horizon_ns; }) -
        held_.begin());
  }
  for (size_t i = 0; i < ready; ++i) {
    const Held& h = held_[i];
    sink(WireMessage{&h.channel, h.data.data(), h.data.size(), h.stamp_ns / 1000});
  }
  held_.erase(held_.begin(), held_.begin() + static_cast<std::ptrdiff_t>(ready));
  return ready;
}

}  // namespace cocarry::logger

#include "cocarry/bus/direct_receiver.hpp"

#include <netinet/in.h>
#include <poll.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <iterator>

#include "cocarry/util/error.hpp"

namespace cocarry::bus {

namespace {
constexpr int kMaxEvents = 16;
constexpr size_t kBatch = 8;  // datagrams per recvmmsg: a tick's few; a fragmented model takes a few calls
}  // namespace

DirectReceiver::DirectReceiver(const MulticastEndpoint& ep, const DefragOptions& defrag)
    : ep_(ep), defrag_(defrag), batch_(kBatch) {
  epfd_ = epoll_create1(EPOLL_CLOEXEC);
  if (epfd_ < 0) throw BusError(std::string("epoll_create1: ") + std::strerror(errno));
}

DirectReceiver::~DirectReceiver() {
  for (auto& [port, s] : sockets_) close(s.fd);
  if (epfd_ >= 0) close(epfd_);
}

int DirectReceiver::subscribe(const std::string& channel, int queue_capacity, Handler handler) {
  const uint16_t port = channelPort(ep_, channel);
  auto it = sockets_.find(port);
  if (it == sockets_.end()) {
    const int fd = openMulticastSocket(ep_, port, /*timestamps=*/true, &kernel_rbuf_);
    it = sockets_.emplace(port, Socket{fd, 0}).first;
  }
  ++it->second.users;
  ++it->second.waking;
  try {
    updateEpoll(port, it->second);
  } catch (...) {
    if (--it->second.users == 0) {
      close(it->second.fd);
      sockets_.erase(it);
    } else {
      --it->second.waking;
    }
    throw;
  }
  const int id = next_id_++;
  subs_.emplace(id, Sub{channel, port, std::max(queue_capacity, 1), std::move(handler)});
  return id;
}

void DirectReceiver::unsubscribe(int id) {
  auto it = subs_.find(id);
  if (it == subs_.end()) return;
  pending_.erase(std::remove_if(pending_.begin(), pending_.end(), [id](const Pending& p) { return p.sub == id; }),
                 pending_.end());
  auto s = sockets_.find(it->second.port);
  if (s != sockets_.end()) {
    if (it->second.wake) --s->second.waking;
    if (--s->second.users == 0) {
      if (s->second.in_epoll) epoll_ctl(epfd_, EPOLL_CTL_DEL, s->second.fd, nullptr);
      close(s->second.fd);
      sockets_.erase(s);
    } else {
      try {
        updateEpoll(s->first, s->second);
      } catch (const BusError&) {
        // Left in the wait: the socket still wakes it (more wake-ups, nothing lost).
      }
    }
  }
  subs_.erase(it);
}

void DirectReceiver::setWake(int id, bool wake) {
  auto it = subs_.find(id);
  if (it == subs_.end() || it->second.wake == wake) return;
  auto s = sockets_.find(it->second.port);
  if (s == sockets_.end()) return;
  it->second.wake = wake;
  s->second.waking += wake ? 1 : -1;
  try {
    updateEpoll(s->first, s->second);
  } catch (...) {  // unchanged, so that a later call tries again
    it->second.wake = !wake;
    s->second.waking -= wake ? 1 : -1;
    throw;
  }
}

void DirectReceiver::updateEpoll(uint16_t port, Socket& s) {
  const bool want = s.waking > 0;
  if (want == s.in_epoll) return;
  epoll_event ev{};
  ev.events = EPOLLIN;
  ev.data.u32 = port;
  if (epoll_ctl(epfd_, want ? EPOLL_CTL_ADD : EPOLL_CTL_DEL, s.fd, &ev) != 0)
    throw BusError("epoll_ctl on port " + std::to_string(port) + ": " + std::strerror(errno));
  s.in_epoll = want;
}

void DirectReceiver::enqueue(const std::string& channel, std::vector<uint8_t>&& data, int64_t stamp_ns) {
  std::shared_ptr<const std::vector<uint8_t>> shared;
  for (auto& [id, sub] : subs_) {
    if (sub.channel != channel) continue;
    if (!shared) shared = std::make_shared<const std::vector<uint8_t>>(std::move(data));
    if (sub.queued >= sub.capacity) {
      // liblcm's rule: a full queue drops its oldest message.
      const int sid = id;
      auto old = std::find_if(pending_.begin(), pending_.end(), [sid](const Pending& p) { return p.sub == sid; });
      if (old != pending_.end()) {
        pending_.erase(old);
        --sub.queued;
        ++counts_.queue_dropped;
      }
    }
    // In arrival-stamp order (nearly always at the back; equal stamps keep the order they were read in).
    auto at = pending_.end();
    while (at != pending_.begin() && std::prev(at)->stamp_ns > stamp_ns) --at;
    pending_.insert(at, Pending{id, stamp_ns, shared});
    ++sub.queued;
  }
  if (!shared) ++counts_.other_channel;
}

void DirectReceiver::readSocket(int fd, uint16_t port) {
  for (;;) {
    const int got = batch_.receive(fd);
    for (int k = 0; k < got; ++k) {
      ++counts_.datagrams;
      const int64_t bad_before = defrag_.counts().bad;
      // The arrival stamp also orders partial messages: the oldest is the first dropped when the bound is reached.
      defrag_.feed(batch_.data(k), batch_.size(k), batch_.sender(k, port), batch_.stampNs(k),
                   [this](std::string&& channel, std::vector<uint8_t>&& data, int64_t stamp_ns) {
                     enqueue(channel, std::move(data), stamp_ns);
                   });
      counts_.bad += defrag_.counts().bad - bad_before;
    }
    if (static_cast<size_t>(got) < batch_.capacity()) return;  // fewer than asked: the socket is empty now
  }
}

void DirectReceiver::readPassive() {
  for (auto& [port, s] : sockets_)
    if (!s.in_epoll) readSocket(s.fd, port);
}

void DirectReceiver::readAll() {
  if (pending_.empty()) readPassive();  // (handleOne() is called once per message: read them once per batch)
  epoll_event evs[kMaxEvents];
  for (;;) {
    const int n = epoll_wait(epfd_, evs, kMaxEvents, 0);
    if (n <= 0) return;
    for (int i = 0; i < n; ++i) {
      auto s = sockets_.find(static_cast<uint16_t>(evs[i].data.u32));
      if (s != sockets_.end()) readSocket(s->second.fd, s->first);
    }
    if (n < kMaxEvents) return;
  }
}

void DirectReceiver::readReady() {
  readPassive();
  for (const uint16_t port : ready_) {
    auto s = sockets_.find(port);
    if (s != sockets_.end()) readSocket(s->second.fd, port);
  }
  ready_.clear();
}

bool DirectReceiver::wait(int64_t timeout_us) {
  if (!pending_.empty() || !ready_.empty()) return true;
  epoll_event evs[kMaxEvents];
  const int64_t t = std::max<int64_t>(timeout_us, 0);
  const timespec ts{static_cast<time_t>(t / 1000000), static_cast<long>((t % 1000000) * 1000)};
  int n = -1;
  if (pwait2_) {
    n = epoll_pwait2(epfd_, evs, kMaxEvents, &ts, nullptr);
    if (n < 0 && errno == ENOSYS) pwait2_ = false;
  }
  if (!pwait2_) {
    pollfd p{epfd_, POLLIN, 0};
    if (ppoll(&p, 1, &ts, nullptr) <= 0) return false;
    n = epoll_wait(epfd_, evs, kMaxEvents, 0);
  }
  if (n <= 0) return false;  // timeout, or a signal
  for (int i = 0; i < n; ++i) ready_.push_back(static_cast<uint16_t>(evs[i].data.u32));
  return true;
}

bool DirectReceiver::dispatchOne() {
  if (pending_.empty()) return false;
  Pending p = std::move(pending_.front());
  pending_.pop_front();
  auto it = subs_.find(p.sub);
  if (it == subs_.end()) return true;  // unsubscribed meanwhile (cannot happen: unsubscribe drops its queue)
  --it->second.queued;
  ++counts_.delivered;
  // The handler may subscribe or unsubscribe (maps keep other elements valid); take what it needs first.
  Handler h = it->second.handler;
  const std::string channel = it->second.channel;
  h(p.data->data(), p.data->size(), channel);
  return true;
}

bool DirectReceiver::handleOne() {
  if (!ready_.empty())
    readReady();
  else
    readAll();
  return dispatchOne();
}

int DirectReceiver::handleReady() {
  readReady();
  int n = 0;
  while (dispatchOne()) ++n;
  return n;
}

}  // namespace cocarry::bus

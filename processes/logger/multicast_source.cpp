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
constexpr int kMaxEpollEvents = 64;
}  // namespace

MulticastSource::MulticastSource(const MulticastEndpoint& ep, const MulticastSourceOptions& opt)
    : ep_(ep), opt_(opt), defrag_(opt), batch_(static_cast<size_t>(std::max(opt.batch_datagrams, 1))) {
  if (opt_.batch_datagrams < 1) throw InputError("batch_datagrams must be at least 1");
  epfd_ = epoll_create1(EPOLL_CLOEXEC);
  if (epfd_ < 0) throw BusError(std::string("epoll_create1: ") + std::strerror(errno));
  for (int i = 0; i < ep_.nports; ++i) {
    const uint16_t port = static_cast<uint16_t>(ep_.port + i);
    const int fd = bus::openMulticastSocket(ep_, port, /*timestamps=*/true, &kernel_rbuf_);
    fds_.push_back(fd);
    ports_.push_back(port);
    epoll_event ev{};
    ev.events = EPOLLIN;
    ev.data.u32 = static_cast<uint32_t>(i);
    if (epoll_ctl(epfd_, EPOLL_CTL_ADD, fd, &ev) != 0)
      throw BusError("epoll_ctl on port " + std::to_string(port) + ": " + std::strerror(errno));
  }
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
  for (;;) {
    const int got = batch_.receive(fd);
    for (int k = 0; k < got; ++k)
      defrag_.feed(batch_.data(k), batch_.size(k), batch_.sender(k, port), batch_.stampNs(k),
                   [this](std::string&& ch, std::vector<uint8_t>&& data, int64_t stamp_ns) {
                     held_.push_back(Held{stamp_ns, order_++, std::move(ch), std::move(data)});
                   });
    if (static_cast<size_t>(got) < batch_.capacity()) return;  // fewer than asked: nothing more was queued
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

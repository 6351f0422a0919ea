#include "cocarry/bus/bus.hpp"

#include <poll.h>

#include "cocarry/bus/direct_receiver.hpp"
#include "cocarry/bus/lcm_wire.hpp"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <regex>

namespace cocarry::bus {

Channels::Channels(const std::string& p)
    : state(p + "STATE"),
      command(p + "COMMAND"),
      wrench_estimate(p + "WRENCH_ESTIMATE"),
      ft_sensor(p + "FT_SENSOR"),
      demo_handle_ft(p + "DEMO_HANDLE_FT"),
      ground_truth(p + "GROUND_TRUTH"),
      gmm_model(p + "GMM_MODEL"),
      task_status(p + "TASK_STATUS"),
      fault(p + "FAULT"),
      health(p + "HEALTH"),
      controller_mode(p + "CONTROLLER_MODE"),
      sim_control(p + "SIM_CONTROL"),
      goal(p + "GOAL"),
      tpgmm_model(p + "TPGMM_MODEL") {}

std::string withRecvBuffer(const std::string& url, int64_t bytes) {
  if ((url.rfind("udpm://", 0) != 0 && url.rfind("mpudpm://", 0) != 0) ||
      url.find("recv_buf_size=") != std::string::npos || bytes <= 0)
    return url;
  return url + (url.find('?') == std::string::npos ? "?" : "&") + "recv_buf_size=" + std::to_string(bytes);
}

std::string resolveUrl(const BusOptions& opt, std::string* warning) {
  std::string url = opt.url;
  if (url.empty()) {
    const char* env = std::getenv("LCM_DEFAULT_URL");
    url = (env && *env) ? env : kDefaultUrl;
  }
  // Providers that can leave the host: udpm:// and mpudpm:// (multicast, by their ttl) and tcpq:// (a TCP server,
  // unless on the loopback). LCM splits URL arguments on '&' and ',' and the last ttl= wins, so EVERY ttl= counts
  // and a value that is not a plain number is refused: "?ttl=0&ttl=1", "?recv_buf_size=1,ttl=1" and a bare
  // "mpudpm://" are not host-only (tests/faults/ttl_refused.sh asserts each).
  if (url.rfind("udpm://", 0) == 0 || url.rfind("mpudpm://", 0) == 0) {
    int ttl = 0;  // LCM's default ttl for udpm is 0
    static const std::regex ttl_re("[?&,]ttl=([^&,]*)");
    for (auto it = std::sregex_iterator(url.begin(), url.end(), ttl_re); it != std::sregex_iterator(); ++it) {
      const std::string v = (*it)[1];
      if (v.empty() || v.size() > 3 || v.find_first_not_of("0123456789") != std::string::npos)
        throw BusError("LCM URL '" + url + "': ttl '" + v + "' is not a number in 0..255");
      ttl = std::max(ttl, std::stoi(v));
    }
    if (ttl > 0) {
      if (!opt.allow_network)
        throw BusError("LCM URL '" + url + "' has ttl=" + std::to_string(ttl) +
                       ": traffic would leave this host. LCM has no authentication; pass --allow-network to do "
                       "this on purpose (see README, 'Bus security').");
      if (warning)
        *warning = "WARNING: LCM traffic leaves this host (ttl=" + std::to_string(ttl) +
                   "); anyone on the network can read and send robot commands.";
    }
  } else if (url.rfind("tcpq://", 0) == 0) {
    const std::string host = url.substr(7, url.find_first_of(":/?", 7) - 7);
    const bool loopback = host.empty() || host == "localhost" || host.rfind("127.", 0) == 0;
    if (!loopback) {
      if (!opt.allow_network)
        throw BusError("LCM URL '" + url + "' sends to a TCP server on '" + host +
                       "': traffic would leave this host. LCM has no authentication; pass --allow-network to do this "
                       "on purpose (see README, 'Bus security').");
      if (warning)
        *warning = "WARNING: LCM traffic leaves this host (tcpq to " + host +
                   "); anyone who reaches that server can read and send robot commands.";
    }
  }
  return url;
}

// A subscription through liblcm: the handler behind LCM's member-function callback.
struct Bus::LcmSub {
  RawHandler handler;
  lcm::Subscription* sub = nullptr;
  void onRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel) {
    handler(static_cast<const uint8_t*>(rbuf->data), rbuf->data_size, channel);
  }
};

Bus::Bus(const BusOptions& opt, Clock& clock) : clock_(clock), channels_(opt.channel_prefix) {
  std::string warning;
  url_ = resolveUrl(opt, &warning);
  if (!warning.empty()) std::cerr << warning << std::endl;
  lcm_ = std::make_unique<lcm::LCM>(url_);
  if (!lcm_->good()) {
    throw BusError("LCM could not start on '" + url_ +
                   "'. For udpm:// a multicast route is required, even on one host. Run inside a private network "
                   "namespace with one (tools/netns/cocarry-netns), or: ip route add 224.0.0.0/4 dev lo");
  }
  bool via_lcm = opt.lcm_receive;
  if (const char* env = std::getenv("COCARRY_LCM_RECEIVE"); env && *env) {
    const std::string v = env;
    if (v == "liblcm")
      via_lcm = true;
    else if (v != "direct")
      throw BusError("COCARRY_LCM_RECEIVE='" + v + "': expected 'direct' or 'liblcm'");
  }
  if (!via_lcm) {
    if (const auto ep = multicastEndpoint(url_)) {
      DefragOptions d;
      d.max_partial_bytes = opt.max_partial_bytes;
      direct_ = std::make_unique<DirectReceiver>(*ep, d);
    }
  }
}

Bus::~Bus() {
  for (auto& [id, s] : lcm_subs_)
    if (s->sub) lcm_->unsubscribe(s->sub);
}

int Bus::subscribe(const std::string& channel, int queue_capacity, RawHandler handler) {
  if (direct_ && !isRegexChannel(channel)) return direct_->subscribe(channel, queue_capacity, std::move(handler));
  auto s = std::make_unique<LcmSub>();
  s->handler = std::move(handler);
  s->sub = lcm_->subscribe(channel, &LcmSub::onRaw, s.get());
  if (!s->sub) throw BusError("LCM could not subscribe to '" + channel + "' on '" + url_ + "'");
  s->sub->setQueueCapacity(std::max(queue_capacity, 1));
  lcm_used_ = true;
  const int id = next_id_--;
  lcm_subs_.emplace(id, std::move(s));
  return id;
}

void Bus::unsubscribe(int id) {
  if (id > 0) {
    if (direct_) direct_->unsubscribe(id);
    return;
  }
  auto it = lcm_subs_.find(id);
  if (it == lcm_subs_.end()) return;
  if (it->second->sub) lcm_->unsubscribe(it->second->sub);
  lcm_subs_.erase(it);
}

void Bus::setWake(int id, bool wake) {
  if (id > 0 && direct_) direct_->setWake(id, wake);
}

bool Bus::pollBoth(int64_t timeout_us, bool* direct_ready, bool* lcm_ready) {
  *direct_ready = *lcm_ready = false;
  if (direct_ && direct_->hasPending()) {
    *direct_ready = true;
    return true;
  }
  pollfd fds[2];
  int n = 0, di = -1, li = -1;
  if (direct_) {
    di = n;
    fds[n++] = pollfd{direct_->fd(), POLLIN, 0};
  }
  // liblcm's descriptor only where it has subscriptions: asking for it starts its receive thread (on udpm one that
  // wakes for every datagram of the group).
  if (!direct_ || lcm_used_) {
    li = n;
    fds[n++] = pollfd{lcm_->getFileno(), POLLIN, 0};
  }
  const int64_t t = std::max<int64_t>(timeout_us, 0);
  timespec ts{static_cast<time_t>(t / 1000000), static_cast<long>((t % 1000000) * 1000)};
  if (ppoll(fds, static_cast<nfds_t>(n), &ts, nullptr) <= 0) return false;
  if (di >= 0) *direct_ready = (fds[di].revents & POLLIN) != 0;
  if (li >= 0) *lcm_ready = (fds[li].revents & POLLIN) != 0;
  return *direct_ready || *lcm_ready;
}

bool Bus::handleOnce(int timeout_ms) {
  if (!direct_) return lcm_->handleTimeout(timeout_ms) > 0;
  const int64_t deadline = clock_.monotonicUs() + int64_t{std::max(timeout_ms, 0)} * 1000;
  for (;;) {
    if (!lcm_used_) {
      // The direct path alone: read what is queued, else wait on its sockets (epoll_pwait2).
      if (direct_->handleOne()) return true;
      const int64_t left = deadline - clock_.monotonicUs();
      if (left <= 0 || !clock_.advancesByItself()) return false;
      direct_->wait(left);
      continue;
    }
    bool d = false, l = false;
    const int64_t left = deadline - clock_.monotonicUs();
    if (!pollBoth(std::max<int64_t>(left, 0), &d, &l)) {
      if (left <= 0 || !clock_.advancesByItself()) return false;
      continue;  // a signal ended the wait early
    }
    if (d && direct_->handleOne()) return true;
    if (l && lcm_->handleTimeout(0) > 0) return true;
    // Only datagrams of other channels (or fragments) were read: wait on until the deadline.
    if (clock_.monotonicUs() >= deadline) return false;
  }
}

bool Bus::waitReadable(int64_t timeout_us) {
  if (direct_ && !lcm_used_) return direct_->wait(timeout_us);
  bool d = false, l = false;
  return pollBoth(timeout_us, &d, &l);
}

int Bus::handleReady() {
  if (direct_ && !lcm_used_) return direct_->handleReady();
  int n = 0;
  while (handleOnce(0)) ++n;
  return n;
}

int64_t wallTimeUs() {
  return systemClock().wallUs();
}

int64_t monotonicUs() {
  return systemClock().monotonicUs();
}

}  // namespace cocarry::bus

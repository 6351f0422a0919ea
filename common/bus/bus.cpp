#include "cocarry/bus/bus.hpp"

#include <poll.h>

#include <algorithm>
#include <chrono>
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
}

bool Bus::handleOnce(int timeout_ms) {
  return lcm_->handleTimeout(timeout_ms) > 0;
}

bool Bus::waitReadable(int64_t timeout_us) {
  pollfd fd{lcm_->getFileno(), POLLIN, 0};
  const int64_t t = std::max<int64_t>(timeout_us, 0);
  timespec ts{static_cast<time_t>(t / 1000000), static_cast<long>((t % 1000000) * 1000)};
  return ppoll(&fd, 1, &ts, nullptr) > 0 && (fd.revents & POLLIN);
}

int64_t wallTimeUs() {
  return systemClock().wallUs();
}

int64_t monotonicUs() {
  return systemClock().monotonicUs();
}

}  // namespace cocarry::bus

#include "bus/bus.hpp"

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
      sim_control(p + "SIM_CONTROL") {}

std::string resolveUrl(const BusOptions& opt, std::string* warning) {
  std::string url = opt.url;
  if (url.empty()) {
    const char* env = std::getenv("LCM_DEFAULT_URL");
    url = (env && *env) ? env : kDefaultUrl;
  }
  if (url.rfind("udpm://", 0) == 0) {
    std::smatch m;
    int ttl = 0;  // LCM's default ttl for udpm is 0
    if (std::regex_search(url, m, std::regex("[?&]ttl=([0-9]+)"))) ttl = std::stoi(m[1]);
    if (ttl > 0) {
      if (!opt.allow_network)
        throw BusError("LCM URL '" + url + "' has ttl=" + std::to_string(ttl) +
                       ": traffic would leave this host. LCM has no authentication; pass --allow-network to do "
                       "this on purpose (see README, 'Bus security').");
      if (warning)
        *warning = "WARNING: LCM traffic leaves this host (ttl=" + std::to_string(ttl) +
                   "); anyone on the network can read and send robot commands.";
    }
  }
  return url;
}

Bus::Bus(const BusOptions& opt) : channels_(opt.channel_prefix) {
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

bool Bus::handleOnce(int timeout_ms) { return lcm_->handleTimeout(timeout_ms) > 0; }

int64_t wallTimeUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

int64_t monotonicUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

}  // namespace cocarry::bus

#pragma once
// Command-line and config-file options every process shares (CLI11). Config files are INI/TOML
// (`--config FILE`); unknown keys are refused, so a typo never silently falls back to a default.
#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>

#include "cocarry/bus/bus.hpp"

namespace cocarry::bus {

inline void addBusOptions(CLI::App& app, BusOptions& opt) {
  app.add_option("--lcm-url", opt.url, "LCM URL (default: $LCM_DEFAULT_URL or udpm://239.255.76.67:7667?ttl=0)");
  app.add_option("--channel-prefix", opt.channel_prefix, "prefix of every channel name (robot name, e.g. WMM1_)");
  app.add_flag("--allow-network", opt.allow_network, "allow an LCM URL with ttl > 0 (traffic leaves the host)");
  app.add_flag("--lcm-receive", opt.lcm_receive,
               "udpm/mpudpm: receive through liblcm's receive thread instead of reading the sockets directly "
               "(also $COCARRY_LCM_RECEIVE=liblcm)");
  app.add_option("--lcm-max-partial-bytes", opt.max_partial_bytes,
                 "udpm/mpudpm, direct receive: bytes all fragmented messages being reassembled may hold (the oldest "
                 "are dropped for a new one; a message declaring more is refused) [bytes]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
}

inline void addConfigOption(CLI::App& app) {
  app.set_config("--config", "", "read options from an INI/TOML file (keys = long option names)");
  app.allow_config_extras(false);
}

/// SIGINT / SIGTERM set a flag the main loop polls.
inline std::atomic<bool>& stopFlag() {
  static std::atomic<bool> flag{false};
  return flag;
}
inline void installStopSignals() {
  struct sigaction sa {};
  sa.sa_handler = [](int) { stopFlag().store(true); };
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
}

}  // namespace cocarry::bus

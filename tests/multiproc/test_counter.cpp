// cocarry-test-counter: counts robot_state_t on a channel through the guarded Inbox; publishes HEALTH so a
// launcher can wait for it. Exits 0 when exactly --expect were accepted (and --expect-rejected rejected, if given)
// and nothing arrived for --idle seconds; 1 on --timeout or a wrong count.
#include <CLI/CLI.hpp>
#include <cocarry/robot_state_t.hpp>
#include <csignal>
#include <iostream>

#include "cocarry/bus/bus.hpp"
#include "cocarry/bus/health.hpp"
#include "cocarry/bus/inbox.hpp"

using namespace cocarry;

namespace {
volatile std::sig_atomic_t g_stop = 0;
void onSignal(int) {
  g_stop = 1;
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cocarry-test-counter: count robot_state_t messages"};
  std::string channel = "STATE", name = "cocarry-test-counter";
  int64_t expect = 100, expect_rejected = -1;
  double timeout_s = 20, idle_s = 0.5;
  int queue = 100000;
  app.add_option("--channel", channel)->capture_default_str();
  app.add_option("--expect", expect)->capture_default_str();
  app.add_option("--expect-rejected", expect_rejected, "-1: any")->capture_default_str();
  app.add_option("--timeout", timeout_s)->capture_default_str();
  app.add_option("--idle", idle_s)->capture_default_str();
  app.add_option("--queue", queue)->capture_default_str();
  app.add_option("--name", name)->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  try {
    bus::Bus bus(bus::BusOptions{});
    bus::ProcessMonitor monitor(bus, name);
    bus::InboxOptions io;
    io.queue_capacity = queue;
    int64_t n = 0;
    bus::Inbox<robot_state_t> inbox(bus, monitor, channel, io, [&n](const robot_state_t&) { ++n; });
    const int64_t t0 = bus::monotonicUs();
    int64_t last_msg = t0;
    monitor.publishHealth();
    while (!g_stop && bus::monotonicUs() - t0 < static_cast<int64_t>(timeout_s * 1e6)) {
      if (bus.handleOnce(20)) last_msg = bus::monotonicUs();
      monitor.tick();
      if (n >= expect && bus::monotonicUs() - last_msg > static_cast<int64_t>(idle_s * 1e6)) break;
    }
    const auto& st = inbox.stats();
    const int64_t rejected = st.rejected_decode + st.rejected_invalid;
    std::cerr << "cocarry-test-counter: accepted " << st.accepted << " (expected " << expect << "), rejected "
              << rejected << " (decode " << st.rejected_decode << ", invalid " << st.rejected_invalid
              << "; last: " << st.last_reject_reason << ")" << std::endl;
    const bool ok = st.accepted == expect && (expect_rejected < 0 || rejected == expect_rejected);
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "cocarry-test-counter: " << e.what() << std::endl;
    return 1;
  }
}

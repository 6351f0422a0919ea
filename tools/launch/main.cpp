// cocarry-launch: start a set of processes in order, each after the previous one published HEALTH; supervise,
// restart, and stop them in reverse order. Exit codes: 0 ok, 1 a critical process failed, 2 bad input,
// 128+N stopped by signal N; with --until NAME, NAME's exit status.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cerrno>
#include <climits>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <map>
#include <memory>

#include "cocarry/bus/bus.hpp"
#include "cocarry/bus/health.hpp"
#include "cocarry/bus/inbox.hpp"
#include "cocarry/tools/launch/launch_file.hpp"
#include "cocarry/tools/launch/supervisor.hpp"
#include "cocarry/util/parse.hpp"

namespace {

using namespace cocarry;
using namespace cocarry::launch;

volatile std::sig_atomic_t g_signal = 0;
void onSignal(int sig) {
  g_signal = sig;
}

std::string selfExe() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return {};
  buf[n] = 0;
  return buf;
}

std::string dirOf(const std::string& p) {
  const auto s = p.rfind('/');
  return s == std::string::npos ? "." : p.substr(0, s);
}

// Re-executes this launcher under cocarry-netns (found next to it, else on PATH) unless already in a namespace.
void reexecInNetns(int argc, char** argv) {
  const char* in = std::getenv("COCARRY_NETNS");
  if (in && std::string(in) == "1") return;
  const std::string self = selfExe();
  std::string netns = dirOf(self) + "/cocarry-netns";
  if (access(netns.c_str(), X_OK) != 0) netns = "cocarry-netns";
  std::vector<std::string> args = {netns, "--", self};
  for (int i = 1; i < argc; ++i) args.emplace_back(argv[i]);
  std::vector<char*> cargs;
  for (auto& a : args) cargs.push_back(a.data());
  cargs.push_back(nullptr);
  execvp(cargs[0], cargs.data());
  throw LaunchError("--netns: cannot execute '" + netns + "': " + std::strerror(errno));
}

// Records when each process name last published HEALTH.
struct HealthWatch {
  std::map<std::string, int64_t> last_us;
  void onHealth(const health_t& h) { last_us[h.process] = steadyUs(); }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "cocarry-launch: start processes in order (waiting for each one's HEALTH), supervise, stop in "
      "reverse order"};
  std::string file, until, url, prefix;
  std::vector<std::string> procs;
  bool netns = false, allow_network = false;
  LaunchDefaults defaults;
  SupervisorOptions sopt;
  int health_queue = 256;
  app.add_option("file", file, "YAML launch file (list of {name, cmd, wait_health, timeout_s, restart, critical})");
  app.add_option("--proc", procs,
                 "Extra process 'NAME[:nowait,optional,restart]=COMMAND LINE' (after the file's, in order)");
  app.add_option("--until", until, "Exit with this process's exit status when it ends, stopping the rest");
  app.add_flag("--netns", netns, "Re-run inside a private network namespace (cocarry-netns) unless already in one");
  app.add_option("--health-timeout", defaults.timeout_s, "Default seconds to wait for a process's HEALTH")
      ->capture_default_str();
  app.add_option("--max-restarts", defaults.max_restarts, "Default restarts for restart: on-failure")
      ->capture_default_str();
  app.add_option("--restart-backoff", defaults.backoff_s, "Default first restart delay [s], doubling each time")
      ->capture_default_str();
  app.add_option("--sigint-grace", sopt.stop.sigint_grace_s, "Seconds between SIGINT and SIGTERM when stopping")
      ->capture_default_str();
  app.add_option("--sigterm-grace", sopt.stop.sigterm_grace_s, "Seconds between SIGTERM and SIGKILL when stopping")
      ->capture_default_str();
  app.add_option("--url", url, "LCM URL (default $LCM_DEFAULT_URL, else udpm ttl=0)");
  app.add_option("--prefix", prefix, "Channel prefix of this robot (HEALTH is PREFIX+HEALTH)");
  app.add_flag("--allow-network", allow_network, "Allow an LCM URL with ttl > 0");
  app.add_option("--health-queue", health_queue, "HEALTH subscription queue length")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  try {
    if (netns) reexecInNetns(argc, argv);
    std::vector<ProcSpec> specs;
    if (!file.empty()) specs = loadLaunchFile(file, defaults);
    for (const auto& p : procs) specs.push_back(parseProcArg(p, defaults));
    if (specs.empty()) throw InputError("nothing to launch: give a launch file and/or --proc");
    checkSpecs(specs);
    sopt.until = until;

    // Children find the project's binaries first: they all live in the launcher's directory.
    const char* path = std::getenv("PATH");
    const std::string bin = dirOf(selfExe());
    setenv("PATH", (bin + ":" + (path ? path : "/usr/bin:/bin")).c_str(), 1);

    struct sigaction sa {};
    sa.sa_handler = onSignal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    sigaction(SIGHUP, &sa, nullptr);

    bool need_bus = false;
    for (const auto& s : specs) need_bus = need_bus || s.wait_health;
    std::unique_ptr<bus::Bus> bus;
    std::unique_ptr<bus::ProcessMonitor> monitor;
    std::unique_ptr<bus::Inbox<health_t>> inbox;
    HealthWatch watch;
    SupervisorHooks hooks;
    hooks.stop_requested = [] { return static_cast<int>(g_signal); };
    if (need_bus) {
      bus::BusOptions bo;
      bo.url = url;
      bo.allow_network = allow_network;
      bo.channel_prefix = prefix;
      bus = std::make_unique<bus::Bus>(bo);
      monitor = std::make_unique<bus::ProcessMonitor>(*bus, "cocarry-launch");
      bus::InboxOptions io;
      io.queue_capacity = health_queue;
      inbox = std::make_unique<bus::Inbox<health_t>>(*bus, *monitor, bus->channels().health, io,
                                                     [&watch](const health_t& h) { watch.onHealth(h); });
      hooks.pump = [&](double s) {
        const int64_t end = steadyUs() + static_cast<int64_t>(s * 1e6);
        for (int64_t now = steadyUs(); now < end; now = steadyUs()) {
          bus->handleOnce(static_cast<int>((end - now) / 1000) + 1);
          monitor->tick();
        }
      };
      hooks.health_names = [&watch] {
        std::vector<std::string> names;
        for (const auto& kv : watch.last_us) names.push_back(kv.first);
        return names;
      };
      hooks.health_seen = [&watch](const std::string& name, int64_t since) {
        const auto it = watch.last_us.find(name);
        return it != watch.last_us.end() && it->second >= since;
      };
    }
    Supervisor sup(specs, sopt, hooks, std::cerr);
    return sup.run();
  } catch (const std::exception& e) {
    std::cerr << "cocarry-launch: " << e.what() << std::endl;
    return exitCodeFor(e);
  }
}

#include "cocarry/tools/session/session.hpp"

#include <limits.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include <iostream>
#include "cocarry/bus/cli.hpp"

namespace cocarry::session {

std::string binDir() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) return ".";
  std::string p(buf, static_cast<size_t>(n));
  return p.substr(0, p.find_last_of('/'));
}

void ensureNetns(int argc, char** argv) {
  const char* in = std::getenv("COCARRY_NETNS");
  if (in && std::string(in) == "1") return;
  const std::string netns = binDir() + "/cocarry-netns";
  std::vector<char*> args;
  args.push_back(const_cast<char*>(netns.c_str()));
  std::string dashdash = "--";
  args.push_back(dashdash.data());
  std::string self = binDir() + "/" + std::string(argv[0]).substr(std::string(argv[0]).find_last_of('/') + 1);
  args.push_back(self.data());
  for (int i = 1; i < argc; ++i) args.push_back(argv[i]);
  args.push_back(nullptr);
  execv(netns.c_str(), args.data());
  throw SessionError("cannot run '" + netns + "' to make a private network namespace: " + std::strerror(errno));
}

Session::Session(bus::Bus& bus, bus::ProcessMonitor& monitor, double health_timeout_s, launch::StopPolicy stop_policy)
    : bus_(bus),
      health_timeout_s_(health_timeout_s),
      group_(stop_policy),
      health_(bus, monitor, bus.channels().health, bus::InboxOptions{64, false},
              [this](const health_t& h) { healthy_.insert(h.process); }),
      fault_(bus, monitor, bus.channels().fault, bus::InboxOptions{64, false}, [this](const fault_t& f) {
        if (f.active) faults_.push_back(f.source + ": " + f.reason + " (" + f.detail + ")");
      }) {}

Session::~Session() {
  stop();
}

void Session::add(const ProcSpec& spec) {
  ProcSpec s = spec;
  if (!s.argv.empty() && s.argv[0].find('/') == std::string::npos) {
    const std::string local = binDir() + "/" + s.argv[0];
    if (access(local.c_str(), X_OK) == 0) s.argv[0] = local;
  }
  specs_.push_back(s);
  group_.add(s.name, s.argv);
}

void Session::start() {
  if (!lease_dir_.empty() && !lease_) {
    try {
      lease_ = launch::CpuLease::acquire(lease_dir_);
    } catch (const LaunchError& e) {
      std::cerr << "session: running unpinned: " << e.what() << std::endl;
    }
    if (lease_) {
      unpinned_cpus_ = launch::allowedCpus();
      try {
        applyLease();  // the children started below inherit it
      } catch (const LaunchError& e) {
        std::cerr << "session: CPU lease: " << e.what() << " (running unpinned)" << std::endl;
      }
      next_rebalance_us_ = bus::monotonicUs() + kRebalanceUs;
    }
  }
  for (int i = 0; i < static_cast<int>(specs_.size()); ++i) {
    group_.start(i);
    if (!specs_[i].wait_health) continue;
    const int64_t deadline = bus::monotonicUs() + static_cast<int64_t>(health_timeout_s_ * 1e6);
    while (!healthy_.count(specs_[i].name)) {
      bus_.handleOnce(10);
      for (const auto& e : group_.poll()) throw SessionError(e.name + " ended while starting: " + e.status.describe());
      if (bus::monotonicUs() > deadline)
        throw SessionError(specs_[i].name + " did not report health within " + std::to_string(health_timeout_s_) +
                           " s");
    }
  }
}

bool Session::runUntil(const std::function<bool()>& done, double timeout_s, const std::string& until) {
  const int64_t deadline = bus::monotonicUs() + static_cast<int64_t>(timeout_s * 1e6);
  while (!done()) {
    if (bus::stopFlag()) throw SessionError("interrupted");
    bus_.handleOnce(5);
    for (const auto& e : group_.poll()) {
      if (e.name == until && e.status.success()) {
        while (bus_.handleOnce(0)) {
        }
        return true;
      }
      const bool allowed = specs_[e.index].may_exit && e.status.success();
      if (!allowed) throw SessionError(e.name + " ended unexpectedly: " + e.status.describe());
    }
    if (bus::monotonicUs() > deadline) return false;
    rebalance();
  }
  return true;
}

void Session::rebalance() {
  if (!lease_ || bus::monotonicUs() < next_rebalance_us_) return;
  next_rebalance_us_ = bus::monotonicUs() + kRebalanceUs;
  try {
    const bool moved = lease_->rebalance();
    if (moved && pinned_)
      launch::CpuLease::pinTree(0, lease_->cpu());
    else if (only_when_shared_)
      applyLease();
  } catch (const LaunchError& e) {
    std::cerr << "session: CPU lease: " << e.what() << std::endl;
  }
}

void Session::applyLease() {
  bool want = true;
  if (only_when_shared_) {
    int held = 0;
    for (const int n : lease_->counts()) held += n;
    want = held > 1;  // another lease than this one's
  }
  if (want == pinned_) return;
  if (want)
    launch::CpuLease::pinTree(0, lease_->cpu());
  else
    launch::CpuLease::unpinTree(0, unpinned_cpus_);
  pinned_ = want;
}

std::vector<launch::ExitEvent> Session::stop() {
  std::vector<launch::ExitEvent> ended = group_.stopAll();
  if (lease_) {
    lease_.reset();
    if (pinned_) launch::CpuLease::unpinTree(0, unpinned_cpus_);
    pinned_ = false;
  }
  return ended;
}

}  // namespace cocarry::session

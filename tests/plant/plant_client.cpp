#include "plant_client.hpp"

#include "cocarry/bus/cli.hpp"  // stopFlag

#include <unistd.h>
#include <wordexp.h>

#include <algorithm>
#include <climits>
#include <cstdarg>
#include <cstdio>
#include <iostream>

namespace cocarry::planttest {

std::string fmt(const char* f, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, f);
  vsnprintf(buf, sizeof(buf), f, ap);
  va_end(ap);
  return buf;
}

ChannelCounts countsOf(const health_t& h, const std::string& channel) {
  ChannelCounts c;
  for (size_t i = 0; i < h.channels.size(); ++i) {
    if (h.channels[i] != channel) continue;
    c.accepted = h.accepted[i];
    c.rejected_decode = h.rejected_decode[i];
    c.rejected_invalid = h.rejected_invalid[i];
    c.last_reject_reason = h.last_reject_reason[i];
  }
  return c;
}

std::string testUrl(const bus::BusOptions& opt) {
  // A large receive buffer (a local socket option: the plant's own URL need not have it) so that no state is lost
  // while this client is descheduled.
  return bus::withRecvBuffer(bus::resolveUrl(opt, nullptr), 4 << 20);
}

namespace {
bus::BusOptions withUrl(bus::BusOptions o) {
  o.url = testUrl(o);
  return o;
}
std::string selfDir() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) return ".";
  const std::string p(buf, static_cast<size_t>(n));
  return p.substr(0, p.find_last_of('/'));
}
}  // namespace

PlantClient::PlantClient(const bus::BusOptions& opt, const std::string& name, bool sim_channels)
    : bus_(withUrl(opt)),
      monitor_(bus_, name),
      name_(name),
      state_in_(bus_, monitor_, bus_.channels().state, bus::InboxOptions{100000, false},
                [this](const robot_state_t& m) { onState(m); }),
      fault_in_(bus_, monitor_, bus_.channels().fault, bus::InboxOptions{1000, false},
                [this](const fault_t& f) {
                  faults_.push_back({f, bus::monotonicUs(), states_.size()});
                }),
      health_in_(bus_, monitor_, bus_.channels().health, bus::InboxOptions{1000, false}, [this](const health_t& h) {
        if (h.pid != static_cast<int32_t>(getpid())) health_.push_back({h, bus::monotonicUs()});
      }) {
  if (sim_channels) {
    wrench_in_.emplace(bus_, monitor_, bus_.channels().wrench_estimate, bus::InboxOptions{100000, false},
                       [this](const wrench_estimate_t& w) {
                         wrenches_[w.state_seq] = w;
                         if (pending_ && w.state_seq >= pending_state_.seq - 1) releasePending(false);
                       });
    truth_in_.emplace(bus_, monitor_, bus_.channels().ground_truth, bus::InboxOptions{100000, false},
                      [this](const ground_truth_t& g) { truths_[g.state_seq] = g; });
  }
}

PlantClient::~PlantClient() {
  group_.stopAll();
}

int PlantClient::launch(const std::string& name, std::vector<std::string> argv) {
  if (!argv.empty() && argv[0].find('/') == std::string::npos) {
    const std::string local = selfDir() + "/" + argv[0];
    if (access(local.c_str(), X_OK) == 0) argv[0] = local;
  }
  last_launch_us_ = bus::monotonicUs();
  const int i = group_.add(name, argv);
  group_.start(i);
  return i;
}

int PlantClient::launchShell(const std::string& name, const std::string& command) {
  // Split like a shell (quotes, $VARS; no command substitution) and exec directly: the plant is our child and its
  // exit status is its own. A command that needs a real shell can be given as sh -c '...'.
  wordexp_t w{};
  const int rc = wordexp(command.c_str(), &w, WRDE_NOCMD | WRDE_SHOWERR);
  if (rc != 0)
    throw std::runtime_error("cannot parse the command line '" + command + "' (wordexp error " + std::to_string(rc) +
                             ")");
  std::vector<std::string> argv(w.we_wordv, w.we_wordv + w.we_wordc);
  wordfree(&w);
  if (argv.empty()) throw std::runtime_error("empty command line");
  return launch(name, argv);
}

bool PlantClient::waitHealth(const std::string& process, double timeout_s) {
  return waitUntil(
      [&] {
        for (const auto& h : health_)
          if (h.m.process == process && h.recv_us >= last_launch_us_) return true;
        return false;
      },
      timeout_s);
}

void PlantClient::onState(const robot_state_t& m) {
  states_.push_back({m, bus::monotonicUs()});
  if (!policy_) return;
  if (sync_timeout_s_ > 0 && wrench_in_ && !wrenches_.empty() && wrenches_.rbegin()->first < m.seq - 1) {
    pending_ = true;  // (a newer state replaces an older pending one: it is the one the plant waits for)
    pending_state_ = m;
    pending_since_us_ = bus::monotonicUs();
    return;
  }
  pending_ = false;
  respond(m);
}

void PlantClient::respond(const robot_state_t& m) {
  if (!policy_) return;
  if (const std::optional<Velocity> v = policy_(m)) answer(m, *v);
}

void PlantClient::releasePending(bool timed_out) {
  pending_ = false;
  if (timed_out) ++sync_timeouts_;
  respond(pending_state_);
}

void PlantClient::pump(int timeout_ms) {
  if (pending_) timeout_ms = std::min(timeout_ms, 1);
  bus_.handleOnce(timeout_ms);
  if (pending_ && bus::monotonicUs() - pending_since_us_ > static_cast<int64_t>(sync_timeout_s_ * 1e6))
    releasePending(true);
  for (const auto& e : group_.poll()) exits_.push_back(e.name + ": " + e.status.describe());
}

bool PlantClient::waitUntil(const std::function<bool()>& pred, double timeout_s) {
  const int64_t deadline = bus::monotonicUs() + static_cast<int64_t>(timeout_s * 1e6);
  while (!pred()) {
    if (bus::monotonicUs() > deadline || bus::stopFlag()) return false;
    pump(2);
  }
  return true;
}

void PlantClient::pumpFor(double seconds) {
  const int64_t end = bus::monotonicUs() + static_cast<int64_t>(seconds * 1e6);
  while (bus::monotonicUs() < end && !bus::stopFlag()) {
    const int64_t left_ms = (end - bus::monotonicUs()) / 1000;
    pump(static_cast<int>(std::max<int64_t>(0, std::min<int64_t>(left_ms, 5))));
  }
}

int64_t PlantClient::answer(const robot_state_t& s, const Velocity& v, int8_t mode) {
  robot_command_t c{};
  c.utime = s.utime;
  c.state_seq = s.seq;
  for (int i = 0; i < 11; ++i) c.v_ref[i] = v[static_cast<size_t>(i)];
  c.mode = mode;
  return sendCommand(c);
}

int64_t PlantClient::sendCommand(robot_command_t c) {
  c.seq = ++cmd_seq_;
  bus_.publish(ch().command, c);
  sent_[c.seq] = c;
  return c.seq;
}

void PlantClient::sendRaw(const std::string& channel, const std::vector<uint8_t>& bytes) {
  bus_.lcm().publish(channel, bytes.data(), static_cast<unsigned>(bytes.size()));
}

void PlantClient::sendSimControl(int8_t action, double payload_kg) {
  sim_control_t m{};
  m.utime = bus::wallTimeUs();
  m.seq = ++sim_control_seq_;
  m.action = action;
  m.payload_kg = payload_kg;
  bus_.publish(ch().sim_control, m);
}

bool Checks::check(const std::string& name, bool pass, const std::string& detail) {
  ++total_;
  if (!pass) ++failures_;
  std::cout << (pass ? "[PASS] " : "[FAIL] ") << name << ": " << detail << std::endl;
  return pass;
}

void Checks::info(const std::string& name, const std::string& detail) {
  std::cout << "[INFO] " << name << ": " << detail << std::endl;
}

int Checks::finish(const std::string& program) const {
  std::cout << program << ": " << (total_ - failures_) << " of " << total_ << " checks passed" << std::endl;
  return failures_ == 0 ? 0 : 1;
}

}  // namespace cocarry::planttest

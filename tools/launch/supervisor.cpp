#include "cocarry/tools/launch/supervisor.hpp"

#include <chrono>
#include <cmath>
#include <iomanip>
#include <sstream>
#include <thread>

#include "cocarry/util/parse.hpp"

namespace cocarry::launch {

int64_t steadyUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

namespace {
std::string joinCmd(const std::vector<std::string>& cmd) {
  std::string s;
  for (const auto& a : cmd) s += (s.empty() ? "" : " ") + a;
  return s;
}
std::string secs(double s) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(2) << s << " s";
  return o.str();
}
}  // namespace

Supervisor::Supervisor(std::vector<ProcSpec> specs, SupervisorOptions opt, SupervisorHooks hooks, std::ostream& log)
    : specs_(std::move(specs)),
      opt_(std::move(opt)),
      hooks_(std::move(hooks)),
      log_(log),
      group_(opt_.stop),
      state_(specs_.size(), State::Pending),
      started_us_(specs_.size(), 0),
      restart_at_us_(specs_.size(), 0),
      restarts_(specs_.size(), 0) {
  checkSpecs(specs_);
  if (!opt_.until.empty()) {
    bool found = false;
    for (const auto& s : specs_) found = found || s.name == opt_.until;
    if (!found) throw InputError("--until '" + opt_.until + "': no process of that name");
  }
  if (!hooks_.pump) hooks_.pump = [](double s) { std::this_thread::sleep_for(std::chrono::duration<double>(s)); };
  if (!hooks_.stop_requested) hooks_.stop_requested = [] { return 0; };
  for (const auto& s : specs_) {
    if (s.wait_health && !hooks_.health_seen)
      throw cocarry::InputError("process '" + s.name + "' waits for HEALTH but the launcher has no bus");
    group_.add(s.name, s.cmd);
  }
}

std::string Supervisor::seenNames() const {
  if (!hooks_.health_names) return {};
  std::string out;
  for (const auto& n : hooks_.health_names()) out += (out.empty() ? "" : ", ") + n;
  return "; HEALTH was seen from: " + (out.empty() ? std::string("nobody") : out);
}

bool Supervisor::settledBefore(size_t n) const {
  for (size_t i = 0; i < n; ++i)
    if (state_[i] != State::Up && state_[i] != State::Done) return false;
  return true;
}

bool Supervisor::spawn(size_t i, int& result) {
  const ProcSpec& s = specs_[i];
  try {
    group_.start(static_cast<int>(i));
  } catch (const LaunchError& e) {
    if (s.critical) {
      log_ << "cocarry-launch: FATAL: " << e.what() << std::endl;
      result = kExitFailure;
      return false;
    }
    log_ << "cocarry-launch: " << e.what() << " (not critical, continuing)" << std::endl;
    state_[i] = State::Done;
    return true;
  }
  started_us_[i] = steadyUs();
  state_[i] = s.wait_health ? State::Starting : State::Up;
  log_ << "cocarry-launch: started '" << s.name << "' (pid " << group_.pid(static_cast<int>(i))
       << "): " << joinCmd(s.cmd) << (s.wait_health ? "; waiting for its HEALTH" : "") << std::endl;
  return true;
}

int Supervisor::onExit(const ExitEvent& ev) {
  const size_t i = static_cast<size_t>(ev.index);
  const ProcSpec& s = specs_[i];
  if (s.restart == Restart::OnFailure && !ev.status.success()) {
    if (restarts_[i] < s.max_restarts) {
      const double delay = s.backoff_s * std::pow(2.0, restarts_[i]);
      ++restarts_[i];
      restart_at_us_[i] = steadyUs() + static_cast<int64_t>(delay * 1e6);
      state_[i] = State::Backoff;
      log_ << "cocarry-launch: '" << s.name << "' failed (" << ev.status.describe() << "); restarting in "
           << secs(delay) << " (restart " << restarts_[i] << " of " << s.max_restarts << ")" << std::endl;
      return -1;
    }
    log_ << "cocarry-launch: '" << s.name << "' failed (" << ev.status.describe() << ") after " << restarts_[i]
         << " restarts: giving up" << std::endl;
  }
  if (!opt_.until.empty() && s.name == opt_.until) {
    log_ << "cocarry-launch: '" << s.name << "' ended (" << ev.status.describe() << "); --until: stopping the rest"
         << std::endl;
    state_[i] = State::Done;
    return ev.status.shellCode();
  }
  state_[i] = State::Done;
  if (s.critical) {
    log_ << "cocarry-launch: FATAL: critical process '" << s.name << "' ended (" << ev.status.describe()
         << "); stopping everything" << std::endl;
    return kExitFailure;
  }
  log_ << "cocarry-launch: '" << s.name << "' ended (" << ev.status.describe() << "); not critical, continuing"
       << std::endl;
  return -1;
}

int Supervisor::run() {
  int result = -1;
  size_t next = 0;
  while (result < 0) {
    if (const int sig = hooks_.stop_requested()) {
      log_ << "cocarry-launch: received signal " << sig << ", stopping" << std::endl;
      result = 128 + sig;
      break;
    }
    if (next < specs_.size() && settledBefore(next)) {
      if (!spawn(next++, result)) break;
      continue;
    }
    hooks_.pump(opt_.poll_s);
    for (const auto& ev : group_.poll()) {
      const int r = onExit(ev);
      if (r >= 0 && result < 0) result = r;
    }
    if (result >= 0) break;
    const int64_t now = steadyUs();
    bool live = next < specs_.size();
    for (size_t i = 0; i < specs_.size() && result < 0; ++i) {
      const ProcSpec& s = specs_[i];
      if (state_[i] == State::Backoff && now >= restart_at_us_[i]) {
        if (!spawn(i, result)) break;
      } else if (state_[i] == State::Starting) {
        if (hooks_.health_seen(s.name, started_us_[i])) {
          state_[i] = State::Up;
          log_ << "cocarry-launch: '" << s.name << "' is up (HEALTH after " << secs((now - started_us_[i]) * 1e-6)
               << ")" << std::endl;
        } else if (now - started_us_[i] > static_cast<int64_t>(s.timeout_s * 1e6)) {
          if (s.critical) {
            log_ << "cocarry-launch: FATAL: '" << s.name << "' published no HEALTH (process == \"" << s.name
                 << "\") within " << secs(s.timeout_s) << " (timeout_s)" << seenNames() << std::endl;
            result = kExitFailure;
            break;
          }
          log_ << "cocarry-launch: '" << s.name << "' published no HEALTH within " << secs(s.timeout_s)
               << "; not critical, going on without it" << std::endl;
          state_[i] = State::Up;
        }
      }
      live = live || state_[i] == State::Starting || state_[i] == State::Up || state_[i] == State::Backoff;
    }
    if (result < 0 && !live) {
      log_ << "cocarry-launch: every process has ended" << std::endl;
      result = kExitOk;
    }
  }
  for (const auto& ev : group_.stopAll())
    log_ << "cocarry-launch: stopped '" << ev.name << "' (" << ev.status.describe() << ")" << std::endl;
  return result;
}

}  // namespace cocarry::launch

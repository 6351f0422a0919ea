// cocarry-plant-conformance: checks that a plant (the simulated one, or a hardware bridge) honours the plant
// contract of docs/plant-contract.md. It launches the plant with the given command line and acts as the
// controller-side client: subscribes STATE / FAULT / HEALTH, publishes COMMAND. Every check prints
// [PASS]/[FAIL] with its numbers; the exit status is 0 only if all pass.
//
//   cocarry-plant-conformance --plant-cmd "cocarry-plant --clock realtime" [--payload-check]
//
// Nothing here depends on which plant runs: the plant's clock mode is read from robot_state_t.plant_mode, its
// name from its HEALTH (the process that lists the COMMAND channel).
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <random>
#include <set>

#include "cocarry/bus/bus.hpp"
#include "cocarry/bus/cli.hpp"
#include "cocarry/model/arm_kinematics.hpp"
#include "plant_client.hpp"

using namespace cocarry;
using namespace cocarry::planttest;

namespace {

struct Options {
  std::string plant_cmd;
  double period_s = 1e-3;         // contract: 1 kHz
  double watchdog_s = 0.05;       // contract: 50 ms from receipt
  double wheel_stop_s = 0.06;     // contract: wheels stopped within 60 ms of the last command
  double drift_limit_m = 2e-3;    // contract: flange drift while holding
  int joint = 1;                  // arm joint (1..7) moved by the velocity check
  double velocity = 0.1;          // [rad/s]
  double move_s = 0.5;            // [s]
  double velocity_tol = 0.02;     // relative tolerance of the displacement (see docs/plant-contract.md)
  double wheel_rate = 0.2;        // [rad/s] wheel rate before the watchdog check (1.5 cm/s; a base braking at
                                  // bounded deceleration needs rate / decel on top of the watchdog, see the docs)
  double task_wheel_rate = 1.3;   // [rad/s] ~0.1 m/s, the task's platform speed: stop time extrapolated (info)
  double still_tol_rad = 1e-4;    // "does not move" [rad]
  double wheel_still_tol = 1e-6;  // "wheels stopped" [rad/s]
  double utime_tol_us = -1;       // allowed deviation of utime steps from the period (-1: 0 for simulated plants,
                                  // period/2 for PLANT_HARDWARE)
  double startup_s = 15;          // wall time allowed for the first STATE
  bool payload_check = false;     // simulation only: attach a payload via SIM_CONTROL and check tau_measured
  double payload_kg = 1.0;
  // Static torques against the model's gravity torques, per joint: |tau_measured - tau_model| <= torque_tol |tau_model|
  // + torque_floor. What may legitimately differ: the constraint solver's residual (platform notes: 50 PGS
  // iterations hold the Gen3 within 3e-4 N m of the exact gravity torques; the default dantzig solve is exact,
  // measured 2e-5 N m) and the settling left after 0.3 s (the mean over 0.1 s of held states). So 1e-3 N m, about
  // 3x the PGS residual, and nothing relative: the model and the plant read the same URDF. (It was 2 % + 0.05 N m:
  // 0.62 N m at joint 2 with 1 kg, which passed a payload 8 % too heavy.) A mass error of 1 % at 1 kg moves joint 2 by
  // 0.01 * 9.81 * 0.64 = 0.06 N m, 60x this bound.
  double torque_tol = 0.0;
  double torque_floor = 1e-3;  // [N m]
  std::string urdf = defaultUrdfPath();
};

constexpr int kArm0 = 4;  // index of arm joint 1 in the 11 inputs

double maxAbsDiff(const robot_state_t& a, const robot_state_t& b, bool arm_only = false) {
  double m = 0;
  for (int i = arm_only ? kArm0 : 0; i < 11; ++i) m = std::max(m, std::abs(a.q[i] - b.q[i]));
  return m;
}
Eigen::Vector3d eePos(const robot_state_t& s) {
  return {s.ee_pose_task[0], s.ee_pose_task[1], s.ee_pose_task[2]};
}

class Conformance {
 public:
  Conformance(const Options& o, const bus::BusOptions& b) : opt_(o), cl_(b, "cocarry-plant-conformance", false) {
    period_us_ = static_cast<int64_t>(std::llround(opt_.period_s * 1e6));
  }

  int run() {
    if (!start()) return finish();
    startGuard();
    firstCommand();
    futureCommand();
    velocityFollow();
    watchdog();
    resume();
    malformed();
    if (opt_.payload_check) payloadCheck();
    global();
    shutdown();
    return finish();
  }

 private:
  // ------------------------------------------------------------------------------------------------------------
  bool start() {
    plant_ = cl_.launchShell("plant", opt_.plant_cmd);
    const int64_t t0 = bus::monotonicUs();
    const bool got = cl_.waitUntil([&] { return cl_.hasState() || !cl_.exits().empty(); }, opt_.startup_s);
    if (!C_.check("state_arrives", got && cl_.hasState(),
                  got && cl_.hasState()
                      ? fmt("first STATE %.3f s after launch (seq %lld)", (bus::monotonicUs() - t0) * 1e-6,
                            static_cast<long long>(cl_.states()[0].m.seq))
                      : "no STATE within " + std::to_string(opt_.startup_s) + " s" +
                            (cl_.exits().empty() ? "" : " (" + cl_.exits()[0] + ")")))
      return false;
    const int8_t mode = cl_.states()[0].m.plant_mode;
    lockstep_ = mode == robot_state_t::PLANT_LOCKSTEP;
    hardware_ = mode == robot_state_t::PLANT_HARDWARE;
    C_.check("plant_mode_known",
             mode == robot_state_t::PLANT_LOCKSTEP || mode == robot_state_t::PLANT_REALTIME || hardware_,
             fmt("plant_mode %d (%s)", mode,
                 lockstep_   ? "lockstep"
                 : hardware_ ? "hardware"
                             : "real time"));
    if (opt_.utime_tol_us < 0) opt_.utime_tol_us = hardware_ ? 0.5 * static_cast<double>(period_us_) : 0.0;
    // The plant's name: the process whose HEALTH lists the COMMAND channel.
    // HEALTH comes once a second; 10 s (ten periods) is reached only by a plant that does not publish it.
    cl_.waitUntil([&] { return !plantName().empty(); }, 10.0);
    C_.check("health_names_plant", !plantName().empty(),
             plantName().empty() ? "no HEALTH listing " + cl_.ch().command + " within 10 s"
                                 : "HEALTH from '" + plantName() + "' lists " + cl_.ch().command);
    return true;
  }

  std::string plantName() const {
    for (const auto& h : cl_.health())
      if (countsOf(h.m, cl_.ch().command).accepted >= 0) return h.m.process;
    return "";
  }
  int faultCount(int32_t code, bool active, int64_t from_us, int64_t to_us, std::string* reason = nullptr) const {
    int n = 0;
    for (const auto& f : cl_.faults()) {
      if (f.m.code != code || f.m.active != active || f.recv_us < from_us || f.recv_us > to_us) continue;
      if (!plantName().empty() && f.m.source != plantName()) continue;
      ++n;
      if (reason) *reason = f.m.reason;
    }
    return n;
  }
  size_t indexOfSeq(int64_t seq) const {
    const auto& s = cl_.states();
    for (size_t i = s.size(); i-- > 0;)
      if (s[i].m.seq == seq) return i;
    return s.size();
  }
  /// Sim time span covered by states received so far.
  int64_t latestUtime() const { return cl_.latest().utime; }
  bool waitSim(int64_t utime, double wall_s) {
    return cl_.waitUntil([&] { return latestUtime() >= utime; }, wall_s);
  }
  void answerZero() {
    cl_.setPolicy([](const robot_state_t&) { return Velocity{}; });
  }

  // ------------------------------------------------------------------------------------------------------------
  void startGuard() {
    // No command for a while: in lockstep longer than two lockstep timeouts of the simulated plant (0.5 s); in real
    // time less than the 1 s after which a plant without any command raises command_timeout.
    const double window = lockstep_ ? 1.2 : 0.35;
    cl_.pumpFor(window);
    const auto& s = cl_.states();
    const size_t n = s.size();
    double dq = 0, dqd = 0;
    bool no_cmd = true, utime_still = true;
    for (size_t i = 0; i < n; ++i) {
      dq = std::max(dq, maxAbsDiff(s[i].m, s[0].m));
      for (int j = 0; j < 11; ++j) dqd = std::max(dqd, std::abs(s[i].m.qd[j]));
      no_cmd = no_cmd && s[i].m.last_command_seq == -1;
      utime_still = utime_still && s[i].m.utime == s[0].m.utime;
    }
    C_.check("start_guard_no_motion", dq <= opt_.still_tol_rad && no_cmd,
             fmt("%zu states in %.2f s without a command: max |q - q_first| %.2e rad (limit %.0e), max |qd| %.2e "
                 "rad/s, last_command_seq %s",
                 n, window, dq, opt_.still_tol_rad, dqd, no_cmd ? "-1 throughout" : "CHANGED"));
    if (lockstep_) {
      const int to = faultCount(fault_t::REASON_LOCKSTEP_TIMEOUT, true, 0, INT64_MAX);
      C_.check("start_guard_lockstep_waits", utime_still && to == 0,
               fmt("lockstep plant before the first command: utime %s (first %lld us, last %lld us), "
                   "%d lockstep_timeout faults (the initial state is re-offered, never stepped past)",
                   utime_still ? "constant" : "ADVANCED", static_cast<long long>(s[0].m.utime),
                   static_cast<long long>(s[n - 1].m.utime), to));
    }
  }

  void firstCommand() {
    const int64_t first = cl_.nextCommandSeq();
    const size_t from = cl_.states().size();
    cl_.answer(cl_.latest(), Velocity{});
    answerZero();
    // A bound for the failing case only (a plant that never applies it): 10 s, 200 watchdog periods.
    const bool ok = cl_.waitUntil([&] { return cl_.latest().last_command_seq >= first; }, 10.0);
    size_t i = indexOfSeq(cl_.latest().seq);
    for (size_t k = from; k < cl_.states().size(); ++k)
      if (cl_.states()[k].m.last_command_seq >= first) {
        i = k;
        break;
      }
    C_.check("first_command_applied", ok,
             ok ? fmt("state seq %lld reports last_command_seq %lld (%zu states after the answer)",
                      static_cast<long long>(cl_.states()[i].m.seq),
                      static_cast<long long>(cl_.states()[i].m.last_command_seq), i - from + 1)
                : "no state reports the first command within 10 s");
    waitSim(latestUtime() + 200000, 5.0);
  }

  void futureCommand() {
    std::set<int64_t> future;
    const size_t from = cl_.states().size();
    const robot_state_t before = cl_.latest();
    auto sendFuture = [&](const robot_state_t& s) {
      robot_command_t c{};
      c.utime = s.utime;
      c.state_seq = s.seq + 1000000;  // a state the plant has not published
      c.v_ref[kArm0 + opt_.joint - 1] = 0.5;
      c.v_ref[0] = c.v_ref[1] = c.v_ref[2] = c.v_ref[3] = 2.0;
      future.insert(cl_.sendCommand(c));
    };
    cl_.setPolicy([&](const robot_state_t& s) -> std::optional<Velocity> {
      sendFuture(s);
      return std::nullopt;
    });
    cl_.pumpFor(0.02);  // in lockstep the plant waits; in real time it keeps applying the last valid command
    answerZero();
    cl_.answer(cl_.latest(), Velocity{});
    waitSim(latestUtime() + 100000, 5.0);
    const auto& s = cl_.states();
    bool applied = false, held = false;
    double dq = 0;
    for (size_t k = from; k < s.size(); ++k) {
      applied = applied || future.count(s[k].m.last_command_seq) > 0;
      held = held || s[k].m.holding;
      dq = std::max(dq, maxAbsDiff(s[k].m, before));
    }
    // (Holding is reported, not judged: a client descheduled for 50 ms on a loaded host legitimately trips the
    // watchdog of a real-time plant.)
    C_.check("future_command_ignored", !applied && dq <= opt_.still_tol_rad,
             fmt("%zu commands naming a future state (v 0.5 rad/s joint %d, wheels 2 rad/s) over 20 ms: %s, "
                 "max |dq| %.2e rad, holding %s",
                 future.size(), opt_.joint, applied ? "APPLIED" : "never applied", dq, held ? "YES" : "no"));
  }

  void velocityFollow() {
    const int j = kArm0 + opt_.joint - 1;
    const int64_t t0 = latestUtime() + 5 * period_us_;
    const int64_t t1 = t0 + static_cast<int64_t>(std::llround(opt_.move_s * 1e6));
    wait_ns_at_move_ = runQueueWaitNs();
    std::set<int64_t> vel;
    cl_.setPolicy([&, j](const robot_state_t& s) -> std::optional<Velocity> {
      Velocity v{};
      if (s.utime >= t0 && s.utime < t1) {
        v[static_cast<size_t>(j)] = opt_.velocity;
        vel.insert(cl_.nextCommandSeq());
      }
      return v;
    });
    const size_t from = cl_.states().size();
    const bool done = waitSim(t1 + 250000, 20.0);
    answerZero();
    if (!C_.check("velocity_run", done, done ? "ran 0.75 s of plant time" : "plant time did not advance")) return;
    const auto& s = cl_.states();
    size_t i0 = s.size(), i1 = s.size() - 1;
    for (size_t k = from; k < s.size(); ++k)
      if (s[k].m.utime >= t0) {
        i0 = k;
        break;
      }
    int n_applied = 0;
    double qd_sum = 0, other = 0;
    int qd_n = 0;
    for (size_t k = i0 + 1; k <= i1; ++k) {
      n_applied += vel.count(s[k].m.last_command_seq) > 0;
      const int64_t u = s[k].m.utime;
      if (u >= t0 + (t1 - t0) / 5 && u <= t1 - (t1 - t0) / 5) {
        qd_sum += s[k].m.qd[j];
        ++qd_n;
      }
    }
    for (int a = kArm0; a < 11; ++a)
      if (a != j) other = std::max(other, std::abs(s[i1].m.q[a] - s[i0].m.q[a]));
    const double dq = s[i1].m.q[j] - s[i0].m.q[j];
    const double nominal = opt_.velocity * opt_.move_s;
    const double by_count = opt_.velocity * opt_.period_s * n_applied;
    const double qd_mean = qd_n ? qd_sum / qd_n : 0;
    C_.check(
        "velocity_follow_displacement", std::abs(dq - nominal) <= opt_.velocity_tol * nominal,
        fmt("joint %d at %.3f rad/s for %.3f s: dq %.6f rad vs v*T %.6f rad, error %.3f %% (limit %.1f %%)", opt_.joint,
            opt_.velocity, opt_.move_s, dq, nominal, 100 * (dq - nominal) / nominal, 100 * opt_.velocity_tol));
    C_.check("velocity_follow_applied", std::abs(dq - by_count) <= 0.005 * nominal,
             fmt("%d steps report a velocity command (last_command_seq), %zu sent: v*dt*n %.6f rad, error %.4f %% "
                 "(limit 0.5 %%)",
                 n_applied, vel.size(), by_count, 100 * (dq - by_count) / nominal));
    C_.check("velocity_follow_rate", std::abs(qd_mean - opt_.velocity) <= opt_.velocity_tol * opt_.velocity,
             fmt("mean qd over the middle 60 %% of the move %.5f rad/s (%d samples), error %.3f %%", qd_mean, qd_n,
                 100 * (qd_mean - opt_.velocity) / opt_.velocity));
    C_.check("velocity_other_joints_still", other <= 1e-3,
             fmt("largest displacement of the other arm joints %.2e rad (limit 1e-3)", other));
    const double wall = (s[i1].recv_us - s[from].recv_us) * 1e-6;
    const double sim = (s[i1].m.utime - s[from].m.utime) * 1e-6;
    if (lockstep_) {
      C_.info("lockstep_rate", fmt("%.3f s of plant time in %.3f s wall: %.1fx real time (this client answering "
                                   "at once)",
                                   sim, wall, sim / wall));
    } else {
      // Pacing, measured so that a busy machine cannot fake or hide it. offset = receipt time - plant time of each
      // state: a plant paced by the wall clock keeps it constant; this client's own delays (descheduled, a backlog
      // in the socket) only ever add to it. So the smallest offset of the first and of the last quarter of the move
      // are the plant's own pacing, free of the client's delays: a plant running ahead of the wall clock makes the
      // later one smaller. Limit: 2 periods (the plant stamps a tick when it wakes, up to one period late, and the
      // least-delayed receipt in each quarter may still carry one period of delivery jitter) over the 0.5 s; a plant
      // 1 % fast is 5 ms ahead by then. Behind the wall clock the plant may fall only by what the host took from it:
      // the plant process's run-queue wait (/proc/PID/schedstat, time it was ready to run and could not) over the
      // same span, plus the same 2 periods; a plant that sleeps too long per tick falls behind without waiting.
      const size_t q = (i1 - i0) / 4;
      auto minOffset = [&](size_t a, size_t b) {
        int64_t m = INT64_MAX;
        for (size_t k = a; k <= b; ++k) m = std::min(m, s[k].recv_us - s[k].m.utime);
        return m;
      };
      const double drift_ms = q > 0 ? (minOffset(i1 - q, i1) - minOffset(i0, i0 + q)) * 1e-3 : 0.0;
      const double span_s = (s[i1].m.utime - s[i0].m.utime) * 1e-6;
      const double waited_ms = (runQueueWaitNs() - wait_ns_at_move_) * 1e-6;
      const double tol_ms = 2 * opt_.period_s * 1e3;
      const bool waited_known = wait_ns_at_move_ >= 0;
      C_.check("realtime_pacing",
               q > 0 && drift_ms >= -tol_ms && (waited_known ? drift_ms <= waited_ms + tol_ms : drift_ms <= tol_ms),
               fmt("over %.3f s of plant time the plant fell %.2f ms behind the wall clock (client delays removed; "
                   "negative: ahead), limit -%.0f ms .. the plant's run-queue wait %.2f ms + %.0f ms%s; %.3f s of "
                   "plant time in %.3f s wall as received (ratio %.4f, information)",
                   span_s, drift_ms, tol_ms, waited_known ? waited_ms : 0.0, tol_ms,
                   waited_known ? "" : " (run-queue wait unknown: no /proc/PID/schedstat)", sim, wall, sim / wall));
    }
  }

  void watchdog() {
    const int j = kArm0 + opt_.joint - 1;
    const int64_t tw = latestUtime() + 5 * period_us_;
    const int64_t t_stop = tw + 100000;
    int64_t last_cmd = -1, last_state = -1;
    cl_.setPolicy([&, j](const robot_state_t& s) -> std::optional<Velocity> {
      if (s.utime >= t_stop) return std::nullopt;  // stop sending: the watchdog must take over
      Velocity v{};
      for (int w = 0; w < 4; ++w) v[static_cast<size_t>(w)] = opt_.wheel_rate;
      v[static_cast<size_t>(j)] = s.utime >= tw ? opt_.velocity : 0.0;
      last_cmd = cl_.nextCommandSeq();
      last_state = s.seq;
      return v;
    });
    phase_start_us_ = bus::monotonicUs();
    const size_t from = cl_.states().size();
    const bool stopped = waitSim(t_stop, 20.0);
    const int64_t stop_wall = bus::monotonicUs();
    // Hold observed for 0.35 s of plant time (in lockstep: lockstep_timeout of wall, then real time).
    const bool observed = stopped && waitSim(t_stop + 350000, 5.0);
    const int64_t end_wall = bus::monotonicUs();
    cl_.setPolicy(nullptr);
    if (!C_.check("watchdog_run", observed,
                  observed ? fmt("commands stopped after state seq %lld (command seq %lld); hold observed for "
                                 "%.2f s wall",
                                 static_cast<long long>(last_state), static_cast<long long>(last_cmd),
                                 (end_wall - stop_wall) * 1e-6)
                           : "the plant stopped publishing STATE after the commands stopped")) {
      return;
    }
    const auto& s = cl_.states();
    const size_t i_last = indexOfSeq(last_state);
    size_t i_applied = s.size(), i_hold = s.size(), i_wheels = s.size();
    for (size_t k = std::max(from, i_last); k < s.size(); ++k) {
      if (i_applied == s.size() && s[k].m.last_command_seq == last_cmd) i_applied = k;
      if (i_hold == s.size() && k > i_last && s[k].m.holding) i_hold = k;
      bool still = true;
      for (int w = 0; w < 4; ++w) still = still && std::abs(s[k].m.qd[w]) <= opt_.wheel_still_tol;
      if (i_wheels == s.size() && k > i_last && still) i_wheels = k;
    }
    const double dt_us = static_cast<double>(period_us_);
    if (C_.check("watchdog_last_command_applied", i_applied < s.size(),
                 i_applied < s.size() ? fmt("state seq %lld reports it", static_cast<long long>(s[i_applied].m.seq))
                                      : "no state reports the last command")) {
      // Limit: watchdog + one period. A plant on the wall clock stamps the receipt when it wakes for a tick; a
      // wake-up late by up to one period moves the hold by one state, so real-time plants get one period more.
      // A real-time plant that fell behind the wall clock (an overloaded host) catches up with back-to-back steps:
      // its watchdog (wall time) then spans more plant time; the wall time between the two states, as this
      // client received them, is then the measure.
      const double limit = opt_.watchdog_s * 1e6 + dt_us * (lockstep_ ? 1 : 2);
      if (i_hold < s.size()) {
        const double lat = static_cast<double>(s[i_hold].m.utime - s[i_applied].m.utime);
        const double lat_wall = static_cast<double>(s[i_hold].recv_us - s[i_applied].recv_us);
        const bool ok = lat <= limit + 0.5 || (!lockstep_ && lat_wall <= limit);
        C_.check("watchdog_holds", ok,
                 fmt("holding from state seq %lld, %.1f ms of plant time (%.1f ms wall) after the last command was "
                     "applied (limit watchdog %.0f ms + %s = %.0f ms); %.1f ms after the state it answered",
                     static_cast<long long>(s[i_hold].m.seq), lat * 1e-3, lat_wall * 1e-3, opt_.watchdog_s * 1e3,
                     lockstep_ ? "one period" : "one period + one period of wake-up jitter", limit * 1e-3,
                     (s[i_hold].m.utime - s[i_last].m.utime) * 1e-3));
      } else {
        C_.check("watchdog_holds", false, "no state reports holding");
      }
    }
    if (i_hold < s.size()) {
      bool sustained = true;
      double drift = 0, pose_drift = 0;
      const Eigen::Vector3d p0 = eePos(s[i_hold].m);
      for (size_t k = i_hold; k < s.size(); ++k) {
        sustained = sustained && s[k].m.holding;
        drift = std::max(drift, (eePos(s[k].m) - p0).norm());
        for (int a = 0; a < 2; ++a)
          pose_drift = std::max(pose_drift, std::abs(s[k].m.platform_pose[a] - s[i_hold].m.platform_pose[a]));
      }
      C_.check("watchdog_hold_sustained", sustained,
               fmt("%zu states while holding, holding %s", s.size() - i_hold, sustained ? "throughout" : "DROPPED"));
      C_.check(
          "watchdog_flange_drift", drift < opt_.drift_limit_m,
          fmt("flange (ee_pose_task) drift while holding %.4f mm over %.0f ms (limit %.1f mm); platform %.4f mm",
              drift * 1e3, (s.back().m.utime - s[i_hold].m.utime) * 1e-3, opt_.drift_limit_m * 1e3, pose_drift * 1e3));
    }
    if (i_wheels < s.size()) {
      bool stay = true;
      for (size_t k = i_wheels; k < s.size(); ++k)
        for (int w = 0; w < 4; ++w) stay = stay && std::abs(s[k].m.qd[w]) <= opt_.wheel_still_tol;
      const double t = (s[i_wheels].m.utime - s[i_last].m.utime) * 1e-6;
      const double t_wall = (s[i_wheels].recv_us - s[i_last].recv_us) * 1e-6;  // see watchdog_holds
      C_.check("watchdog_wheels_stop", (t <= opt_.wheel_stop_s || (!lockstep_ && t_wall <= opt_.wheel_stop_s)) && stay,
               fmt("wheels (commanded %.2f rad/s) at rest %.1f ms of plant time (%.1f ms wall) after the last "
                   "answered state (limit %.0f ms), %s",
                   opt_.wheel_rate, t * 1e3, t_wall * 1e3, opt_.wheel_stop_s * 1e3,
                   stay ? "and stay at rest" : "but MOVE again"));
      // Braking: when it starts and how hard, to extrapolate the stop time to the task's platform speed.
      size_t i_brake = i_wheels;
      double decel = 0;
      for (size_t k = i_last + 1; k <= i_wheels; ++k) {
        double dw = 0, w_prev = 0;
        for (int w = 0; w < 4; ++w) {
          dw = std::max(dw, std::abs(s[k].m.qd[w] - s[k - 1].m.qd[w]));
          w_prev = std::max(w_prev, std::abs(s[k - 1].m.qd[w]));
        }
        const double dtk = (s[k].m.utime - s[k - 1].m.utime) * 1e-6;
        if (dw > 1e-9 && i_brake == i_wheels) i_brake = k - 1;
        if (dtk > 0) decel = std::max(decel, dw / dtk);
      }
      const double t_brake = (s[i_brake].m.utime - s[i_last].m.utime) * 1e-6;
      C_.info("watchdog_wheel_braking",
              fmt("braking from %.3f ms after the last answered state at up to %.1f rad/s^2: from %.2f rad/s (about "
                  "%.2f m/s) this plant would be at rest %.1f ms after the last answered state",
                  t_brake * 1e3, decel, opt_.task_wheel_rate, opt_.task_wheel_rate * 0.076,
                  decel > 0 ? (t_brake + opt_.task_wheel_rate / decel) * 1e3 : t * 1e3));
    } else {
      C_.check("watchdog_wheels_stop", false, "wheels never reported at rest");
    }
    std::string reason;
    const int n_to = faultCount(fault_t::REASON_COMMAND_TIMEOUT, true, phase_start_us_, INT64_MAX, &reason);
    C_.check("watchdog_fault_once", n_to == 1 && reason == "command_timeout",
             fmt("%d FAULT raise(s) with code %d (REASON_COMMAND_TIMEOUT), reason '%s' (want exactly one, "
                 "'command_timeout')",
                 n_to, fault_t::REASON_COMMAND_TIMEOUT, reason.c_str()));
    if (lockstep_) {
      std::string r2;
      const int n_ls = faultCount(fault_t::REASON_LOCKSTEP_TIMEOUT, true, phase_start_us_, INT64_MAX, &r2);
      // The stall: the gap in STATE arrivals after the last answered state.
      int64_t gap = 0;
      for (size_t k = i_last + 1; k < s.size(); ++k) gap = std::max(gap, s[k].recv_us - s[k - 1].recv_us);
      C_.check("watchdog_lockstep_timeout", n_ls == 1 && r2 == "lockstep_timeout",
               fmt("%d FAULT raise(s) 'lockstep_timeout' (want one); the plant waited %.1f ms of wall time for the "
                   "answer, then free-ran at real time holding",
                   n_ls, gap * 1e-3));
    }
    // STATE keeps coming while holding (in lockstep after the timeout: at real time), one per period of plant time:
    // counted on the plant's clock (a count per wall-clock window measured the host's load, not the plant). The
    // 0.35 s of plant time observed above must be there state by state: seq +1 and utime + one period each.
    size_t i_from = std::max(from, i_last) + 1, n_cont = 0, n_bad = 0;
    for (size_t k = i_from; k < s.size(); ++k) {
      ++n_cont;
      if (s[k].m.seq != s[k - 1].m.seq + 1 ||
          std::abs(static_cast<double>(s[k].m.utime - s[k - 1].m.utime - period_us_)) > opt_.utime_tol_us)
        ++n_bad;
    }
    const double cont_s = i_from < s.size() ? (s.back().m.utime - s[i_from - 1].m.utime) * 1e-6 : 0.0;
    C_.check("watchdog_states_continue", cont_s >= 0.35 && n_bad == 0,
             fmt("%zu states over %.3f s of plant time after the last answered state (want >= 0.35 s), %zu not one "
                 "period and one seq after the previous (want 0); %.2f s of wall time",
                 n_cont, cont_s, n_bad, (end_wall - stop_wall) * 1e-6));
  }

  void resume() {
    const int64_t t_res = bus::monotonicUs();
    const int64_t first = cl_.nextCommandSeq();
    const size_t from = cl_.states().size();
    answerZero();
    cl_.answer(cl_.latest(), Velocity{});
    auto resumed = [&] {
      bool state_ok = false;
      for (size_t k = from; k < cl_.states().size() && !state_ok; ++k)
        state_ok = !cl_.states()[k].m.holding && cl_.states()[k].m.last_command_seq >= first;
      const bool fault_ok = faultCount(fault_t::REASON_COMMAND_TIMEOUT, false, t_res, INT64_MAX) >= 1;
      const bool ls_ok = !lockstep_ || faultCount(fault_t::REASON_LOCKSTEP_TIMEOUT, false, t_res, INT64_MAX) >= 1;
      return state_ok && fault_ok && ls_ok;
    };
    cl_.waitUntil(resumed, 10.0);  // failing case only: a plant that does not resume (200 watchdog periods)
    const auto& s = cl_.states();
    size_t i_free = s.size();
    for (size_t k = from; k < s.size(); ++k)
      if (!s[k].m.holding && s[k].m.last_command_seq >= first) {
        i_free = k;
        break;
      }
    C_.check("resume_clears_hold", i_free < s.size(),
             i_free < s.size() ? fmt("holding false from state seq %lld, %zu states after the first fresh command",
                                     static_cast<long long>(s[i_free].m.seq), i_free - from + 1)
                               : "still holding 10 s after commands resumed");
    const int cleared = faultCount(fault_t::REASON_COMMAND_TIMEOUT, false, t_res, INT64_MAX);
    C_.check("resume_clears_fault", cleared == 1,
             fmt("%d FAULT clear(s) (active=false) of command_timeout after resuming (want one)", cleared));
    if (lockstep_) {
      const int ls = faultCount(fault_t::REASON_LOCKSTEP_TIMEOUT, false, t_res, INT64_MAX);
      waitSim(latestUtime() + 50000, 2.0);
      // Back in lockstep: without answers the plant waits again (for less than its lockstep timeout).
      cl_.setPolicy(nullptr);
      const size_t n0 = cl_.states().size();
      cl_.pumpFor(0.03);
      const size_t extra = cl_.states().size() - n0;
      answerZero();
      cl_.answer(cl_.latest(), Velocity{});
      C_.check("resume_lockstep", ls == 1 && extra <= 1,
               fmt("lockstep_timeout cleared %d time(s); unanswered for 30 ms the plant then published %zu more "
                   "state(s) (it waits again)",
                   ls, extra));
    }
    waitSim(latestUtime() + 50000, 2.0);
  }

  void malformed() {
    // A fresh plant HEALTH as the baseline.
    const int64_t t_base = bus::monotonicUs();
    auto plantHealthAfter = [&](int64_t t) -> const health_t* {
      for (auto it = cl_.health().rbegin(); it != cl_.health().rend(); ++it)
        if (it->recv_us > t && it->m.process == plantName()) return &it->m;
      return nullptr;
    };
    cl_.waitUntil([&] { return plantHealthAfter(t_base) != nullptr; }, 10.0);  // 1 Hz; ten periods
    const health_t* h0p = plantHealthAfter(t_base);
    if (!C_.check("health_periodic", h0p != nullptr, h0p ? "plant HEALTH arrives" : "no plant HEALTH in 10 s")) return;
    const ChannelCounts c0 = countsOf(*h0p, cl_.ch().command);
    std::mt19937 rng(42);
    robot_command_t good{};
    good.state_seq = 0;
    const std::vector<uint8_t> enc = bus::encode(good);
    std::set<int64_t> bad_seqs;
    int n_decode = 0, n_invalid = 0;
    cl_.setPolicy(nullptr);
    const size_t from = cl_.states().size();
    const robot_state_t before = cl_.latest();
    for (int round = 0; round < 2; ++round) {
      for (int kind = 0; kind < 8; ++kind) {
        const robot_state_t L = cl_.latest();
        switch (kind) {
          case 0: {  // random bytes
            std::vector<uint8_t> b(333);
            for (auto& x : b) x = static_cast<uint8_t>(rng());
            cl_.sendRaw(cl_.ch().command, b);
            ++n_decode;
            break;
          }
          case 1: {  // random bytes of exactly a command's size (wrong type hash)
            std::vector<uint8_t> b(enc.size());
            for (auto& x : b) x = static_cast<uint8_t>(rng());
            cl_.sendRaw(cl_.ch().command, b);
            ++n_decode;
            break;
          }
          case 2: {  // truncated
            std::vector<uint8_t> b(enc.begin(), enc.begin() + static_cast<long>(enc.size() / 2));
            cl_.sendRaw(cl_.ch().command, b);
            ++n_decode;
            break;
          }
          case 3: {  // one trailing byte
            std::vector<uint8_t> b = enc;
            b.push_back(0);
            cl_.sendRaw(cl_.ch().command, b);
            ++n_decode;
            break;
          }
          case 4:  // empty
            cl_.sendRaw(cl_.ch().command, {});
            ++n_decode;
            break;
          default: {  // decodes, but invalid: NaN / inf velocity, unknown mode
            robot_command_t c{};
            c.utime = L.utime;
            c.state_seq = L.seq;
            for (double& v : c.v_ref) v = 0.3;
            if (kind == 5) c.v_ref[kArm0 + opt_.joint - 1] = std::nan("");
            if (kind == 6) c.v_ref[1] = std::numeric_limits<double>::infinity();
            if (kind == 7) c.mode = 42;
            bad_seqs.insert(cl_.sendCommand(c));
            ++n_invalid;
          }
        }
        // Let the plant take the bad message alone (its command queue holds one message), then answer.
        cl_.waitUntil([&] { return cl_.latest().seq > L.seq + 1; }, 0.003);
        const int64_t ok = cl_.answer(cl_.latest(), Velocity{});
        answerZero();  // keep the loop fed until the answer is applied
        cl_.waitUntil([&] { return cl_.latest().last_command_seq >= ok; }, 0.5);
        cl_.setPolicy(nullptr);
      }
    }
    answerZero();
    cl_.answer(cl_.latest(), Velocity{});
    const int64_t t_end = bus::monotonicUs();
    cl_.waitUntil([&] { return plantHealthAfter(t_end + 20000) != nullptr; }, 10.0);
    const health_t* h1p = plantHealthAfter(t_end + 20000);
    bool applied = false, held = false;
    double dq = 0;
    for (size_t k = from; k < cl_.states().size(); ++k) {
      applied = applied || bad_seqs.count(cl_.states()[k].m.last_command_seq) > 0;
      held = held || cl_.states()[k].m.holding;
      dq = std::max(dq, maxAbsDiff(cl_.states()[k].m, before));
    }
    C_.check("malformed_not_applied", !applied && dq <= opt_.still_tol_rad,
             fmt("%d undecodable + %d invalid commands (v 0.3 rad/s): %s, holding %s, max |dq| %.2e rad", n_decode,
                 n_invalid, applied ? "APPLIED" : "none applied", held ? "YES" : "no", dq));
    const bool alive = cl_.running(plant_) && h1p != nullptr;
    C_.check("malformed_plant_survives", alive,
             fmt("plant process %s, HEALTH %s after the malformed commands, STATE still arriving (%zu states since)",
                 cl_.running(plant_) ? "running" : "GONE", h1p ? "arrives" : "MISSING", cl_.states().size() - from));
    if (h1p) {
      const ChannelCounts c1 = countsOf(*h1p, cl_.ch().command);
      const int64_t dd = c1.rejected_decode - c0.rejected_decode, di = c1.rejected_invalid - c0.rejected_invalid;
      // Exact for the undecodable ones; the invalid count may also hold answers of this client the plant refused
      // as stale (older than the watchdog period: this client was descheduled on a loaded host).
      C_.check("malformed_rejected_counted", dd == n_decode && di >= n_invalid,
               fmt("HEALTH COMMAND counts: rejected_decode +%lld (sent %d), rejected_invalid +%lld (sent %d%s), "
                   "last reason '%s'",
                   static_cast<long long>(dd), n_decode, static_cast<long long>(di), n_invalid,
                   di > n_invalid ? "; the excess: other refused commands" : "", c1.last_reject_reason.c_str()));
    }
  }

  void payloadCheck() {
    const RobotModel model = RobotModel::load(opt_.urdf);
    const ArmKinematics arm(model);
    answerZero();
    auto measure = [&](double mass, const char* name) {
      waitSim(latestUtime() + 300000, 10.0);  // settle
      const size_t from = cl_.states().size();
      waitSim(latestUtime() + 100000, 10.0);
      Vector7d tau = Vector7d::Zero(), q = Vector7d::Zero();
      const auto& s = cl_.states();
      const double n = static_cast<double>(s.size() - from);
      for (size_t k = from; k < s.size(); ++k)
        for (int i = 0; i < 7; ++i) {
          tau[i] += s[k].m.tau_measured[i] / n;
          q[i] += s[k].m.q[kArm0 + i] / n;
        }
      GravityOptions g;
      g.include_tool = true;
      g.payload_kg = mass;
      const Vector7d ref = arm.gravityTorques(q, g);
      bool ok = true;
      std::string per;
      for (int i = 0; i < 7; ++i) {
        const double err = tau[i] - ref[i];
        ok = ok && std::abs(err) <= opt_.torque_tol * std::abs(ref[i]) + opt_.torque_floor;
        per += fmt(" j%d %.5f/%.5f", i + 1, tau[i], ref[i]);
      }
      C_.check(name, ok,
               fmt("payload %.2f kg, measured/model gravity torque [N m]:%s (limit %.2g %% + %.1e N m)", mass,
                   per.c_str(), 100 * opt_.torque_tol, opt_.torque_floor));
    };
    measure(0.0, "static_torques_no_payload");
    cl_.sendSimControl(sim_control_t::ACTION_ATTACH_PAYLOAD, opt_.payload_kg);
    measure(opt_.payload_kg, "static_torques_payload");
    cl_.sendSimControl(sim_control_t::ACTION_ATTACH_PAYLOAD, 0.0);
    waitSim(latestUtime() + 50000, 5.0);
  }

  void global() {
    const auto& s = cl_.states();
    long gaps = 0, bad_dt = 0;
    int64_t worst_dt = 0;
    for (size_t k = 1; k < s.size(); ++k) {
      if (s[k].m.seq != s[k - 1].m.seq + 1) ++gaps;
      const int64_t d = s[k].m.utime - s[k - 1].m.utime;
      const bool before_cmd = s[k].m.last_command_seq < 0;
      const bool ok = std::abs(static_cast<double>(d - period_us_)) <= opt_.utime_tol_us || (before_cmd && d == 0);
      if (!ok) {
        ++bad_dt;
        if (std::abs(d - period_us_) > std::abs(worst_dt - period_us_)) worst_dt = d;
      }
    }
    C_.check("state_seq_increments_by_one", gaps == 0,
             fmt("%zu states (seq %lld..%lld), %ld steps not +1", s.size(), static_cast<long long>(s.front().m.seq),
                 static_cast<long long>(s.back().m.seq), gaps));
    C_.check("state_utime_period", bad_dt == 0,
             fmt("utime steps equal to the period %lld us (+- %.0f us; 0 allowed before the first command): %ld "
                 "exceptions%s",
                 static_cast<long long>(period_us_), opt_.utime_tol_us, bad_dt,
                 bad_dt ? fmt(", worst %lld us", static_cast<long long>(worst_dt)).c_str() : ""));
    const auto& st = cl_.stateStats();
    double qn = 0;
    bool limits = true;
    for (const auto& r : s) {
      const double n = std::sqrt(r.m.ee_pose_task[3] * r.m.ee_pose_task[3] + r.m.ee_pose_task[4] * r.m.ee_pose_task[4] +
                                 r.m.ee_pose_task[5] * r.m.ee_pose_task[5] + r.m.ee_pose_task[6] * r.m.ee_pose_task[6]);
      qn = std::max(qn, std::abs(n - 1));
      for (double l : r.m.tau_limit) limits = limits && l > 0;
    }
    C_.check("state_fields_valid", st.rejected_decode == 0 && st.rejected_invalid == 0 && limits && qn < 1e-6,
             fmt("guarded decode: %lld accepted, %lld undecodable, %lld invalid (non-finite / tau_limit <= 0)%s; "
                 "ee quaternion norm error %.1e",
                 static_cast<long long>(st.accepted), static_cast<long long>(st.rejected_decode),
                 static_cast<long long>(st.rejected_invalid),
                 st.last_reject_reason.empty() ? "" : (", last: " + st.last_reject_reason).c_str(), qn));
  }

  void shutdown() {
    cl_.setPolicy(nullptr);
    const launch::ExitStatus e = cl_.stop(plant_);
    C_.check("plant_stops_cleanly", e.success(), "on SIGINT the plant ended with " + e.describe());
  }

  int finish() {
    for (const auto& e : cl_.exits()) C_.info("process_exit", e);
    return C_.finish("cocarry-plant-conformance");
  }

  Options opt_;
  PlantClient cl_;
  Checks C_;
  int plant_ = -1;
  int64_t period_us_ = 1000;
  bool lockstep_ = false, hardware_ = false;
  int64_t phase_start_us_ = 0;
  int64_t wait_ns_at_move_ = -1;

  /// The plant process's total run-queue wait [ns] (second field of /proc/PID/schedstat; PID from its HEALTH), or -1.
  int64_t runQueueWaitNs() const {
    int32_t pid = -1;
    for (const auto& h : cl_.health())
      if (h.m.process == plantName()) pid = h.m.pid;
    if (pid <= 0) return -1;
    std::ifstream f("/proc/" + std::to_string(pid) + "/schedstat");
    long long run = 0, wait = -1;
    if (!(f >> run >> wait)) return -1;
    return wait;
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cocarry-plant-conformance: checks a plant against the plant contract (docs/plant-contract.md)"};
  Options o;
  bus::BusOptions b;
  bus::addBusOptions(app, b);
  app.add_option("--plant-cmd", o.plant_cmd, "shell command line that starts the plant")->required();
  app.add_flag("--payload-check", o.payload_check, "simulation only: attach a payload via SIM_CONTROL, check torques");
  app.add_option("--payload-kg", o.payload_kg, "payload of --payload-check [kg]");
  app.add_option("--period-s", o.period_s, "contract STATE period [s]");
  app.add_option("--watchdog-s", o.watchdog_s, "contract watchdog [s]");
  app.add_option("--joint", o.joint, "arm joint moved by the velocity check (1..7)")->check(CLI::Range(1, 7));
  app.add_option("--velocity", o.velocity, "velocity of the velocity check [rad/s]");
  app.add_option("--velocity-tol", o.velocity_tol, "relative tolerance of the velocity check");
  app.add_option("--wheel-rate", o.wheel_rate, "wheel rate before the watchdog check [rad/s]");
  app.add_option("--wheel-stop-s", o.wheel_stop_s, "wheels at rest within this time of the last answer [s]");
  app.add_option("--still-tol-rad", o.still_tol_rad, "joint displacement treated as no motion [rad]");
  app.add_option("--wheel-still-tol", o.wheel_still_tol, "wheel rate treated as stopped [rad/s]");
  app.add_option("--utime-tol-us", o.utime_tol_us, "allowed utime step deviation [us] (-1: by plant mode)");
  app.add_option("--startup-s", o.startup_s, "wall time allowed for the first STATE [s]");
  app.add_option("--urdf", o.urdf, "robot model for the torque check");
  CLI11_PARSE(app, argc, argv);
  try {
    bus::installStopSignals();
    Conformance c(o, b);
    return c.run();
  } catch (const std::exception& e) {
    std::cerr << "cocarry-plant-conformance: " << e.what() << std::endl;
    return 2;
  }
}

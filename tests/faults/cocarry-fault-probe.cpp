// cocarry-fault-probe: watches a running cocarry system during a fault test, optionally drives its task, and checks
// what it saw. It subscribes through the same guarded Inboxes as the processes (with deep queues and a sequence check
// that rejects replays), so the junk of cocarry-junk never reaches its figures.
//
// What it measures:
//  - flange speed: |ee_pose_task(n) - ee_pose_task(n-1)| / (utime(n) - utime(n-1)) over consecutive STATEs (seq+1);
//  - holds: each time STATE.holding rises, the plant-clock time since the state that first applied the last command
//    (latency: how long the robot kept moving on its last valid command) and the flange drift from that state over
//    the whole hold (drift);
//  - command steps: per controller instance (a restart starts a new one), the change of v_ref between consecutive
//    commands, of the first command of an instance against zero (the plant held while it was away), and of the first
//    command answering a holding state against zero; and, at the plant, the change of the velocity it APPLIED between
//    consecutive states (STATE.last_command_seq names the command; a holding state applies zero), allowed one rate
//    limit per command tick in between. A change to an all-zero command (a stop) is not a step. Reported as the ratio
//    |dv| / (max accel * dt * ticks): <= 1 means no step;
//  - FAULT raises and clears; HEALTH per process (pid changes = restarts, rejection counts per channel);
//  - GROUND_TRUTH object_attached; TASK_STATUS mode, faulted flag, model versions.
//
// Task driver (--drive): publishes CONTROLLER_MODE at --drive-hz (so a restarted controller picks the task up again):
//  track between the flange position at the first STATE (A) and A + --track-offset (B), switching every
//  --track-period-s of plant time (the target of the elapsed period must have been reached: "arrivals"); or a fixed
//  mode (admittance, reconfigure, idle). --drive-schedule "track@0,admittance@14" switches at those probe times [s].
//
// --pid-dir DIR writes DIR/<process>.pid whenever a process's HEALTH shows a new pid (for kill -9 / SIGSTOP).
// Ends after --duration-s, when --stop-file exists, or on SIGINT/SIGTERM; prints a summary; exit 1 if a check fails.
#include <sys/stat.h>

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include "cocarry/bus/cli.hpp"
#include "cocarry/bus/health.hpp"
#include "cocarry/bus/inbox.hpp"
#include "cocarry/util/parse.hpp"
#include "fault_messages.hpp"

using namespace cocarry;

namespace {

struct HoldEpisode {
  double start_probe_s = 0;  // probe clock
  double latency_ms = -1;    // plant clock, from the first application of the last command to the hold
  double drift_m = 0;        // max flange distance from its position when the last command was first applied
  double duration_s = 0;     // plant clock
  int64_t last_cmd = -1;
  bool open = true;
};

struct FaultEvent {
  double t = 0;
  std::string source, reason, detail;
  bool active = false;
  int64_t commands_before = 0;  // COMMANDs received before this FAULT (the bus keeps one sender's order)
};

// One received COMMAND, for the checks that hold for every command after an event (--expect-zero-command).
struct CmdSeen {
  int64_t seq = -1;
  bool zero = false;
  int8_t mode = 0;
};

struct ProcInfo {
  std::vector<int32_t> pids;
  int64_t last_us = 0;
  std::map<int32_t, health_t> last_by_pid;  // latest HEALTH of each pid (counts restart with the process)
};

struct CmdRecord {
  int64_t seq = -1;
  std::array<double, 11> v{};
  int64_t zero_before = -1;  // seq of the latest all-zero command at or before this one (instance start - 1 if none)
};

bool allZero(const double (&v)[11]) {
  for (double x : v)
    if (x != 0.0) return false;
  return true;
}

struct Limits {
  double arm = 5.0 * 1e-3, wheel = 40.0 * 1e-3;  // max accel * dt per tick [rad/s]
  double stop_factor = 3.0;                      // stops brake this many times harder (controller stop_accel_factor)
};

class Probe {
 public:
  struct Opts {
    std::string pid_dir;
    std::string drive;     // "", track, admittance, reconfigure, idle
    std::string schedule;  // "track@0,admittance@14"
    std::vector<double> track_offset{0.0, 0.0, 0.1};
    double track_speed = 0.1, track_period_s = 3.0, drive_hz = 20.0;
    bool nullspace = true;
    bool schedule_on_plant_clock = false;  // --drive-schedule times are plant time (STATE utime) [s]
    int dump_states = 0;
    double log_speed_above = -1;
    Limits lim;
  };

  Probe(bus::Bus& bus, bus::ProcessMonitor& mon, const Opts& o)
      : bus_(bus),
        mon_(mon),
        o_(o),
        t0_us_(bus::monotonicUs()),
        state_(bus, mon, bus.channels().state, deep(), [this](const robot_state_t& m) { onState(m); }),
        cmd_(bus, mon, bus.channels().command, deep(), [this](const robot_command_t& m) { onCommand(m); }),
        fault_(bus, mon, bus.channels().fault, deep(false), [this](const fault_t& m) { onFault(m); }),
        health_(bus, mon, bus.channels().health, deep(false), [this](const health_t& m) { onHealth(m); }),
        truth_(bus, mon, bus.channels().ground_truth, deep(false), [this](const ground_truth_t& m) { onTruth(m); }),
        status_(bus, mon, bus.channels().task_status, deep(false),
                [this](const task_status_t& m) { status_last_ = m; }) {
    parseSchedule();
  }

  double now() const { return (bus::monotonicUs() - t0_us_) * 1e-6; }
  /// Plant time: the latest STATE's utime [s] (-1 before the first STATE).
  double plantNow() const { return state_.has() ? state_.latest().utime * 1e-6 : -1.0; }

  void drive() {
    if (schedule_.empty() || !have_a_) return;
    const double t = now();
    if (t - last_drive_s_ < 1.0 / o_.drive_hz) return;
    last_drive_s_ = t;
    std::string mode = schedule_.front().second;
    const double t_sched = o_.schedule_on_plant_clock ? plantNow() : t;
    for (const auto& [at, m] : schedule_)
      if (t_sched >= at) mode = m;
    controller_mode_t cm{};
    cm.utime = bus::wallTimeUs();
    cm.seq = ++mode_seq_;
    cm.nullspace = o_.nullspace;
    cm.max_speed = o_.track_speed;
    if (mode == "track") {
      cm.mode = robot_command_t::MODE_TRACK;
      // Targets switch on the plant clock, so the task's timing is the same whatever the lockstep speed.
      const double t_plant = state_.has() ? state_.latest().utime * 1e-6 : 0.0;
      const int64_t idx = static_cast<int64_t>(std::floor(t_plant / o_.track_period_s));
      const bool to_b = idx % 2 == 0;
      Eigen::Vector3d target = a_;
      for (int i = 0; i < 3; ++i) target[i] += to_b ? o_.track_offset[static_cast<size_t>(i)] : 0.0;
      if (idx != period_idx_) {
        // The previous target should have been reached by now (the task progresses).
        if (period_idx_ >= 0 && state_.has()) {
          const robot_state_t& m = state_.latest();
          const double d = (Eigen::Vector3d(m.ee_pose_task[0], m.ee_pose_task[1], m.ee_pose_task[2]) - target_).norm();
          (d < 0.005 ? arrivals : misses)++;
          std::cout << std::fixed << std::setprecision(3) << "probe: t=" << t << " track target "
                    << (d < 0.005 ? "reached" : "MISSED") << " (" << d * 1e3 << " mm away)" << std::endl;
        }
        period_idx_ = idx;
        target_ = target;
      }
      for (int i = 0; i < 3; ++i) cm.x_target[i] = target[i];
    } else if (mode == "admittance") {
      cm.mode = robot_command_t::MODE_ADMITTANCE;
    } else if (mode == "reconfigure") {
      cm.mode = robot_command_t::MODE_RECONFIGURE;
    } else {
      cm.mode = robot_command_t::MODE_IDLE;
    }
    // As an operator: a latched safe stop is acknowledged with IDLE (the controller refuses any other mode until
    // then), reported, and the task resumed by the next request.
    if (status_last_.faulted && !acknowledged_stop_) {
      cm.mode = robot_command_t::MODE_IDLE;
      ++safe_stops_acknowledged;
      std::cout << std::fixed << std::setprecision(3) << "probe: t=" << t
                << " safe stop latched by the controller: acknowledged with IDLE" << std::endl;
    }
    acknowledged_stop_ = status_last_.faulted;
    bus_.publish(bus_.channels().controller_mode, cm);
  }

  // ---- results ----
  int arrivals = 0, misses = 0, safe_stops_acknowledged = 0;
  int64_t states = 0, state_pairs = 0, plant_instances = 0, commands = 0, cmd_instances = 0;
  double max_speed = 0, max_speed_t = 0, max_displacement = 0, last_displacement = 0;
  double max_sink = 0, max_sink_speed = 0;  // largest fall below the first state's height [m], downward speed [m/s]
  double max_cmd_ratio_arm = 0, max_cmd_ratio_wheel = 0, max_applied_ratio_arm = 0, max_applied_ratio_wheel = 0;
  std::string worst_step;
  std::vector<HoldEpisode> holds;
  std::vector<FaultEvent> faults;
  std::vector<CmdSeen> cmd_log;  // every COMMAND, in the order received
  std::map<std::string, ProcInfo> procs;
  bool truth_seen = false, attached_last = false, ever_detached_after_attach = false, ever_attached = false;
  task_status_t status_last_{};
  bool acknowledged_stop_ = false;
  bool have_status() const { return status_.has(); }
  const robot_state_t* lastState() const { return state_.has() ? &state_.latest() : nullptr; }
  const robot_command_t* lastCommand() const { return cmd_.has() ? &cmd_.latest() : nullptr; }

 private:
  static bus::InboxOptions deep(bool seq = true) {
    bus::InboxOptions o;
    o.queue_capacity = 100000;
    o.require_increasing_seq = seq;
    o.seq_reset_silence_us = 200000;  // a restarted process's stream is accepted after 0.2 s without messages
    return o;
  }

  void parseSchedule() {
    if (!o_.schedule.empty()) {
      std::stringstream ss(o_.schedule);
      std::string item;
      while (std::getline(ss, item, ',')) {
        const auto at = item.find('@');
        if (at == std::string::npos) throw InputError("--drive-schedule: expected MODE@SECONDS, got '" + item + "'");
        schedule_.emplace_back(parseDouble(item.substr(at + 1), "--drive-schedule time"), item.substr(0, at));
      }
    } else if (!o_.drive.empty()) {
      schedule_.emplace_back(0.0, o_.drive);
    }
    for (const auto& s : schedule_)
      if (s.second != "track" && s.second != "admittance" && s.second != "reconfigure" && s.second != "idle")
        throw InputError("unknown drive mode '" + s.second + "'");
  }

  void onState(const robot_state_t& m) {
    ++states;
    const Eigen::Vector3d p(m.ee_pose_task[0], m.ee_pose_task[1], m.ee_pose_task[2]);
    if (!have_a_) {
      a_ = p;
      have_a_ = true;
    }
    const bool consecutive = have_prev_ && m.seq == prev_.seq + 1;
    if (have_prev_ && m.seq > prev_.seq) {
      max_displacement = std::max(max_displacement, (p - p_first_).norm());
      last_displacement = (p - p_first_).norm();
      max_sink = std::max(max_sink, p_first_.z() - p.z());
    }
    if (!have_prev_ || m.seq <= prev_.seq) {
      p_first_ = p;
      ++plant_instances;  // first state, or a restarted plant
      // The new plant numbers its states from 0 again: entries of the old one must not answer for them (a command
      // whose state the probe had not seen yet matched the old plant's holding state of the same seq and was
      // reported as a velocity step, ratio 8.4, in one CI run).
      holding_by_seq_.fill({-1, false});
      closeHold();
      first_applied_seq_ = -2;
      dumped_ = 0;
    }
    if (dumped_ < o_.dump_states) {
      ++dumped_;
      std::cout << "probe: state seq=" << m.seq << " utime=" << m.utime << " holding=" << int(m.holding)
                << " last_cmd=" << m.last_command_seq << " ee=" << m.ee_pose_task[0] << "," << m.ee_pose_task[1] << ","
                << m.ee_pose_task[2] << " tau=";
      for (int i = 0; i < 7; ++i) std::cout << (i ? "," : "") << m.tau_measured[i] << (m.saturated[i] ? "!" : "");
      std::cout << std::endl;
    }
    if (consecutive) {
      ++state_pairs;
      const double dt = (m.utime - prev_.utime) * 1e-6;
      const Eigen::Vector3d pp(prev_.ee_pose_task[0], prev_.ee_pose_task[1], prev_.ee_pose_task[2]);
      if (dt > 0) {
        const double v = (p - pp).norm() / dt;
        if (o_.log_speed_above > 0 && v > o_.log_speed_above)
          std::cout << std::fixed << std::setprecision(4) << "probe: t=" << now() << " state " << m.seq << " utime "
                    << m.utime << " speed " << v << " m/s holding " << int(m.holding) << " last_cmd "
                    << m.last_command_seq << std::endl;
        max_sink_speed = std::max(max_sink_speed, (pp.z() - p.z()) / dt);
        if (v > max_speed) {
          max_speed = v;
          max_speed_t = now();
        }
      }
      appliedStep(m);
    }
    // Where and when the last applied command was first applied.
    if (m.last_command_seq != first_applied_seq_) {
      first_applied_seq_ = m.last_command_seq;
      first_applied_utime_ = m.utime;
      first_applied_p_ = p;
    }
    // Hold episodes.
    if (m.holding && !(consecutive && prev_.holding)) {
      closeHold();
      HoldEpisode h;
      h.start_probe_s = now();
      h.last_cmd = m.last_command_seq;
      h.latency_ms = m.last_command_seq >= 0 ? (m.utime - first_applied_utime_) * 1e-3 : -1;
      hold_start_utime_ = m.utime;
      hold_cmd_base_ = last_cmd_.seq;
      hold_p0_ = first_applied_p_;
      holds.push_back(h);
    }
    if (!holds.empty() && holds.back().open) {
      HoldEpisode& h = holds.back();
      if (m.holding) {
        if (h.last_cmd >= 0) h.drift_m = std::max(h.drift_m, (p - hold_p0_).norm());
        h.duration_s = (m.utime - hold_start_utime_) * 1e-6;
      } else {
        h.open = false;
      }
    }
    prev_ = m;
    have_prev_ = true;
    holding_by_seq_[m.seq % kRing] = {m.seq, m.holding != 0};
  }

  void closeHold() {
    if (!holds.empty()) holds.back().open = false;
  }

  void ratio(const std::array<double, 11>& a, const std::array<double, 11>& b, double ticks, bool applied,
             const std::string& what) {
    for (int i = 0; i < 11; ++i) {
      // A change towards zero (same sign, smaller magnitude) is a stop, which may brake stop_factor times harder.
      const double na = a[static_cast<size_t>(i)], nb = b[static_cast<size_t>(i)];
      const bool braking = na * nb >= 0 && std::abs(na) <= std::abs(nb);
      const double lim =
          (i < 4 ? o_.lim.wheel : o_.lim.arm) * std::max(1.0, ticks) * (braking ? o_.lim.stop_factor : 1.0);
      const double r = std::abs(a[static_cast<size_t>(i)] - b[static_cast<size_t>(i)]) / lim;
      double& worst = applied ? (i < 4 ? max_applied_ratio_wheel : max_applied_ratio_arm)
                              : (i < 4 ? max_cmd_ratio_wheel : max_cmd_ratio_arm);
      if (r > worst) {
        worst = r;
        if (r > 1.0 + 1e-6) {
          std::ostringstream os;
          os << what << " input " << i << " |dv| " << std::abs(a[static_cast<size_t>(i)] - b[static_cast<size_t>(i)])
             << " rad/s over " << std::max(1.0, ticks) << " tick(s) at t=" << std::fixed << std::setprecision(3)
             << now() << " s";
          worst_step = os.str();
        }
      }
    }
  }

  // Applied velocity at the plant: the command named by last_command_seq, or zero while holding.
  bool applied(const robot_state_t& s, CmdRecord& out) const {
    if (s.holding) {
      out = CmdRecord{};
      return true;
    }
    const CmdRecord& c = cmds_[static_cast<size_t>(s.last_command_seq % kRing)];
    if (s.last_command_seq < 0 || c.seq != s.last_command_seq) return false;
    out = c;
    return true;
  }

  void appliedStep(const robot_state_t& m) {
    CmdRecord now_c, prev_c;
    if (!applied(m, now_c) || !applied(prev_, prev_c)) return;
    bool stop = true;
    for (double x : now_c.v) stop = stop && x == 0.0;
    if (stop || now_c.seq == prev_c.seq) return;  // a stop, or the same command applied again
    static const std::array<double, 11> zero{};
    if (prev_c.seq < 0 || now_c.zero_before > prev_c.seq) {
      // From rest: the plant held, or a stop command came in between (even if the plant skipped it): the commands
      // may ramp up from zero since that stop, or since the hold began, whichever is later.
      int64_t base = now_c.zero_before;
      if (prev_c.seq < 0 && hold_cmd_base_ < now_c.seq) base = std::max(base, hold_cmd_base_);
      ratio(now_c.v, zero, static_cast<double>(now_c.seq - base), true,
            "applied from rest (state " + std::to_string(m.seq) + ")");
    } else if (now_c.seq > prev_c.seq) {
      ratio(now_c.v, prev_c.v, static_cast<double>(now_c.seq - prev_c.seq), true,
            "applied (state " + std::to_string(m.seq) + ")");
    }  // else: commands of another controller instance
  }

  void onCommand(const robot_command_t& m) {
    ++commands;
    cmd_log.push_back(CmdSeen{m.seq, allZero(m.v_ref), m.mode});
    const bool new_instance = last_cmd_.seq < 0 || m.seq <= last_cmd_.seq;
    if (new_instance) {
      ++cmd_instances;
      for (auto& c : cmds_) c.seq = -1;
      hold_cmd_base_ = -1;
      last_zero_seq_ = m.seq - 1;
    }
    CmdRecord r;
    r.seq = m.seq;
    for (int i = 0; i < 11; ++i) r.v[static_cast<size_t>(i)] = m.v_ref[i];
    if (allZero(m.v_ref)) last_zero_seq_ = m.seq;
    r.zero_before = last_zero_seq_;
    const auto& hs = holding_by_seq_[static_cast<size_t>(m.state_seq % kRing)];
    const bool answers_holding = hs.first == m.state_seq && hs.second;
    if (!allZero(m.v_ref)) {
      static const std::array<double, 11> zero{};
      if (new_instance)
        ratio(r.v, zero, 1, false, "first command of a controller instance (seq " + std::to_string(m.seq) + ")");
      else if (answers_holding && !last_answered_holding_)
        ratio(r.v, zero, 1, false, "first command answering a holding state (seq " + std::to_string(m.seq) + ")");
      else if (m.seq == last_cmd_.seq + 1)
        ratio(r.v, last_cmd_.v, 1, false, "command seq " + std::to_string(m.seq));
    }
    last_answered_holding_ = answers_holding;
    cmds_[static_cast<size_t>(m.seq % kRing)] = r;
    last_cmd_ = r;
  }

  void onFault(const fault_t& f) {
    faults.push_back(FaultEvent{now(), f.source, f.reason, f.detail, f.active != 0, commands});
    std::cout << std::fixed << std::setprecision(3) << "probe: t=" << now() << " FAULT " << f.source << " " << f.reason
              << (f.active ? " raised: " : " cleared: ") << f.detail << std::endl;
  }

  void onHealth(const health_t& h) {
    ProcInfo& p = procs[h.process];
    p.last_us = bus::monotonicUs();
    if (p.pids.empty() || p.pids.back() != h.pid) {
      if (std::find(p.pids.begin(), p.pids.end(), h.pid) == p.pids.end()) {
        p.pids.push_back(h.pid);
        if (!p.pids.empty())
          std::cout << std::fixed << std::setprecision(3) << "probe: t=" << now() << " HEALTH " << h.process << " pid "
                    << h.pid << (p.pids.size() > 1 ? " (restarted)" : "") << std::endl;
        if (!o_.pid_dir.empty()) {
          const std::string path = o_.pid_dir + "/" + h.process + ".pid";
          {
            std::ofstream f(path + ".tmp");
            f << h.pid << "\n";
          }
          std::rename((path + ".tmp").c_str(), path.c_str());
        }
      }
    }
    p.last_by_pid[h.pid] = h;
  }

  void onTruth(const ground_truth_t& g) {
    truth_seen = true;
    if (g.object_attached) ever_attached = true;
    if (ever_attached && !g.object_attached) ever_detached_after_attach = true;
    attached_last = g.object_attached != 0;
  }

  static constexpr int64_t kRing = 8192;
  bus::Bus& bus_;
  bus::ProcessMonitor& mon_;
  Opts o_;
  int64_t t0_us_;
  bus::Inbox<robot_state_t> state_;
  bus::Inbox<robot_command_t> cmd_;
  bus::Inbox<fault_t> fault_;
  bus::Inbox<health_t> health_;
  bus::Inbox<ground_truth_t> truth_;
  bus::Inbox<task_status_t> status_;
  std::vector<std::pair<double, std::string>> schedule_;
  double last_drive_s_ = -1;
  int64_t mode_seq_ = 0;
  int64_t period_idx_ = -1;
  Eigen::Vector3d target_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_ = Eigen::Vector3d::Zero();
  bool have_a_ = false;
  robot_state_t prev_{};
  bool have_prev_ = false;
  int64_t first_applied_seq_ = -2, first_applied_utime_ = 0, hold_start_utime_ = 0;
  Eigen::Vector3d first_applied_p_ = Eigen::Vector3d::Zero(), hold_p0_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_first_ = Eigen::Vector3d::Zero();
  std::array<std::pair<int64_t, bool>, kRing> holding_by_seq_{};
  std::array<CmdRecord, kRing> cmds_{};
  CmdRecord last_cmd_;
  int64_t last_zero_seq_ = -1;
  int64_t hold_cmd_base_ = -1;
  int dumped_ = 0;  // latest command seq when the current hold began
  bool last_answered_holding_ = false;
};

// Counts every channel on the bus (raw, not decoded): which robots' traffic is there.
struct Census {
  std::map<std::string, int64_t> counts;
  void onRaw(const lcm::ReceiveBuffer*, const std::string& channel) { ++counts[channel]; }
};

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep)) out.push_back(item);
  return out;
}

bool fileExists(const std::string& p) {
  struct stat st {};
  return !p.empty() && stat(p.c_str(), &st) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cocarry-fault-probe: watches (and drives) a cocarry system under faults, then checks what it saw"};
  bus::BusOptions bus_opt;
  Probe::Opts po;
  double duration_s = 10, alive_window_s = 10;
  std::string stop_file;
  std::vector<std::string> expect_fault, expect_cleared, forbid_fault, expect_alive, expect_restart, min_rejected;
  std::vector<std::string> only_prefixes;
  bool census_on = false;
  double max_speed = -1, max_hold_latency_ms = -1, max_hold_drift_m = -1;
  int min_holds = -1, min_states = 0, min_arrivals = -1;
  bool check_steps = false, expect_attached = false, expect_faulted = false, expect_zero_command = false;
  double max_arm_accel = 5.0, max_wheel_accel = 40.0, dt = 1e-3;
  bus::addBusOptions(app, bus_opt);
  app.add_option("--duration-s", duration_s, "watch this long [s]")->capture_default_str();
  app.add_option("--stop-file", stop_file, "end as soon as this file exists");
  double until_plant_s = -1;
  std::string clock_file;
  app.add_option("--until-plant-s", until_plant_s,
                 "end when plant time (STATE utime) reaches this [s]; --duration-s is then a wall-clock cap, and "
                 "not reaching it is a failure");
  app.add_flag("--schedule-plant-clock", po.schedule_on_plant_clock, "--drive-schedule times are plant time");
  app.add_option("--clock-file", clock_file,
                 "write the plant time [s] to this file every 10 ms of wall time (for scripts that act on plant "
                 "time: lib.sh at_plant)");
  app.add_option("--pid-dir", po.pid_dir, "write <process>.pid files here from HEALTH");
  app.add_option("--drive", po.drive, "drive the task: track, admittance, reconfigure, idle");
  app.add_option("--drive-schedule", po.schedule, "MODE@SECONDS,... (e.g. track@0,admittance@14)");
  app.add_option("--track-offset", po.track_offset, "track: B - A [m]")->expected(3)->delimiter(',');
  app.add_option("--track-speed", po.track_speed, "track speed [m/s]")->capture_default_str();
  app.add_option("--track-period-s", po.track_period_s, "track: switch target every [s]")->capture_default_str();
  app.add_option("--dump-states", po.dump_states, "print the first N states of each plant instance");
  app.add_option("--drive-hz", po.drive_hz, "CONTROLLER_MODE rate [Hz]")->capture_default_str();
  app.add_option("--max-arm-accel", max_arm_accel, "controller's arm rate limit [rad/s^2]")->capture_default_str();
  app.add_option("--max-wheel-accel", max_wheel_accel, "controller's wheel rate limit [rad/s^2]")
      ->capture_default_str();
  app.add_option("--dt", dt, "control period [s]")->capture_default_str();
  app.add_option("--stop-accel-factor", po.lim.stop_factor, "controller's stop_accel_factor (stops brake harder)")
      ->capture_default_str();
  app.add_option("--log-speed-above", po.log_speed_above, "print every state pair faster than this [m/s]");
  // checks
  app.add_option("--expect-fault", expect_fault, "SOURCE:REASON raised at least once");
  app.add_option("--expect-cleared", expect_cleared, "SOURCE:REASON raised and later cleared (not active at the end)");
  app.add_option("--forbid-fault", forbid_fault, "SOURCE:REASON never raised (SOURCE may be *)");
  app.add_option("--expect-alive", expect_alive, "process published HEALTH in the last --alive-window-s");
  app.add_option("--alive-window-s", alive_window_s,
                 "--expect-alive: wait this long after the watch for a HEALTH of each process [s]")
      ->capture_default_str();
  app.add_option("--expect-restart", expect_restart, "process seen with more than one pid");
  app.add_option("--min-rejected", min_rejected,
                 "PROCESS:CHANNEL:N: the process counted >= N rejected messages on CHANNEL (without prefix; * = all)");
  app.add_option("--max-speed", max_speed, "flange speed limit [m/s]");
  app.add_flag("--census", census_on, "count every channel on the bus (raw) and print the table");
  app.add_option("--only-prefixes", only_prefixes, "with --census: every channel seen starts with one of these")
      ->delimiter(',');
  app.add_option("--max-hold-latency-ms", max_hold_latency_ms, "plant-clock time from last command to hold [ms]");
  app.add_option("--max-hold-drift-m", max_hold_drift_m, "flange drift during a hold [m]");
  app.add_option("--min-holds", min_holds, "at least this many hold episodes after a command");
  app.add_option("--min-states", min_states, "at least this many valid STATEs");
  app.add_option("--min-arrivals", min_arrivals, "track: at least this many targets reached (within 5 mm)");
  app.add_flag("--check-steps", check_steps, "no step in commanded or applied velocity (ratio <= 1)");
  app.add_flag("--expect-attached", expect_attached, "GROUND_TRUTH object_attached true at the end, never dropped");
  app.add_flag("--expect-faulted", expect_faulted, "TASK_STATUS faulted (safe stop) at the end");
  app.add_flag("--expect-zero-command", expect_zero_command,
               "every COMMAND from the first --expect-fault raise on (the controller publishes the stopping command "
               "before its FAULT) is all zero and in mode SAFE_STOP, and at least --min-zero-commands of them came");
  int min_zero_commands = 100;
  app.add_option("--min-zero-commands", min_zero_commands,
                 "with --expect-zero-command: commands that must follow the fault (default 100: 0.1 s at 1 kHz)")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    po.lim.arm = max_arm_accel * dt;
    po.lim.wheel = max_wheel_accel * dt;
    // A monitor must not lose messages: a large socket buffer (as the logger does).
    if (bus_opt.url.empty()) {
      const char* env = std::getenv("LCM_DEFAULT_URL");
      bus_opt.url = (env && *env) ? env : bus::kDefaultUrl;
    }
    bus_opt.url = bus::withRecvBuffer(bus_opt.url, 8388608);
    bus::Bus bus(bus_opt);
    bus::ProcessMonitor mon(bus, "cocarry-fault-probe");
    Probe probe(bus, mon, po);
    bus::installStopSignals();
    mon.publishHealth();
    Census census;
    if (census_on) bus.lcm().subscribe(".*", &Census::onRaw, &census)->setQueueCapacity(1000000);
    double clock_written = -1;
    while (!bus::stopFlag() && probe.now() < duration_s && !fileExists(stop_file) &&
           !(until_plant_s >= 0 && probe.plantNow() >= until_plant_s)) {
      bus.handleOnce(2);
      probe.drive();
      mon.tick();
      if (!clock_file.empty() && probe.now() - clock_written >= 0.01) {
        clock_written = probe.now();
        {
          std::ofstream f(clock_file + ".tmp");
          f << std::fixed << std::setprecision(4) << probe.plantNow() << "\n";
        }
        std::rename((clock_file + ".tmp").c_str(), clock_file.c_str());
      }
    }
    const double plant_end_s = probe.plantNow();
    // Drain what is queued.
    for (int i = 0; i < 200000 && bus.handleOnce(0); ++i) {
    }
    // --expect-alive: every process publishes HEALTH once a second (ProcessMonitor). A process is alive when a
    // HEALTH of it arrives after the end of the watch minus one period. Rather than a fixed window (2.5 s, which a
    // descheduled process on a busy machine overran), the probe waits for that HEALTH, up to --alive-window-s
    // (default 10 s = ten HEALTH periods): only a dead or hung process reaches the bound, so it can be generous.
    const int64_t alive_since_us = bus::monotonicUs() - 1000000;
    const auto allAlive = [&] {
      for (const auto& name : expect_alive) {
        const auto it = probe.procs.find(name);
        if (it == probe.procs.end() || it->second.last_us < alive_since_us) return false;
      }
      return true;
    };
    const int64_t alive_end_us = bus::monotonicUs() + static_cast<int64_t>(alive_window_s * 1e6);
    while (!allAlive() && bus::monotonicUs() < alive_end_us && !bus::stopFlag()) {
      bus.handleOnce(5);
      mon.tick();
    }
    const bool have_cmd = probe.lastCommand() != nullptr;
    const robot_command_t last_cmd = have_cmd ? *probe.lastCommand() : robot_command_t{};

    // ---- summary ----
    std::cout << std::fixed << std::setprecision(4);
    std::cout << "probe: seconds=" << probe.now() << " states=" << probe.states << " state_pairs=" << probe.state_pairs
              << " plant_instances=" << probe.plant_instances << " commands=" << probe.commands
              << " controller_instances=" << probe.cmd_instances << "\n";
    std::cout << "probe: plant time at the end " << plant_end_s << " s\n";
    std::cout << "probe: track targets reached=" << probe.arrivals << " missed=" << probe.misses << "\n";
    std::cout << "probe: max_speed=" << probe.max_speed << " m/s (at t=" << probe.max_speed_t << " s)"
              << " flange displacement from the plant's first state: max=" << probe.max_displacement * 1e3
              << " mm last=" << probe.last_displacement * 1e3 << " mm; height: sink=" << probe.max_sink * 1e3
              << " mm at up to " << probe.max_sink_speed << " m/s\n";
    std::cout << "probe: step ratios (|dv| / (accel*dt*ticks), <= 1 is no step): command arm="
              << probe.max_cmd_ratio_arm << " wheel=" << probe.max_cmd_ratio_wheel
              << "; applied arm=" << probe.max_applied_ratio_arm << " wheel=" << probe.max_applied_ratio_wheel << "\n";
    if (!probe.worst_step.empty()) std::cout << "probe: worst step: " << probe.worst_step << "\n";
    int n_after_cmd = 0;
    double worst_latency = 0, worst_drift = 0;
    for (size_t i = 0; i < probe.holds.size(); ++i) {
      const HoldEpisode& h = probe.holds[i];
      std::cout << "probe: hold #" << i << " t=" << h.start_probe_s << " s after_command=" << h.last_cmd
                << " latency=" << h.latency_ms << " ms drift=" << h.drift_m * 1e3 << " mm duration=" << h.duration_s
                << " s\n";
      if (h.last_cmd >= 0) {
        ++n_after_cmd;
        worst_latency = std::max(worst_latency, h.latency_ms);
        worst_drift = std::max(worst_drift, h.drift_m);
      }
    }
    std::cout << "probe: holds_after_command=" << n_after_cmd << " worst_latency=" << worst_latency
              << " ms worst_drift=" << worst_drift * 1e3 << " mm\n";
    const std::string& prefix = bus_opt.channel_prefix;
    std::map<std::string, std::map<std::string, int64_t>> rejected;  // process -> bare channel -> total over pids
    for (const auto& [name, p] : probe.procs) {
      const double ago = (bus::monotonicUs() - p.last_us) * 1e-6;
      std::cout << "probe: process " << name << " pids=" << p.pids.size() << " last_health=" << ago << " s ago\n";
      for (const auto& [pid, h] : p.last_by_pid) {
        for (int c = 0; c < h.num_channels; ++c) {
          const size_t ci = static_cast<size_t>(c);
          std::string bare = h.channels[ci];
          if (!prefix.empty() && bare.rfind(prefix, 0) == 0) bare = bare.substr(prefix.size());
          const int64_t rej = h.rejected_decode[ci] + h.rejected_invalid[ci];
          rejected[name][bare] += rej;
          rejected[name]["*"] += rej;
          std::cout << "probe:   pid " << pid << " " << h.channels[ci] << " accepted=" << h.accepted[ci]
                    << " rejected_decode=" << h.rejected_decode[ci] << " rejected_invalid=" << h.rejected_invalid[ci]
                    << (h.last_reject_reason[ci].empty() ? "" : " last='" + h.last_reject_reason[ci] + "'") << "\n";
        }
      }
    }
    if (probe.truth_seen)
      std::cout << "probe: object_attached=" << probe.attached_last << " dropped=" << probe.ever_detached_after_attach
                << "\n";
    if (probe.have_status())
      std::cout << "probe: task_status mode=" << int(probe.status_last_.mode)
                << " faulted=" << int(probe.status_last_.faulted)
                << " model_versions=" << probe.status_last_.model_versions[0] << ","
                << probe.status_last_.model_versions[1] << "," << probe.status_last_.model_versions[2] << "\n";
    std::cout << "probe: safe stops acknowledged (IDLE) by the driver: " << probe.safe_stops_acknowledged << "\n";
    if (have_cmd)
      std::cout << "probe: last_command seq=" << last_cmd.seq << " mode=" << int(last_cmd.mode)
                << " all_zero=" << allZero(last_cmd.v_ref) << "\n";
    std::cout << "probe: own HEALTH rejections (junk the probe refused): ";
    int64_t own = 0;
    for (const auto& s : mon.stats()) own += s->rejected_decode + s->rejected_invalid;
    std::cout << own << "\n";

    // ---- checks ----
    std::vector<std::string> fails;
    if (census_on) {
      for (const auto& [ch, n] : census.counts) {
        std::cout << "probe: census " << ch << " " << n << "\n";
        bool ok = only_prefixes.empty() || ch == "LCM_SELF_TEST";  // LCM's own start-up probe of the udpm bus
        for (const auto& p : only_prefixes) ok = ok || ch.rfind(p, 0) == 0;
        if (!ok) fails.push_back("channel '" + ch + "' (" + std::to_string(n) + " messages) has none of the prefixes");
      }
    }
    const auto faultMatch = [](const FaultEvent& f, const std::string& spec) {
      const auto parts = split(spec, ':');
      if (parts.size() != 2) throw InputError("fault spec '" + spec + "': expected SOURCE:REASON");
      return (parts[0] == "*" || parts[0] == f.source) && f.reason == parts[1];
    };
    for (const auto& spec : expect_fault) {
      bool seen = false;
      for (const auto& f : probe.faults) seen = seen || (f.active && faultMatch(f, spec));
      if (!seen) fails.push_back("fault " + spec + " was never raised");
    }
    for (const auto& spec : expect_cleared) {
      bool raised = false, active = false;
      for (const auto& f : probe.faults)
        if (faultMatch(f, spec)) {
          raised = raised || f.active;
          active = f.active;
        }
      if (!raised)
        fails.push_back("fault " + spec + " was never raised");
      else if (active)
        fails.push_back("fault " + spec + " still active at the end");
    }
    for (const auto& spec : forbid_fault)
      for (const auto& f : probe.faults)
        if (f.active && faultMatch(f, spec)) {
          fails.push_back("fault " + f.source + ":" + f.reason + " raised (" + f.detail + ")");
          break;
        }
    for (const auto& name : expect_alive) {
      const auto it = probe.procs.find(name);
      if (it == probe.procs.end())
        fails.push_back(name + ": no HEALTH seen");
      else if (it->second.last_us < alive_since_us)
        fails.push_back(name + ": no HEALTH from 1 s before the end of the watch to " + std::to_string(alive_window_s) +
                        " s after it (died or hung?)");
    }
    for (const auto& name : expect_restart) {
      const auto it = probe.procs.find(name);
      if (it == probe.procs.end() || it->second.pids.size() < 2) fails.push_back(name + ": no restart seen");
    }
    for (const auto& spec : min_rejected) {
      const auto parts = split(spec, ':');
      if (parts.size() != 3) throw InputError("--min-rejected '" + spec + "': expected PROCESS:CHANNEL:N");
      const int64_t want = parseInt(parts[2], "--min-rejected N");
      const int64_t got =
          rejected.count(parts[0]) && rejected[parts[0]].count(parts[1]) ? rejected[parts[0]][parts[1]] : 0;
      if (got < want)
        fails.push_back(parts[0] + " counted " + std::to_string(got) + " rejected on " + parts[1] +
                        ", expected >= " + std::to_string(want));
    }
    if (max_speed > 0 && probe.max_speed > max_speed)
      fails.push_back("flange speed " + std::to_string(probe.max_speed) + " m/s > " + std::to_string(max_speed));
    if (min_holds >= 0 && n_after_cmd < min_holds)
      fails.push_back(std::to_string(n_after_cmd) + " holds after a command, expected >= " + std::to_string(min_holds));
    if (max_hold_latency_ms > 0 && worst_latency > max_hold_latency_ms)
      fails.push_back("hold latency " + std::to_string(worst_latency) + " ms > " + std::to_string(max_hold_latency_ms));
    if (max_hold_drift_m > 0 && worst_drift > max_hold_drift_m)
      fails.push_back("hold drift " + std::to_string(worst_drift * 1e3) + " mm > " +
                      std::to_string(max_hold_drift_m * 1e3));
    if (min_arrivals >= 0 && probe.arrivals < min_arrivals)
      fails.push_back("track targets reached " + std::to_string(probe.arrivals) +
                      ", expected >= " + std::to_string(min_arrivals));
    if (until_plant_s >= 0 && plant_end_s < until_plant_s)
      fails.push_back("plant time reached only " + std::to_string(plant_end_s) + " s of " +
                      std::to_string(until_plant_s) + " s within the wall-clock cap --duration-s " +
                      std::to_string(duration_s));
    if (probe.states < min_states)
      fails.push_back(std::to_string(probe.states) + " states, expected >= " + std::to_string(min_states));
    if (check_steps) {
      const double worst = std::max({probe.max_cmd_ratio_arm, probe.max_cmd_ratio_wheel, probe.max_applied_ratio_arm,
                                     probe.max_applied_ratio_wheel});
      if (worst > 1.0 + 1e-6)
        fails.push_back("velocity step (ratio " + std::to_string(worst) + "): " + probe.worst_step);
    }
    if (expect_attached && (!probe.truth_seen || !probe.attached_last || probe.ever_detached_after_attach))
      fails.push_back("object not held (attached at the end: " + std::to_string(probe.attached_last) +
                      ", dropped: " + std::to_string(probe.ever_detached_after_attach) + ")");
    if (expect_faulted && (!probe.have_status() || !probe.status_last_.faulted))
      fails.push_back("TASK_STATUS does not show a safe stop");
    if (expect_zero_command) {
      // From the first raise of an expected fault (without --expect-fault: of any fault) to the end.
      const FaultEvent* first = nullptr;
      for (const auto& f : probe.faults) {
        if (!f.active) continue;
        bool match = expect_fault.empty();
        for (const auto& spec : expect_fault) match = match || faultMatch(f, spec);
        if (match) {
          first = &f;
          break;
        }
      }
      if (!first) {
        fails.push_back("--expect-zero-command: no expected fault was raised, nothing to check from");
      } else {
        int64_t after = 0, nonzero = 0, not_stop = 0, first_bad = -1;
        for (size_t i = static_cast<size_t>(first->commands_before); i < probe.cmd_log.size(); ++i) {
          const CmdSeen& c = probe.cmd_log[i];
          ++after;
          const bool bad_v = !c.zero, bad_mode = c.mode != robot_command_t::MODE_SAFE_STOP;
          nonzero += bad_v;
          not_stop += bad_mode;
          if ((bad_v || bad_mode) && first_bad < 0) first_bad = c.seq;
        }
        std::cout << "probe: commands after " << first->source << ":" << first->reason << " (t=" << first->t
                  << " s): " << after << ", not all zero: " << nonzero << ", mode not SAFE_STOP: " << not_stop << "\n";
        if (nonzero > 0 || not_stop > 0)
          fails.push_back(std::to_string(nonzero) + " non-zero and " + std::to_string(not_stop) +
                          " non-SAFE_STOP COMMANDs after the fault (first: seq " + std::to_string(first_bad) + ")");
        if (after < min_zero_commands)
          fails.push_back("only " + std::to_string(after) +
                          " COMMANDs after the fault, expected >= " + std::to_string(min_zero_commands));
      }
    }
    for (const auto& f : fails) std::cout << "FAIL: " << f << "\n";
    std::cout << (fails.empty() ? "probe: all checks passed" : "probe: checks FAILED") << std::endl;
    return fails.empty() ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "cocarry-fault-probe: " << e.what() << std::endl;
    return 2;
  }
}

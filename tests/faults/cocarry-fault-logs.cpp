// cocarry-fault-logs: writes a synthetic demonstration log (what lcm-logger records during a demonstration) for the
// learner's bad-log tests, in a fraction of a second: STATE (flange position in ee_pose_task, arm at the paper's q0),
// DEMO_HANDLE_FT and WRENCH_ESTIMATE at 1 kHz, plus one channel the learner does not know. The flange follows a
// minimum-jerk lift / carry / lower script; the demonstrator's handle force is a spring-damper lead along that path
// plus half the object's weight, as the simulated demonstrator does. Train from it with --velocity fd (positions only).
//
//   cocarry-fault-logs --out FILE [--seed N] [--prefix WMM2_] [--no-demo] [--only-unknown]
#include <unistd.h>
#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <cmath>
#include <iostream>
#include <lcm/lcm-cpp.hpp>
#include <random>

#include "fault_messages.hpp"

using namespace cocarry;

namespace {
// Minimum-jerk position fraction and its time derivative (per second of the segment).
double mj(double s) {
  return s <= 0 ? 0 : s >= 1 ? 1 : s * s * s * (10 - 15 * s + 6 * s * s);
}
double mjd(double s) {
  return s <= 0 || s >= 1 ? 0 : 30 * s * s * (1 - s) * (1 - s);
}

struct Script {
  double k = 1;  // time scale
  double t_rest = 1, t_lift = 4, t_pause = 1.5, t_carry = 10, t_lower = 4, t_end = 1;
  Eigen::Vector3d start{0.64005, -0.02485, 0.32997}, carry{0.5, -0.5, 0.0};
  double height = 0.16;
  double total() const { return k * (t_rest + t_lift + t_pause + t_carry + t_pause + t_lower + t_end); }
  void at(double t, Eigen::Vector3d& p, Eigen::Vector3d& v) const {
    const double a = k * t_rest, b = a + k * t_lift, c = b + k * t_pause, d = c + k * t_carry, e = d + k * t_pause,
                 f = e + k * t_lower;
    p = start;
    v.setZero();
    const auto seg = [&](double t0, double dur, const Eigen::Vector3d& delta) {
      const double s = (t - t0) / dur;
      p += mj(s) * delta;
      v += mjd(s) / dur * delta;
    };
    seg(a, b - a, Eigen::Vector3d(0, 0, height));
    seg(c, d - c, carry);
    seg(e, f - e, Eigen::Vector3d(0, 0, -height));
  }
};
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cocarry-fault-logs: a synthetic demonstration log (STATE, DEMO_HANDLE_FT, WRENCH_ESTIMATE)"};
  std::string out, prefix;
  uint64_t seed = 1;
  bool no_demo = false, only_unknown = false;
  double truncate_at = -1, corrupt_sync_at = -1;
  int garble_every = 0;
  app.add_option("--out", out, "log file to write")->required();
  app.add_option("--seed", seed, "variation: time scale 0.9..1.1 and noise")->capture_default_str();
  app.add_option("--prefix", prefix, "channel prefix (another robot)");
  app.add_flag("--no-demo", no_demo, "no DEMO_HANDLE_FT (states only: no demonstration)");
  app.add_flag("--only-unknown", only_unknown, "only channels the learner does not know (a log of another system)");
  app.add_option("--truncate-at", truncate_at,
                 "cut the file 17 bytes into the event at this fraction of the log (0..1)");
  app.add_option("--corrupt-sync-at", corrupt_sync_at, "zero the sync word of the event at this fraction (0..1)");
  app.add_option("--garble-every", garble_every, "break the type hash of every N-th STATE message (undecodable)");
  CLI11_PARSE(app, argc, argv);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  Script sc;
  sc.k = std::uniform_real_distribution<double>(0.9, 1.1)(rng);
  lcm::LogFile log(out, "w");
  if (!log.good()) {
    std::cerr << "cocarry-fault-logs: cannot write " << out << std::endl;
    return 1;
  }
  int64_t events = 0, states = 0;
  std::vector<long> starts;  // file offset where each event starts
  const auto put = [&](const std::string& channel, const auto& msg, int64_t ts) {
    std::vector<uint8_t> b = faults::encode(msg);
    if (garble_every > 0 && channel == bus::Channels(prefix).state && ++states % garble_every == 0) b[0] ^= 0xff;
    starts.push_back(ftell(log.getFilePtr()));
    lcm::LogEvent e;
    e.eventnum = events++;
    e.timestamp = ts;
    e.channel = channel;
    e.datalen = static_cast<int32_t>(b.size());
    e.data = const_cast<uint8_t*>(b.data());
    log.writeEvent(&e);
  };
  const bus::Channels ch(prefix);
  const double q0[11] = {0, 0, 0, 0, 0, 44 * M_PI / 180, 0, 101 * M_PI / 180, 0, -55 * M_PI / 180, 0};
  const double kd = 300, dd = 40, lead = 0.15, m = 1.0, g = 9.81;
  const int64_t base = 1700000000000000LL;
  const int n = static_cast<int>(sc.total() * 1000);
  for (int i = 0; i < n; ++i) {
    const double t = i * 1e-3;
    const int64_t ut = base + static_cast<int64_t>(i) * 1000;
    if (only_unknown) {
      ft_sensor_t other{};
      other.utime = ut;
      other.seq = i;
      put("OTHER_SYSTEM_SENSOR", other, ut);
      if (i % 10 == 0) put("OTHER_SYSTEM_STATUS", other, ut + 5);
      continue;
    }
    Eigen::Vector3d p, v, pl, vl;
    sc.at(t, p, v);
    sc.at(t + lead, pl, vl);
    robot_state_t s{};
    s.utime = ut;
    s.seq = i;
    s.last_command_seq = i - 1;
    for (int j = 0; j < 11; ++j) s.q[j] = q0[j];
    for (int j = 0; j < 7; ++j) s.tau_limit[j] = j < 4 ? 40 : 16;
    s.plant_mode = robot_state_t::PLANT_LOCKSTEP;
    for (int j = 0; j < 3; ++j) s.ee_pose_task[j] = p[j] + 1e-5 * noise(rng);
    s.ee_pose_task[3] = 1;
    put(ch.state, s, ut);
    const Eigen::Vector3d f = kd * (pl - p) + dd * (vl - v) + Eigen::Vector3d(0, 0, 0.5 * m * g);
    if (!no_demo) {
      ft_sensor_t h{};
      h.utime = ut;
      h.seq = i;
      h.sensor_id = ft_sensor_t::SENSOR_DEMO_HANDLE;
      for (int j = 0; j < 3; ++j) h.force[j] = f[j] + 0.05 * noise(rng);
      h.force_noise_std = 0.05;
      put(ch.demo_handle_ft, h, ut + 10);
    }
    wrench_estimate_t w{};
    w.utime = ut;
    w.state_seq = i;
    for (int j = 0; j < 3; ++j) w.force[j] = (j == 2 ? -0.5 * m * g : 0.0) + 0.1 * noise(rng);
    w.valid = 1;
    put(ch.wrench_estimate, w, ut + 20);
    if (i % 100 == 0) {
      task_status_t st{};
      st.utime = ut;
      put(ch.task_status, st, ut + 30);
      put("SOMEONE_ELSES_CHANNEL", st, ut + 40);
    }
  }
  fflush(log.getFilePtr());
  const auto at = [&](double frac) {
    return starts[std::min(starts.size() - 1, static_cast<size_t>(frac * starts.size()))];
  };
  std::string damage;
  if (corrupt_sync_at >= 0) {
    const long off = at(corrupt_sync_at);
    std::fseek(log.getFilePtr(), off, SEEK_SET);
    std::fwrite("\0\0\0\0", 1, 4, log.getFilePtr());
    fflush(log.getFilePtr());
    damage += " sync word zeroed at byte " + std::to_string(off) + ";";
  }
  if (truncate_at >= 0) {
    const long off = at(truncate_at) + 17;
    if (ftruncate(fileno(log.getFilePtr()), off) != 0) return 1;
    damage += " truncated at byte " + std::to_string(off) + ";";
  }
  std::cout << "cocarry-fault-logs: " << events << " events, " << sc.total() << " s, in " << out << damage << std::endl;
  return 0;
}

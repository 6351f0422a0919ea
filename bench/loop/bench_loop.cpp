// cocarry-bench-loop: speed of the closed loop over udpm (run it inside cocarry-netns; see bench/loop/README.md).
//
// Configurations (each a fresh set of processes):
//   lockstep  plant + observer + cocarry-controller (--mode reconfigure --no-nullspace)
//   lockstep  plant + observer + echo client (answers every STATE with a zero COMMAND at once)
//   lockstep  plant + echo client (no observer: the bare two-hop loop)
//   realtime  plant + observer + cocarry-controller
//   realtime  plant + observer + echo client
//
// Measurement: this process is a passive listener on STATE and COMMAND (and FAULT). Times are LCM's receive
// timestamps (recv_utime: the kernel's SO_TIMESTAMP of the datagram at this listener's socket). On loopback
// multicast the kernel delivers a datagram to every subscribed socket inside the sender's send call, so the
// timestamp of a STATE here is (to a few microseconds) the time the plant sent it, and that of a COMMAND the time
// the controller sent it, i.e. the time it became readable at the plant's socket.
//   - lockstep: ticks/s and real-time factor between the states at 1 s and 1 s + --sim-s of plant time;
//     per tick, "controller side" = COMMAND(n) - STATE(n) (controller wakes, decodes, computes, sends) and
//     "plant side" = STATE(n+1) - COMMAND(n) (plant wakes, steps, publishes). They add up to the tick.
//   - realtime: ticks per wall second, inter-state jitter, latency STATE(n) -> COMMAND answering n (median,
//     p99, max), and, exactly and on the plant's side, the share of ticks in which the plant applied the answer
//     to the state just before (state n+1's last_command_seq is the seq of the command answering n).
// The plant's own step cost is measured in-process (sim::Plant, same scenario) to split the lockstep tick.
#include <unistd.h>
#include <cocarry/fault_t.hpp>
#include <cocarry/robot_command_t.hpp>
#include <cocarry/robot_state_t.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <optional>
#include <sstream>

#include "cocarry/bus/cli.hpp"
#include "cocarry/bus/inbox.hpp"
#include "cocarry/sim/plant.hpp"
#include "cocarry/sim/scenario.hpp"
#include "cocarry/tools/session/session.hpp"
#include "cocarry/util/limits.hpp"

using namespace cocarry;
using json = nlohmann::json;

namespace {

// ---------------------------------------------------------------------------------------------------------------
// Echo client: answers every STATE with a zero command, nothing else.
int runEcho(const bus::BusOptions& bo) {
  bus::Bus bus(bo);
  bus::ProcessMonitor monitor(bus, "cocarry-bench-echo");
  int64_t seq = 0;
  bus::Inbox<robot_state_t> states(bus, monitor, bus.channels().state, bus::InboxOptions{1, true},
                                   [&](const robot_state_t& s) {
                                     robot_command_t c{};
                                     c.utime = s.utime;
                                     c.seq = ++seq;
                                     c.state_seq = s.seq;
                                     bus.publish(bus.channels().command, c);
                                   });
  bus::installStopSignals();
  monitor.publishHealth();
  while (!bus::stopFlag()) {
    bus.handleOnce(10);
    monitor.tick();
  }
  return 0;
}

// ---------------------------------------------------------------------------------------------------------------
// Raw LCM ping-pong, the reference of the loop's latency: no guarded decode, no run loop, no node. The pong side
// republishes every BENCH_PING datagram's bytes on BENCH_PONG; the ping side (this process) times the round trip.
const char* const kPing = "BENCH_PING";
const char* const kPong = "BENCH_PONG";
struct Pong {
  lcm::LCM* lcm;
  void on(const lcm::ReceiveBuffer* rb, const std::string&) { lcm->publish(kPong, rb->data, rb->data_size); }
};
int runPong(const bus::BusOptions& bo) {
  bus::Bus bus(bo);
  Pong p{&bus.lcm()};
  bus.lcm().subscribe(kPing, &Pong::on, &p);
  bus::installStopSignals();
  while (!bus::stopFlag()) bus.handleOnce(10);
  return 0;
}
struct PingSide {
  bool got = false;
  void on(const lcm::ReceiveBuffer*, const std::string&) { got = true; }
};

// ---------------------------------------------------------------------------------------------------------------
// Listener: raw subscriptions, fixed-offset parsing of the few fields needed (after checking the type hash).
int64_t be64(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];
  return static_cast<int64_t>(v);
}

struct StateEv {
  int64_t t, utime, seq, last_cmd;
};
struct CmdEv {
  int64_t t, seq, state_seq;
};

class Listener {
 public:
  explicit Listener(bus::Bus& bus) : bus_(bus) {
    state_hash_ = static_cast<int64_t>(robot_state_t::getHash());
    cmd_hash_ = static_cast<int64_t>(robot_command_t::getHash());
    subs_.push_back(bus.lcm().subscribe(bus.channels().state, &Listener::onState, this));
    subs_.push_back(bus.lcm().subscribe(bus.channels().command, &Listener::onCommand, this));
    subs_.push_back(bus.lcm().subscribe(bus.channels().fault, &Listener::onFault, this));
    for (auto* s : subs_) s->setQueueCapacity(200000);
    states_.reserve(200000);
    cmds_.reserve(200000);
  }
  ~Listener() {
    for (auto* s : subs_) bus_.lcm().unsubscribe(s);
  }
  void clear() {
    states_.clear();
    cmds_.clear();
    faults_.clear();
  }
  std::vector<StateEv> states_;
  std::vector<CmdEv> cmds_;
  std::vector<std::string> faults_;

 private:
  void onState(const lcm::ReceiveBuffer* rb, const std::string&) {
    const auto* d = static_cast<const uint8_t*>(rb->data);
    if (rb->data_size < 32 || be64(d) != state_hash_) return;
    states_.push_back({rb->recv_utime, be64(d + 8), be64(d + 16), be64(d + 24)});
  }
  void onCommand(const lcm::ReceiveBuffer* rb, const std::string&) {
    const auto* d = static_cast<const uint8_t*>(rb->data);
    if (rb->data_size < 32 || be64(d) != cmd_hash_) return;
    cmds_.push_back({rb->recv_utime, be64(d + 16), be64(d + 24)});
  }
  void onFault(const lcm::ReceiveBuffer* rb, const std::string&) {
    fault_t f;
    try {
      if (f.decode(rb->data, 0, static_cast<int>(rb->data_size)) > 0 && f.active)
        faults_.push_back(f.source + ": " + f.reason);
    } catch (const std::exception&) {
    }
  }
  bus::Bus& bus_;
  std::vector<lcm::Subscription*> subs_;
  int64_t state_hash_ = 0, cmd_hash_ = 0;
};

// ---------------------------------------------------------------------------------------------------------------
struct Stats {
  double median = 0, p99 = 0, max = 0, mean = 0;
  size_t n = 0;
};
Stats stats(std::vector<double> v) {
  Stats s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto q = [&](double p) { return v[std::min(v.size() - 1, static_cast<size_t>(p * static_cast<double>(v.size())))]; };
  s.median = q(0.5);
  s.p99 = q(0.99);
  s.max = v.back();
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  return s;
}
json toJson(const Stats& s) {
  return {{"median_us", s.median}, {"p99_us", s.p99}, {"max_us", s.max}, {"mean_us", s.mean}, {"n", s.n}};
}

struct Options {
  double sim_s = 10;    // lockstep: plant time measured
  double rt_s = 10;     // realtime: wall time measured
  double warmup_s = 1;  // skipped at the start
  std::string out = "bench_loop.json";
  int repeat = 1;
  int fifo = 0;
  int pings = 10000;  // raw ping-pong round trips per run
};

/// --plant-arg: added to every cocarry-plant command line (e.g. --monitor-every 10).
std::vector<std::string> g_plant_args;

struct Config {
  std::string name;
  bool lockstep;
  bool observer;
  bool controller;  // else echo
  int fifo = 0;     // > 0: every process under SCHED_FIFO at this priority (chrt -f)
};

/// argv of a cocarry binary (absolute, next to this one), under chrt -f when fifo > 0.
std::vector<std::string> cmd(const Config& c, const std::string& exe, std::vector<std::string> args) {
  std::vector<std::string> v;
  if (c.fifo > 0) v = {"chrt", "-f", std::to_string(c.fifo)};
  v.push_back(session::binDir() + "/" + exe);
  v.insert(v.end(), args.begin(), args.end());
  if (exe == "cocarry-plant") v.insert(v.end(), g_plant_args.begin(), g_plant_args.end());
  return v;
}

/// The loop processes of the no-listener runs go under GNU time, which reports the rusage of the child and all its
/// threads when it ends: voluntary context switches (%w: every blocking wait that was woken, LCM's receive thread
/// included), involuntary ones (%c: preemptions) and the CPU time (%U user + %S system, 10 ms resolution).
const char* const kGnuTime = "/usr/bin/time";
std::vector<std::string> timed(const std::string& file, std::vector<std::string> argv) {
  std::vector<std::string> v = {kGnuTime, "-f", "%w %c %U %S", "-o", file};
  v.insert(v.end(), argv.begin(), argv.end());
  return v;
}
/// {voluntary, involuntary} context switches and CPU seconds (user + system) from a GNU time output file; -1 if
/// unreadable.
struct Rusage {
  double first = -1, second = -1, cpu_s = -1;
};
Rusage readCtx(const std::string& file) {
  std::ifstream f(file);
  std::string line, last;
  while (std::getline(f, line))
    if (!line.empty() && std::isdigit(static_cast<unsigned char>(line[0]))) last = line;
  std::istringstream is(last);
  double w = -1, c = -1, u = 0, k = 0;
  if (!(is >> w >> c)) return {};
  if (!(is >> u >> k)) return {w, c, -1};
  return {w, c, u + k};
}

std::string loadavg() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

double plantStepUs() {
  const sim::Scenario sc = sim::loadScenario(sim::defaultScenarioPath());
  sim::Plant plant(sc.plant);
  sim::PlantInput in;
  for (int i = 0; i < 200; ++i) plant.step(in);
  const int n = 3000;
  const int64_t t0 = bus::monotonicUs();
  for (int i = 0; i < n; ++i) plant.step(in);
  return static_cast<double>(bus::monotonicUs() - t0) / n;
}

json runConfig(const Config& c, const Options& o, bus::Bus& bus, bus::ProcessMonitor& monitor, Listener& L) {
  L.clear();
  const std::string load_before = loadavg();
  session::Session s(bus, monitor, 15.0);
  if (c.observer) s.add({"cocarry-observer", cmd(c, "cocarry-observer", {})});
  if (c.controller)
    s.add({"cocarry-controller", cmd(c, "cocarry-controller", {"--mode", "reconfigure", "--no-nullspace"})});
  else
    s.add({"cocarry-bench-echo", cmd(c, "cocarry-bench-loop", {"--echo"})});
  const double plant_s = c.lockstep ? o.warmup_s + o.sim_s + 0.2 : o.warmup_s + o.rt_s + 0.2;
  s.add({"cocarry-plant",
         cmd(c, "cocarry-plant",
             {"--clock", c.lockstep ? "lockstep" : "realtime", "--duration-s", std::to_string(plant_s)}),
         true, true});
  s.start();
  const bool ok = s.runUntil([] { return false; }, c.lockstep ? 120.0 : plant_s + 10.0, "cocarry-plant");
  s.stop();
  while (bus.handleOnce(0)) {
  }
  json j;
  j["config"] = c.name;
  j["clock"] = c.lockstep ? "lockstep" : "realtime";
  j["observer"] = c.observer;
  j["client"] = c.controller ? "cocarry-controller --mode reconfigure --no-nullspace" : "echo";
  j["completed"] = ok;
  j["sched_fifo_priority"] = c.fifo;
  j["faults"] = L.faults_;
  j["loadavg_before"] = load_before;
  j["loadavg_after"] = loadavg();
  // Window: plant time [warmup, warmup + measured].
  const int64_t u0 = static_cast<int64_t>(o.warmup_s * 1e6);
  const int64_t u1 = u0 + static_cast<int64_t>((c.lockstep ? o.sim_s : o.rt_s) * 1e6);
  std::vector<StateEv> st;
  for (const auto& e : L.states_)
    if (e.utime >= u0 && e.utime <= u1) st.push_back(e);
  std::map<int64_t, const CmdEv*> first_answer;  // state seq -> first command answering it
  std::map<int64_t, int64_t> answer_seq;
  for (const auto& e : L.cmds_)
    if (!first_answer.count(e.state_seq)) {
      first_answer[e.state_seq] = &e;
      answer_seq[e.state_seq] = e.seq;
    }
  j["states"] = st.size();
  if (st.size() < 2) return j;
  const double wall = (st.back().t - st.front().t) * 1e-6;
  const double sim = (st.back().utime - st.front().utime) * 1e-6;
  const double ticks = static_cast<double>(st.back().seq - st.front().seq);
  j["wall_s"] = wall;
  j["sim_s"] = sim;
  j["ticks_per_s"] = ticks / wall;
  j["realtime_factor"] = sim / wall;
  long lost = 0;
  for (size_t k = 1; k < st.size(); ++k) lost += st[k].seq - st[k - 1].seq - 1;
  j["states_not_seen"] = lost;
  std::vector<double> lat, plant_side, interval;
  long answered = 0, on_time = 0, late = 0;
  for (size_t k = 0; k < st.size(); ++k) {
    const auto it = first_answer.find(st[k].seq);
    if (it != first_answer.end()) {
      ++answered;
      lat.push_back(static_cast<double>(it->second->t - st[k].t));
      if (k + 1 < st.size() && st[k + 1].seq == st[k].seq + 1)
        plant_side.push_back(static_cast<double>(st[k + 1].t - it->second->t));
    }
    if (k + 1 < st.size() && st[k + 1].seq == st[k].seq + 1) {
      interval.push_back(static_cast<double>(st[k + 1].t - st[k].t));
      const auto a = answer_seq.find(st[k].seq);
      if (a != answer_seq.end() && st[k + 1].last_cmd == a->second)
        ++on_time;
      else
        ++late;
    }
  }
  j["answered_fraction"] = static_cast<double>(answered) / static_cast<double>(st.size());
  j["state_to_command_us"] = toJson(stats(lat));
  j["tick_interval_us"] = toJson(stats(interval));
  if (c.lockstep) {
    j["command_to_next_state_us"] = toJson(stats(plant_side));
    // Self-check of the timestamp method: in lockstep s->c + c->s is the tick. It holds when the kernel stamps
    // datagrams in the sender's context; with every loop process under SCHED_FIFO it does not (delivery, and with
    // it the stamp, is deferred and batched: medians of a few us that cannot contain a plant step): the latency
    // split of such a run is not reported as valid.
    // Also the median stamped tick must match the measured mean tick (1 / ticks per second): batched stamps make
    // both the split and the stamped tick tiny.
    const double sum = stats(lat).median + stats(plant_side).median, tick = stats(interval).median;
    const double mean_tick = 1e6 * wall / ticks;
    j["timestamps_consistent"] = std::abs(sum - tick) <= 0.2 * tick && tick >= 0.5 * mean_tick;
  } else {
    std::vector<double> jit;
    for (double d : interval) jit.push_back(std::abs(d - 1000.0));
    j["jitter_abs_us"] = toJson(stats(jit));
    double m = 0, m2 = 0;
    for (double d : interval) {
      m += d;
      m2 += d * d;
    }
    m /= static_cast<double>(interval.size());
    j["tick_interval_std_us"] = std::sqrt(std::max(0.0, m2 / static_cast<double>(interval.size()) - m * m));
    j["applied_previous_answer_fraction"] =
        static_cast<double>(on_time) / static_cast<double>(std::max<long>(1, on_time + late));
    j["ticks_with_stale_command"] = late;
  }
  return j;
}

// Lockstep without any listener on the bus (every LCM process on the multicast group wakes for every datagram, so
// a listener costs the loop some CPU on 2 cores): the plant is run twice, for 1 s and for 1 s + sim_s of plant
// time, and timed from launch to exit; the difference of the two wall times is the loop's time for sim_s (start-up
// cancels). Clients are given 1 s to start (no HEALTH is awaited: this process is not on the bus).
json runNoListener(const Config& c, const Options& o) {
  json j;
  j["config"] = c.name;
  j["sched_fifo_priority"] = c.fifo;
  j["clock"] = "lockstep";
  j["observer"] = c.observer;
  j["client"] = c.controller ? "cocarry-controller --mode reconfigure --no-nullspace" : "echo";
  j["loadavg_before"] = loadavg();
  double wall[2] = {0, 0};
  std::map<std::string, Rusage> ctx[2];
  const bool count = access(kGnuTime, X_OK) == 0;
  const std::string dir = "/tmp/cocarry-bench-loop." + std::to_string(getpid());
  if (count) std::filesystem::create_directories(dir);
  bool ok = true;
  for (int r = 0; r < 2; ++r) {
    launch::ProcessGroup g;
    std::vector<std::pair<std::string, std::string>> files;  // process -> GNU time file
    auto add = [&](const std::string& name, std::vector<std::string> argv) {
      if (!count) return g.add(name, argv);
      files.push_back({name, dir + "/" + name + ".ctx"});
      return g.add(name, timed(files.back().second, argv));
    };
    if (c.observer) g.start(add("cocarry-observer", cmd(c, "cocarry-observer", {})));
    if (c.controller)
      g.start(add("cocarry-controller", cmd(c, "cocarry-controller", {"--mode", "reconfigure", "--no-nullspace"})));
    else
      g.start(add("cocarry-bench-echo", cmd(c, "cocarry-bench-loop", {"--echo"})));
    usleep(1000000);
    const double d = r == 0 ? 1.0 : 1.0 + o.sim_s;
    const int p =
        add("cocarry-plant", cmd(c, "cocarry-plant", {"--clock", "lockstep", "--duration-s", std::to_string(d)}));
    const int64_t t0 = bus::monotonicUs();
    g.start(p);
    bool done = false;
    while (!done && bus::monotonicUs() - t0 < 120000000) {
      for (const auto& e : g.poll())
        if (e.index == p) {
          done = true;
          ok = ok && e.status.success();
        }
      usleep(200);
    }
    wall[r] = (bus::monotonicUs() - t0) * 1e-6;
    ok = ok && done;
    g.stopAll();
    for (const auto& [name, file] : files) ctx[r][name] = readCtx(file);
  }
  const double dw = wall[1] - wall[0];
  j["completed"] = ok;
  j["wall_s"] = dw;
  j["sim_s"] = o.sim_s;
  j["ticks_per_s"] = o.sim_s * 1000.0 / dw;
  j["realtime_factor"] = o.sim_s / dw;
  // Per tick of the extra sim_s (start-up, the 1 s wait and the stop cancel in the difference of the two runs).
  const double ticks = o.sim_s * 1000.0;
  for (const auto& [name, v1] : ctx[1]) {
    const auto v0 = ctx[0][name];
    if (v1.first < 0 || v0.first < 0) continue;
    j["wakeups_per_tick"][name] = (v1.first - v0.first) / ticks;
    j["preemptions_per_tick"][name] = (v1.second - v0.second) / ticks;
    if (v1.cpu_s >= 0 && v0.cpu_s >= 0) j["cpu_us_per_tick"][name] = (v1.cpu_s - v0.cpu_s) * 1e6 / ticks;
  }
  if (count) std::filesystem::remove_all(dir);
  j["faults"] = json::array();
  j["loadavg_after"] = loadavg();
  return j;
}

/// Raw LCM ping-pong between this process and a pong process on the same URL: the round trip every loop latency
/// is compared with (two hops, each a kernel delivery and a wake-up of LCM's receive thread and main thread).
json runPingPong(const bus::BusOptions& bo, const Options& o) {
  json j;
  j["config"] = "raw_lcm_pingpong";
  j["loadavg_before"] = loadavg();
  launch::ProcessGroup g;
  g.start(g.add("cocarry-bench-pong", {session::binDir() + "/cocarry-bench-loop", "--pong"}));
  bus::Bus bus(bo);
  PingSide side;
  auto* sub = bus.lcm().subscribe(kPong, &PingSide::on, &side);
  std::vector<uint8_t> msg(65, 0x5a);  // the size of a small control message
  std::vector<double> rtt;
  rtt.reserve(static_cast<size_t>(o.pings));
  // Until the pong side answers (it has to start and subscribe), then warm-up, then the measured round trips.
  int64_t deadline = bus::monotonicUs() + 10000000;
  bool up = false;
  while (!up && bus::monotonicUs() < deadline) {
    side.got = false;
    bus.lcm().publish(kPing, msg.data(), static_cast<unsigned>(msg.size()));
    for (int k = 0; k < 20 && !side.got; ++k) bus.handleOnce(5);
    up = side.got;
  }
  int lost = 0;
  for (int i = 0; up && i < o.pings + 200; ++i) {
    side.got = false;
    const int64_t t0 = bus::monotonicUs();
    bus.lcm().publish(kPing, msg.data(), static_cast<unsigned>(msg.size()));
    while (!side.got && bus::monotonicUs() - t0 < 100000) bus.handleOnce(100);
    if (!side.got) {
      ++lost;
      continue;
    }
    if (i >= 200) rtt.push_back(static_cast<double>(bus::monotonicUs() - t0));
  }
  bus.lcm().unsubscribe(sub);
  g.stopAll();
  j["completed"] = up;
  j["round_trip_us"] = toJson(stats(rtt));
  j["lost"] = lost;
  j["faults"] = json::array();
  j["loadavg_after"] = loadavg();
  return j;
}

std::string num(const json& j, const char* k, int prec = 1) {
  if (!j.contains(k)) return "-";
  std::ostringstream s;
  s << std::fixed << std::setprecision(prec) << j[k].get<double>();
  return s.str();
}
std::string sub(const json& j, const char* k, const char* f, int prec = 0) {
  if (!j.contains(k) || !j[k].contains(f)) return "-";
  std::ostringstream s;
  s << std::fixed << std::setprecision(prec) << j[k][f].get<double>();
  return s.str();
}

}  // namespace

int main(int argc, char** argv) {
  json out;
  CLI::App app{"cocarry-bench-loop: lockstep speed and real-time latency of plant + observer + controller"};
  Options o;
  bus::BusOptions bo;
  bool echo = false, pong = false, no_lockstep = false, no_realtime = false;
  bus::addBusOptions(app, bo);
  app.add_flag("--echo", echo, "(internal) run as the echo client");
  app.add_flag("--pong", pong, "(internal) run as the raw ping-pong's pong side");
  app.add_option("--pings", o.pings, "raw LCM ping-pong round trips per run")->check(CLI::PositiveNumber);
  app.add_option("--sim-s", o.sim_s, "lockstep: plant time measured per configuration [s]");
  app.add_option("--rt-s", o.rt_s, "realtime: wall time measured per configuration [s]");
  app.add_option("--out", o.out, "JSON results");
  app.add_option("--repeat", o.repeat, "runs per configuration (the table shows each run)")->check(CLI::PositiveNumber);
  app.add_flag("--no-lockstep", no_lockstep, "skip the lockstep configurations");
  app.add_option("--fifo", o.fifo,
                 "also run the listener configurations with every process under SCHED_FIFO "
                 "at this priority (chrt -f; needs root or CAP_SYS_NICE)");
  app.add_flag("--no-realtime", no_realtime, "skip the real-time configurations");
  app.add_option("--plant-arg", g_plant_args, "add this argument to every cocarry-plant (repeatable)")
      ->allow_extra_args(false);
  CLI11_PARSE(app, argc, argv);
  if (echo) return runEcho(bo);
  if (pong) return runPong(bo);
  try {
    session::ensureNetns(argc, argv);
    // Every process this bench starts uses the same transport (they read $LCM_DEFAULT_URL).
    const std::string url = bus::resolveUrl(bo, nullptr);
    setenv("LCM_DEFAULT_URL", url.c_str(), 1);
    out["lcm_url"] = url;
    bus::installStopSignals();
    out["host_cores"] = sysconf(_SC_NPROCESSORS_ONLN);
    const double step_us = plantStepUs();
    out["plant_step_us_in_process"] = step_us;
    for (int r = 0; r < o.repeat; ++r) {
      std::cerr << "cocarry-bench-loop: raw LCM ping-pong ..." << std::endl;
      out["runs"].push_back(runPingPong(bo, o));
    }
    if (!no_lockstep)
      for (int r = 0; r < o.repeat; ++r)
        for (const Config& c : {Config{"lockstep_observer_controller_nolistener", true, true, true, 0},
                                Config{"lockstep_echo_nolistener", true, false, false, 0},
                                Config{"lockstep_observer_controller_nolistener_fifo", true, true, true, o.fifo},
                                Config{"lockstep_echo_nolistener_fifo", true, false, false, o.fifo}}) {
          if (c.name.find("fifo") != std::string::npos && o.fifo <= 0) continue;
          std::cerr << "cocarry-bench-loop: " << c.name << " without listener ..." << std::endl;
          out["runs"].push_back(runNoListener(c, o));
        }
    bus::BusOptions lo = bo;
    lo.url = bus::withRecvBuffer(bus::resolveUrl(bo, nullptr), kLargeRecvBufBytes);
    bus::Bus bus(lo);
    bus::ProcessMonitor monitor(bus, "cocarry-bench-loop");
    Listener L(bus);
    std::vector<Config> cfgs;
    if (!no_lockstep) {
      cfgs.push_back({"lockstep_observer_controller", true, true, true});
      cfgs.push_back({"lockstep_observer_echo", true, true, false});
      cfgs.push_back({"lockstep_echo", true, false, false});
    }
    if (!no_realtime) {
      cfgs.push_back({"realtime_observer_controller", false, true, true});
      cfgs.push_back({"realtime_observer_echo", false, true, false});
    }
    if (o.fifo > 0) {
      const size_t n = cfgs.size();
      for (size_t i = 0; i < n; ++i) {
        Config f = cfgs[i];
        f.name += "_fifo";
        f.fifo = o.fifo;
        cfgs.push_back(f);
      }
    }
    for (int r = 0; r < o.repeat; ++r)
      for (const auto& c : cfgs) {
        std::cerr << "cocarry-bench-loop: " << c.name << " ..." << std::endl;
        out["runs"].push_back(runConfig(c, o, bus, monitor, L));
      }
    std::cout << "\nplant step (in-process, default scenario): " << std::fixed << std::setprecision(1) << step_us
              << " us\n\n";
    std::cout << std::left << std::setw(42) << "configuration" << std::right << std::setw(10) << "ticks/s"
              << std::setw(8) << "RTF" << std::setw(12) << "s->c med" << std::setw(10) << "s->c p99" << std::setw(10)
              << "s->c max" << std::setw(12) << "c->s med" << std::setw(10) << "tick p99" << std::setw(10) << "jit p99"
              << std::setw(10) << "on-time"
              << "\n";
    for (const auto& r : out["runs"]) {
      std::cout << std::left << std::setw(42) << r["config"].get<std::string>() << std::right << std::setw(10)
                << num(r, "ticks_per_s", 0) << std::setw(8) << num(r, "realtime_factor", 2) << std::setw(12)
                << (sub(r, "state_to_command_us", "median_us") +
                    (r.contains("timestamps_consistent") && !r["timestamps_consistent"].get<bool>() ? "*" : ""))
                << std::setw(10) << sub(r, "state_to_command_us", "p99_us") << std::setw(10)
                << sub(r, "state_to_command_us", "max_us") << std::setw(12)
                << sub(r, "command_to_next_state_us", "median_us") << std::setw(10)
                << sub(r, "tick_interval_us", "p99_us") << std::setw(10) << sub(r, "jitter_abs_us", "p99_us")
                << std::setw(10)
                << (r.contains("applied_previous_answer_fraction") ? num(r, "applied_previous_answer_fraction", 4)
                                                                   : std::string("-"))
                << "\n";
      if (r.contains("round_trip_us"))
        std::cout << "    round trip: median " << sub(r, "round_trip_us", "median_us") << ", p99 "
                  << sub(r, "round_trip_us", "p99_us") << ", max " << sub(r, "round_trip_us", "max_us") << " us\n";
      if (r.contains("wakeups_per_tick")) {
        std::cout << "    per tick, wake-ups (preemptions):";
        for (const auto& [name, v] : r["wakeups_per_tick"].items())
          std::cout << " " << name << " " << std::setprecision(2) << v.get<double>() << " ("
                    << r["preemptions_per_tick"][name].get<double>() << ")";
        std::cout << std::fixed << "\n";
      }
      if (r.contains("cpu_us_per_tick")) {
        std::cout << "    per tick, CPU [us]:";
        double sum = 0;
        for (const auto& [name, v] : r["cpu_us_per_tick"].items()) {
          std::cout << " " << name << " " << std::setprecision(0) << v.get<double>();
          sum += v.get<double>();
        }
        std::cout << "; sum " << sum << "\n";
      }
      std::cout << "    load average " << r["loadavg_before"].get<std::string>() << " -> "
                << r["loadavg_after"].get<std::string>() << "\n";
      if (!r["faults"].empty()) std::cout << "    faults: " << r["faults"].dump() << "\n";
      if (!r["completed"].get<bool>()) std::cout << "    (did not complete)\n";
    }
    std::cout << "\n(times in us; s->c = STATE sent -> COMMAND answering it sent; c->s = COMMAND -> next STATE;"
                 " on-time = share of ticks applying the answer to the previous state; * = kernel timestamps"
                 " inconsistent (s->c + c->s != tick): latency split of that run not valid)\n";
    std::ofstream f(o.out);
    f << out.dump(2) << "\n";
    std::cout << "results written to " << o.out << std::endl;
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "cocarry-bench-loop: " << e.what() << std::endl;
    return 1;
  }
}

// cocarry-plant-determinism: lockstep determinism over udpm (run it inside cocarry-netns).
//
// Runs plant (lockstep, fixed noise seed, a payload attached during the run) + cocarry-observer + this client
// (a deterministic scripted motion: the command is a function of the state's utime only) twice, records every
// STATE (and WRENCH_ESTIMATE) message to a file per run, then compares the two recordings bit for bit:
// q, qd and tau_measured of every sample (and the whole encoded message, and the observer's estimates).
#include <cmath>
#include <cstring>
#include <fstream>
#include <iostream>

#include "cocarry/bus/bus.hpp"
#include "cocarry/bus/cli.hpp"
#include "plant_client.hpp"

using namespace cocarry;
using namespace cocarry::planttest;

namespace {

struct Options {
  double sim_s = 2.5;
  double payload = 2.0, payload_at_s = 0.3;
  int64_t noise_seed = 7;
  std::string out_dir = ".";
  std::string observer_cmd = "cocarry-observer";
  int runs = 2;
  // Wall time the client waits for the estimate of state n-1 before answering state n. Below the plant's lockstep
  // timeout (5 s), so a late observer can never make the plant free-run; a wait that long is a failure, not noise.
  double wrench_sync_s = 4.0;
};

constexpr int kArm0 = 4;

Velocity script(int64_t utime) {
  const double t = utime * 1e-6;
  Velocity v{};
  const double w = 2 * M_PI * 0.8;
  v[kArm0 + 0] = 0.3 * std::cos(w * t);
  v[kArm0 + 1] = 0.2 * std::sin(w * t);
  v[kArm0 + 3] = -0.25 * std::sin(0.5 * w * t);
  v[kArm0 + 5] = 0.3 * std::cos(1.5 * w * t);
  for (int i = 0; i < 4; ++i) v[static_cast<size_t>(i)] = (t > 1.0 && t < 2.0) ? (i % 2 ? 1.5 : 1.0) : 0.0;
  return v;
}

template <class T>
void writeAll(const std::string& path, const std::vector<T>& msgs) {
  std::ofstream f(path, std::ios::binary);
  for (const T& m : msgs) {
    const std::vector<uint8_t> b = bus::encode(m);
    const uint32_t n = static_cast<uint32_t>(b.size());
    f.write(reinterpret_cast<const char*>(&n), sizeof(n));
    f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  }
  if (!f) throw std::runtime_error("cannot write " + path);
}

template <class T>
std::vector<std::pair<T, std::vector<uint8_t>>> readAll(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read " + path);
  std::vector<std::pair<T, std::vector<uint8_t>>> out;
  uint32_t n = 0;
  while (f.read(reinterpret_cast<char*>(&n), sizeof(n))) {
    std::vector<uint8_t> b(n);
    if (!f.read(reinterpret_cast<char*>(b.data()), n)) throw std::runtime_error("truncated " + path);
    T m;
    if (m.decode(b.data(), 0, static_cast<int>(n)) != static_cast<int>(n)) throw std::runtime_error("bad record");
    out.emplace_back(m, std::move(b));
  }
  return out;
}

bool sameBits(const double* a, const double* b, int n) {
  return std::memcmp(a, b, sizeof(double) * n) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"cocarry-plant-determinism: two lockstep runs with the same seeds give identical states"};
  Options o;
  bus::BusOptions b;
  bus::addBusOptions(app, b);
  app.add_option("--sim-s", o.sim_s, "plant time per run [s]");
  app.add_option("--payload", o.payload, "payload attached during the run [kg]");
  app.add_option("--noise-seed", o.noise_seed, "sensor noise seed");
  app.add_option("--out-dir", o.out_dir, "where the recordings go");
  app.add_option("--observer-cmd", o.observer_cmd, "observer command line");
  app.add_option("--wrench-sync-s", o.wrench_sync_s,
                 "wall time to wait for the previous estimate before answering a state (a wait that long fails)");
  CLI11_PARSE(app, argc, argv);
  Checks C;
  try {
    bus::installStopSignals();
    PlantClient cl(b, "cocarry-plant-determinism", true);
    std::vector<std::string> files, wfiles;
    for (int r = 0; r < o.runs; ++r) {
      cl.clearRecords();
      const int obs = cl.launchShell(fmt("observer%d", r), o.observer_cmd);
      if (!C.check(fmt("run%d_observer_up", r + 1), cl.waitHealth("cocarry-observer", 10), "HEALTH"))
        return C.finish("cocarry-plant-determinism");
      // lockstep timeout far above any scheduling hiccup: a free-running stretch would break determinism
      // by design (it paces to the wall clock), and is checked by the conformance test instead.
      const int plant = cl.launch(fmt("plant%d", r),
                                  {"cocarry-plant", "--clock", "lockstep", "--lockstep-timeout-s", "5", "--duration-s",
                                   fmt("%g", o.sim_s), "--payload", fmt("%g", o.payload), "--payload-at-s",
                                   fmt("%g", o.payload_at_s), "--noise-seed", std::to_string(o.noise_seed)});
      cl.setPolicy([](const robot_state_t& s) -> std::optional<Velocity> { return script(s.utime); });
      // As the controller: state n is answered only once the estimate of state n-1 is in, so the plant cannot
      // publish state n+1 before the observer has taken state n-1, and the observer (STATE queue 64) sees every
      // state. Its estimates are then a function of the states alone and must be bit-identical too.
      cl.setWrenchSync(o.wrench_sync_s);
      const int64_t t0 = bus::monotonicUs();
      const bool done = cl.waitUntil([&] { return !cl.running(plant); }, 60);
      const double wall = (bus::monotonicUs() - t0) * 1e-6;
      // The plant's last state and its estimate (not a fixed wait: a loaded machine may take longer than any
      // guess). The plant publishes its last state and exits, and its exit can be seen before that datagram is
      // read: waiting for the exit alone left the state in the socket, where the next run recorded it as its own
      // first (CI, 2026-12-25: run 1 ended at 2.499 s, run 2 began at 2.500 s).
      const int64_t last_utime = std::llround(o.sim_s * 1e6);
      cl.waitUntil(
          [&] { return cl.hasState() && cl.latest().utime >= last_utime && cl.wrenches().count(cl.latest().seq) > 0; },
          5.0);
      cl.setPolicy(nullptr);
      cl.stop(obs);
      const double sim = cl.hasState() ? cl.latest().utime * 1e-6 : 0;
      C.check(fmt("run%d_completes", r + 1), done && sim >= o.sim_s - 1e-9,
              fmt("%zu states, %.3f s of plant time in %.2f s wall (%.1fx real time)", cl.states().size(), sim, wall,
                  sim / wall));
      std::vector<robot_state_t> st;
      for (const auto& s : cl.states()) st.push_back(s.m);
      std::vector<wrench_estimate_t> we;
      for (const auto& [seq, w] : cl.wrenches()) we.push_back(w);
      files.push_back(o.out_dir + fmt("/determinism_run%d.states", r + 1));
      wfiles.push_back(o.out_dir + fmt("/determinism_run%d.wrench", r + 1));
      writeAll(files.back(), st);
      writeAll(wfiles.back(), we);
    }
    // Compare from the files.
    const auto a = readAll<robot_state_t>(files[0]);
    const auto bb = readAll<robot_state_t>(files[1]);
    size_t first_diff = a.size(), whole_diff = 0;
    for (size_t i = 0; i < std::min(a.size(), bb.size()); ++i) {
      const robot_state_t &x = a[i].first, &y = bb[i].first;
      const bool same = x.utime == y.utime && sameBits(x.q, y.q, 11) && sameBits(x.qd, y.qd, 11) &&
                        sameBits(x.tau_measured, y.tau_measured, 7);
      if (!same && first_diff == a.size()) first_diff = i;
      whole_diff += a[i].second != bb[i].second;
    }
    std::string where;
    if (first_diff < a.size()) {
      const robot_state_t &x = a[first_diff].first, &y = bb[first_diff].first;
      where = fmt("; first difference at sample %zu (utime %lld / %lld): q4 %.17g / %.17g, tau2 %.17g / %.17g",
                  first_diff, static_cast<long long>(x.utime), static_cast<long long>(y.utime), x.q[kArm0 + 3],
                  y.q[kArm0 + 3], x.tau_measured[1], y.tau_measured[1]);
    }
    int64_t hold = 0;
    for (const auto& s : a) hold += s.first.holding;
    C.check("lockstep_states_identical", a.size() == bb.size() && first_diff == a.size() && !a.empty(),
            fmt("%zu / %zu states over %.3f s of plant time, payload %.1f kg at %.1f s, scripted arm + wheel motion: "
                "q, qd, tau_measured bit-identical in %zu samples%s",
                a.size(), bb.size(), a.empty() ? 0.0 : a.back().first.utime * 1e-6, o.payload, o.payload_at_s,
                first_diff, where.c_str()));
    C.check("lockstep_messages_identical", a.size() == bb.size() && whole_diff == 0,
            fmt("whole encoded STATE messages differing: %zu (holding in %lld samples)", whole_diff,
                static_cast<long long>(hold)));
    const auto wa = readAll<wrench_estimate_t>(wfiles[0]);
    const auto wb = readAll<wrench_estimate_t>(wfiles[1]);
    size_t common = 0, wdiff = 0;
    std::map<int64_t, const std::vector<uint8_t>*> idx;
    for (const auto& w : wb) idx[w.first.state_seq] = &w.second;
    for (const auto& w : wa) {
      const auto it = idx.find(w.first.state_seq);
      if (it == idx.end()) continue;
      ++common;
      wdiff += *it->second != w.second;
    }
    // Every state has its estimate in both runs (the wrench sync makes skipping impossible unless the observer
    // stalled for wrench_sync_s, which is then reported as the failure it is), and the estimates are identical.
    const size_t skipped_a = a.size() > wa.size() ? a.size() - wa.size() : 0;
    const size_t skipped_b = bb.size() > wb.size() ? bb.size() - wb.size() : 0;
    C.check("observer_saw_every_state", skipped_a == 0 && skipped_b == 0 && cl.wrenchSyncTimeouts() == 0,
            fmt("%zu / %zu estimates for %zu / %zu states (missing %zu / %zu); %lld states answered after waiting "
                "%.1f s for the previous estimate",
                wa.size(), wb.size(), a.size(), bb.size(), skipped_a, skipped_b,
                static_cast<long long>(cl.wrenchSyncTimeouts()), o.wrench_sync_s));
    C.check("observer_estimates_identical", common > 0 && common == a.size() && common == bb.size() && wdiff == 0,
            fmt("%zu estimates for the same state in both runs (of %zu states), %zu differ bit-wise", common, a.size(),
                wdiff));
    for (const auto& e : cl.exits()) C.info("process_exit", e);
  } catch (const std::exception& e) {
    std::cerr << "cocarry-plant-determinism: " << e.what() << std::endl;
    return 2;
  }
  return C.finish("cocarry-plant-determinism");
}

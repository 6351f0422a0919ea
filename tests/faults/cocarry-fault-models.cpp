// cocarry-fault-models: GMM model ingestion by a running controller, over the bus (needs a plant so that the
// controller ticks and publishes TASK_STATUS, whose model_versions show the model in use per stage).
//
// Steps (each checked; exit 1 on the first failure, naming it):
//  1. valid lift / carry / lower v10                  -> in use: 10,10,10
//  2. valid lift v5 (older)                           -> still 10 (never the reverse)
//  3. lift v11 failing bus validation (covariance not positive definite)
//                                                     -> still 10; the controller's HEALTH counts it rejected_invalid
//  4. lift v12 with a valid hash and an absurd count  -> still 10; counted rejected_decode
//  5. lift v13 passing bus validation but not learning::GmmModel::validate (input and output index the same dim)
//                                                     -> still 10; FAULT model_rejected from cocarry-controller
//  6. valid carry v14                                 -> carry 14; model_rejected cleared
//  7. lift v15 that GmmModel accepts but the reproduction policy refuses (lift without stiffness)
//                                                     -> still 10; FAULT model_rejected again
//  8. valid lift v16                                  -> lift 16 (newer replaces)
//  9. a burst of N valid lower models v100..v100+N-1 in one go
//                                                     -> lower = v100+N-1, and the controller counted all N accepted
//                                                        (bulk channel: none dropped silently)
#include <CLI/CLI.hpp>
#include <chrono>
#include <functional>
#include <iostream>
#include <thread>

#include "cocarry/bus/cli.hpp"
#include "cocarry/bus/health.hpp"
#include "cocarry/bus/inbox.hpp"
#include "fault_messages.hpp"

using namespace cocarry;
using namespace cocarry::faults;

int main(int argc, char** argv) {
  CLI::App app{"cocarry-fault-models: model ingestion by the controller over the bus"};
  bus::BusOptions bus_opt;
  int burst = 200;
  double step_timeout_s = 4.0;
  bus::addBusOptions(app, bus_opt);
  app.add_option("--burst", burst, "models in the burst of step 9")->capture_default_str();
  app.add_option("--step-timeout-s", step_timeout_s)->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    bus::Bus bus(bus_opt);
    bus::ProcessMonitor mon(bus, "cocarry-fault-models");
    bus::installStopSignals();
    const auto& ch = bus.channels();
    task_status_t status{};
    bool have_status = false;
    int64_t status_count = 0;
    health_t ctl_health{};
    int64_t health_count = 0;
    std::vector<fault_t> faults;
    bus::Inbox<task_status_t> st(bus, mon, ch.task_status, bus::InboxOptions{1000, false}, [&](const task_status_t& m) {
      status = m;
      have_status = true;
      ++status_count;
    });
    bus::Inbox<health_t> hl(bus, mon, ch.health, bus::InboxOptions{1000, false}, [&](const health_t& h) {
      if (h.process == "cocarry-controller") {
        ctl_health = h;
        ++health_count;
      }
    });
    bus::Inbox<fault_t> fl(bus, mon, ch.fault, bus::InboxOptions{1000, false}, [&](const fault_t& f) {
      if (f.source == "cocarry-controller" && f.code == fault_t::REASON_MODEL_REJECTED) {
        faults.push_back(f);
        std::cout << "models: FAULT " << f.reason << (f.active ? " raised: " : " cleared: ") << f.detail << std::endl;
      }
    });
    const auto waitFor = [&](const std::function<bool()>& ok, double s) {
      const int64_t end = bus::monotonicUs() + static_cast<int64_t>(s * 1e6);
      while (bus::monotonicUs() < end && !bus::stopFlag()) {
        bus.handleOnce(5);
        mon.tick();
        if (ok()) return true;
      }
      return ok();
    };
    const auto versions = [&] {
      return std::to_string(status.model_versions[0]) + "," + std::to_string(status.model_versions[1]) + "," +
             std::to_string(status.model_versions[2]);
    };
    const auto modelStats = [&](int64_t& acc, int64_t& dec, int64_t& inv) {
      acc = dec = inv = 0;
      for (int i = 0; i < ctl_health.num_channels; ++i)
        if (ctl_health.channels[static_cast<size_t>(i)] == ch.gmm_model) {
          acc = ctl_health.accepted[static_cast<size_t>(i)];
          dec = ctl_health.rejected_decode[static_cast<size_t>(i)];
          inv = ctl_health.rejected_invalid[static_cast<size_t>(i)];
        }
    };
    // HEALTH is published at 1 Hz: wait for the next one after an action.
    const auto freshHealth = [&] {
      const int64_t n = health_count;
      return waitFor([&] { return health_count > n; }, 2.5);
    };
    int failures = 0;
    const auto check = [&](bool ok, const std::string& what) {
      std::cout << (ok ? "models: ok: " : "FAIL: ") << what << " (in use: " << versions() << ")" << std::endl;
      if (!ok) ++failures;
      return ok;
    };
    int64_t sent = 0;  // GMM_MODEL messages published (nothing else publishes on it here)
    const auto pub = [&](const gmm_model_t& m) {
      bus.publish(ch.gmm_model, m);
      ++sent;
    };
    const auto pubRaw = [&](const std::vector<uint8_t>& b) {
      bus.lcm().publish(ch.gmm_model, b.data(), static_cast<unsigned>(b.size()));
      ++sent;
    };
    int64_t gmm_base = 0;  // the controller's GMM_MODEL count (accepted + rejected) before the first message
    const auto gmmTaken = [&] {
      int64_t a, d, i;
      modelStats(a, d, i);
      return a + d + i - gmm_base;
    };
    const auto inUse = [&](int64_t a, int64_t b, int64_t c) {
      return have_status && status.model_versions[0] == a && status.model_versions[1] == b &&
             status.model_versions[2] == c;
    };
    // "Still in use": a fixed pause proves nothing on a busy machine (the controller may not have read the message
    // yet, and a model it took later would be missed). Wait until the controller's own HEALTH counts every message
    // sent so far on GMM_MODEL (accepted + rejected), then for a TASK_STATUS published after that HEALTH, and judge
    // the versions it reports. Bounded by --step-timeout-s (4 s: four HEALTH periods), which only a controller that
    // never takes the message reaches, and that is a failure.
    const auto stays = [&](int64_t a, int64_t b, int64_t c) {
      if (!waitFor([&] { return gmmTaken() >= sent; }, step_timeout_s)) {
        std::cout << "models: the controller's HEALTH counts " << gmmTaken() << " GMM_MODEL messages of " << sent
                  << " sent within " << step_timeout_s << " s" << std::endl;
        return false;
      }
      const int64_t n = status_count;
      waitFor([&] { return status_count > n + 1; }, step_timeout_s);
      return status_count > n + 1 && inUse(a, b, c);
    };
    const auto modelFaults = [&](bool active) {
      int n = 0;
      for (const auto& f : faults) n += (f.active != 0) == active;
      return n;
    };

    if (!check(waitFor([&] { return have_status && health_count > 0; }, 10.0),
               "controller is ticking (TASK_STATUS, HEALTH)"))
      return 1;
    check(inUse(-1, -1, -1), "no model in use at start");
    int64_t acc0, dec0, inv0;
    modelStats(acc0, dec0, inv0);
    gmm_base = acc0 + dec0 + inv0;

    // 1
    pub(stageModel(1, 10));
    pub(stageModel(2, 10));
    pub(stageModel(3, 10));
    check(waitFor([&] { return inUse(10, 10, 10); }, step_timeout_s), "1. valid lift/carry/lower v10 accepted");
    // 2
    pub(stageModel(1, 5));
    check(stays(10, 10, 10), "2. older valid lift v5 ignored");
    // 3
    gmm_model_t bad = stageModel(1, 11);
    bad.covariances[0][0] = -1.0;
    pub(bad);
    check(stays(10, 10, 10), "3. lift v11 with a covariance that is not positive definite refused");
    // 4
    auto absurd = encode(stageModel(1, 12));
    putI32(absurd, countOffsets(stageModel(1, 12))[1], 0x7fffffffu);  // num_components
    pubRaw(absurd);
    check(stays(10, 10, 10), "4. lift v12 with num_components 0x7fffffff refused");
    freshHealth();
    int64_t acc1, dec1, inv1;
    modelStats(acc1, dec1, inv1);
    check(inv1 >= inv0 + 1 && dec1 >= dec0 + 1,
          "3-4. controller HEALTH counts them: GMM_MODEL rejected_invalid " + std::to_string(inv0) + " -> " +
              std::to_string(inv1) + ", rejected_decode " + std::to_string(dec0) + " -> " + std::to_string(dec1));
    // 5
    gmm_model_t overlap = stageModel(1, 13);
    overlap.outputs = {0};  // input 0 is also the output: passes the bus check (indices in range), not GmmModel
    pub(overlap);
    check(waitFor([&] { return modelFaults(true) >= 1; }, step_timeout_s) && stays(10, 10, 10),
          "5. lift v13 with input = output refused with FAULT model_rejected");
    // 6
    pub(stageModel(2, 14));
    check(waitFor([&] { return inUse(10, 14, 10) && modelFaults(false) >= 1; }, step_timeout_s),
          "6. valid carry v14 accepted, model_rejected cleared");
    // 7
    gmm_model_t no_k = stageModel(1, 15);
    no_k.num_stiffness = 0;
    no_k.stiffness.clear();
    pub(no_k);
    check(waitFor([&] { return modelFaults(true) >= 2; }, step_timeout_s) && stays(10, 14, 10),
          "7. lift v15 without stiffness refused by the reproduction policy (FAULT model_rejected)");
    // 8
    pub(stageModel(1, 16));
    check(waitFor([&] { return inUse(16, 14, 10); }, step_timeout_s), "8. newer valid lift v16 replaces v10");
    // 9
    freshHealth();
    int64_t acc2, dec2, inv2;
    modelStats(acc2, dec2, inv2);
    for (int i = 0; i < burst; ++i) pub(stageModel(3, 100 + i));
    const int64_t last = 100 + burst - 1;
    check(waitFor([&] { return inUse(16, 14, last); }, step_timeout_s),
          "9. burst of " + std::to_string(burst) + " lower models: the newest (v" + std::to_string(last) + ") in use");
    freshHealth();
    freshHealth();
    int64_t acc3, dec3, inv3;
    modelStats(acc3, dec3, inv3);
    check(acc3 - acc2 == burst, "9. controller accepted " + std::to_string(acc3 - acc2) + " of the " +
                                    std::to_string(burst) + " burst models (none dropped silently)");
    std::cout << (failures ? "models: FAILED" : "models: all checks passed") << std::endl;
    return failures ? 1 : 0;
  } catch (const std::exception& e) {
    std::cerr << "cocarry-fault-models: " << e.what() << std::endl;
    return 2;
  }
}

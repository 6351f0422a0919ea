#include "cocarry/tools/pipeline/pipeline.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>

#include "cocarry/bus/cli.hpp"
#include "cocarry/tools/launch/process_group.hpp"
#include "cocarry/tools/pipeline/stages.hpp"
#include "cocarry/tools/session/session.hpp"

namespace cocarry::pipeline {

namespace {

std::string statusFile(const PipelineOptions& opt, double m) {
  return opt.out_dir + "/run_status_" + payloadTag(m) + ".json";
}

std::string partnerStatusFile(const PipelineOptions& opt, double m, int c) {
  return opt.out_dir + "/run_status_" + payloadTag(m) + "_partner_" + std::to_string(c) + ".json";
}

/// One payload's demonstrations, training and reproduction on `ctx`'s bus.
nlohmann::json runPayload(const StageContext& ctx, const RunPlan& plan, double m, const std::string& scenario) {
  const PayloadRun run = payloadRun(ctx.opt, m, scenario);
  demonstrate(ctx, plan, run);
  train(ctx.opt, plan, run);
  nlohmann::json entry = plan.with_goals && !ctx.opt.single_frame
                             ? nlohmann::json{{"payload_kg", run.m}, {"reproduction_skipped", true}}
                             : reproduce(ctx, plan, run);
  if (plan.with_partner && ctx.opt.worker_partner == -1) entry["partner"] = reproducePartner(ctx, plan, run);
  if (plan.with_goals) entry["goals"] = reproduceGoals(ctx, plan, run);
  return entry;
}

/// The workers of a parallel run: each payload is this program again (`--worker-payload`), in a private network
/// namespace of its own (cocarry-netns --fresh), so the payloads' loops never hear each other and each loop's
/// processes wake only for their own traffic. At most `jobs` run at once; a worker that fails ends the run with its
/// payload named (its own message, on the shared stderr, says why), and the others are stopped.
class Workers {
  // A stopped worker stops its own session first (lcm-logger alone may take its 30 s writing the backlog): killed
  // earlier, it would leave its processes running in its namespace.
  static constexpr launch::StopPolicy kWorkerStop{45.0, 10.0};

 public:
  Workers(const PipelineOptions& opt, size_t jobs)
      : opt_(opt), jobs_(jobs > 0 ? jobs : std::max<size_t>(1, std::thread::hardware_concurrency())), g_(kWorkerStop) {}
  /// Queues payload m's worker (`extra`: further internal options). `on_done` runs when it has ended successfully
  /// (it may queue more workers).
  void add(double m, const std::string& scenario, const std::vector<std::string>& extra, const std::string& name,
           std::function<void()> on_done = {}) {
    std::vector<std::string> argv = {session::binDir() + "/cocarry-netns", "--fresh", "--",
                                     session::binDir() + "/cocarry-run"};
    argv.insert(argv.end(), opt_.argv.begin() + 1, opt_.argv.end());
    for (const std::string& a :
         {std::string("--out"), opt_.out_dir, std::string("--worker-payload"), std::to_string(m)})
      argv.push_back(a);
    if (!scenario.empty()) {  // else the worker prepares its start itself
      argv.push_back("--worker-scenario");
      argv.push_back(scenario);
    }
    argv.insert(argv.end(), extra.begin(), extra.end());
    const int id = g_.add(name, argv);
    done_[id] = std::move(on_done);
    pending_.push_back(id);
    fill();
  }
  /// Waits for every worker; throws when one fails or the run is interrupted.
  void wait() {
    while (running_ > 0 || !pending_.empty()) {
      for (const auto& e : g_.poll()) {
        --running_;
        if (!e.status.success())
          throw std::runtime_error("payload " + e.name.substr(e.name.find(' ') + 1) + " failed: its worker (" + e.name +
                                   ") ended with " + e.status.describe());
        for (auto& [id, f] : done_)
          if (g_.name(id) == e.name && f) {
            std::function<void()> run = std::move(f);
            f = nullptr;
            run();
          }
      }
      fill();
      if (bus::stopFlag()) throw std::runtime_error("interrupted");
      usleep(20000);
    }
  }

 private:
  void fill() {
    while (!pending_.empty() && running_ < jobs_) {
      g_.start(pending_.front());
      pending_.erase(pending_.begin());
      ++running_;
    }
  }
  const PipelineOptions& opt_;
  size_t jobs_;
  size_t running_ = 0;
  launch::ProcessGroup g_;
  std::vector<int> pending_;
  std::map<int, std::function<void()>> done_;
};

}  // namespace

int runPipeline(const PipelineOptions& opt) {
  const auto t_start = std::chrono::steady_clock::now();
  // Every process of the run (and lcm-logger) is on this bus.
  std::string warning;
  const std::string url = bus::resolveUrl(bus::BusOptions{opt.lcm_url, opt.allow_network, ""}, &warning);
  setenv("LCM_DEFAULT_URL", url.c_str(), 1);
  bus::Bus bus(bus::BusOptions{url, opt.allow_network, ""});
  bus::ProcessMonitor mon(bus, "cocarry-run");
  const StageContext ctx{opt, bus, mon, bus::withRecvBuffer(bus.url(), opt.logger_recv_buf_bytes)};

  if (opt.worker_payload > 0) {
    const RunPlan plan = workerPlan(opt);
    const std::string scenario =
        opt.worker_scenario.empty() ? prepare(ctx, plan).at(opt.worker_payload) : opt.worker_scenario;
    if (opt.worker_partner >= 0) {  // one case of the partner suite, on the payload's trained models
      const PayloadRun run = payloadRun(opt, opt.worker_payload, scenario);
      const nlohmann::json cases = reproducePartner(ctx, plan, run, opt.worker_partner);
      std::ofstream(partnerStatusFile(opt, opt.worker_payload, opt.worker_partner)) << cases.dump(2) << "\n";
      return 0;
    }
    const nlohmann::json status = runPayload(ctx, plan, opt.worker_payload, scenario);
    std::ofstream(statusFile(opt, opt.worker_payload)) << status.dump(2) << "\n";
    return 0;
  }

  const RunPlan plan = planRun(opt);
  if (opt.plan_only) {
    std::cout << "cocarry-run plan: " << plan.payloads.size() << " payload(s), " << plan.demos
              << " demonstration(s) each, scenario "
              << (opt.scenario.empty() ? sim::defaultScenarioPath() : opt.scenario) << std::endl;
    for (double m : plan.payloads) {
      const std::string why = preparationWhy(opt, plan, m);
      std::cout << "  payload " << m << " kg: "
                << (needsPreparation(opt, plan, m)
                        ? "starts from the null-space optimum (" + (why.empty() ? "--prepare always" : why) + ")"
                        : "starts from the scenario's start configuration")
                << (opt.reuse_demos && opt.prepare_load == "auto" ? "; as its kept demonstrations"
                    : preparesForFullLoad(opt, plan, m)           ? "; judged by the whole load"
                                                                  : "; judged by its share")
                << (isPartnerPayload(plan, m) ? "; partner suite " + plan.partner.source : "") << std::endl;
    }
    if (plan.with_partner)
      for (const PartnerCase& c : plan.partner.cases) std::cout << "  partner case " << c.name << std::endl;
    return 0;
  }
  // --jobs 1, or one payload without a partner suite: in this namespace, on this bus (where a tool started beside
  // cocarry-run can watch). A partner suite's cases are independent runs on the trained models: they run as workers.
  const bool serial = opt.jobs == 1 || (plan.payloads.size() == 1 && !plan.with_partner);
  nlohmann::json summary = nlohmann::json::array();
  std::cout << "cocarry-run: " << plan.payloads.size() << " payload(s), " << plan.demos
            << " demonstration(s) each, clock " << opt.clock << ", bus " << url << ", "
            << (serial ? std::string("one payload at a time")
                       : (opt.jobs == 0
                              ? std::to_string(std::max(1u, std::thread::hardware_concurrency())) + " (one per core)"
                              : std::to_string(opt.jobs)) +
                             " at once (payloads, partner cases), each in its own network namespace")
            << ", run folder " << opt.out_dir << std::endl;
  if (serial) {
    const std::map<double, std::string> scenario_of = prepare(ctx, plan);
    for (double m : plan.payloads) summary.push_back(runPayload(ctx, plan, m, scenario_of.at(m)));
  } else {
    // One process group per process (launch::ProcessGroup reaps with waitpid(-1)): nothing else starts processes
    // here while the workers run. So a single payload that needs the null-space reconfiguration (prepare) does it in
    // its own worker (no --worker-scenario), beside the others; several are prepared here first, once.
    int to_prepare = 0;
    for (double m : plan.payloads) to_prepare += needsPreparation(opt, plan, m);
    std::map<double, std::string> scenario_of;
    if (to_prepare > 1) scenario_of = prepare(ctx, plan);
    Workers w(opt, static_cast<size_t>(opt.jobs));
    const int n_cases = plan.with_partner ? static_cast<int>(plan.partner.cases.size()) : 0;
    std::map<double, bool> split;  // payloads whose partner cases run as workers of their own
    for (double m : plan.payloads) {
      std::filesystem::remove(statusFile(opt, m));
      for (int c = 0; c < n_cases; ++c) std::filesystem::remove(partnerStatusFile(opt, m, c));
    }
    for (double m : plan.payloads) {
      const std::string scenario = scenario_of.count(m)             ? scenario_of.at(m)
                                   : needsPreparation(opt, plan, m) ? ""
                                                                    : plan.scenario_file;
      // The partner suite's cases are independent reproductions on the payload's models: once it has trained and
      // reproduced, each case is a worker of its own, queued behind the payloads not yet started (each of those is a
      // long chain: demonstrations, training, reproduction), so the short cases fill the cores at the end instead of
      // running one after another. A payload that prepares its own start keeps its cases.
      split[m] = isPartnerPayload(plan, m) && !scenario.empty() && n_cases > 0;
      if (!split[m]) {
        w.add(m, scenario, {}, "cocarry-run " + payloadTag(m));
        continue;
      }
      w.add(m, scenario, {"--worker-partner", "-2"}, "cocarry-run " + payloadTag(m), [&w, &plan, m, scenario, n_cases] {
        for (int c = 0; c < n_cases; ++c)
          w.add(m, scenario, {"--worker-partner", std::to_string(c)},
                "cocarry-run " + payloadTag(m) + " partner " + plan.partner.cases[static_cast<size_t>(c)].name);
      });
    }
    w.wait();
    for (double m : plan.payloads) {
      std::ifstream f(statusFile(opt, m));
      if (!f) throw std::runtime_error("payload " + payloadTag(m) + ": its worker wrote no " + statusFile(opt, m));
      nlohmann::json entry = nlohmann::json::parse(f);
      std::filesystem::remove(statusFile(opt, m));
      if (split[m]) {
        entry["partner"] = nlohmann::json::array();
        for (int c = 0; c < n_cases; ++c) {
          const std::string file = partnerStatusFile(opt, m, c);
          std::ifstream pf(file);
          if (!pf) throw std::runtime_error("payload " + payloadTag(m) + ": its partner worker wrote no " + file);
          for (const auto& e : nlohmann::json::parse(pf)) entry["partner"].push_back(e);
          std::filesystem::remove(file);
        }
      }
      summary.push_back(entry);
    }
  }
  return report(opt, summary, t_start);
}

}  // namespace cocarry::pipeline

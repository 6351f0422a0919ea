#include "pipeline/pipeline.hpp"

#include <chrono>
#include <iostream>
#include <map>

#include "pipeline/stages.hpp"

namespace cocarry::pipeline {

int runPipeline(const PipelineOptions& opt) {
  const auto t_start = std::chrono::steady_clock::now();
  const RunPlan plan = planRun(opt);
  std::cout << "cocarry-run: " << plan.payloads.size() << " payload(s), " << plan.demos
            << " demonstration(s) each, clock " << opt.clock << ", run folder " << opt.out_dir << std::endl;

  bus::Bus bus(bus::BusOptions{opt.lcm_url, opt.allow_network, ""});
  bus::ProcessMonitor mon(bus, "cocarry-run");
  const StageContext ctx{opt, bus, mon, bus::withRecvBuffer(bus.url(), opt.logger_recv_buf_bytes)};
  const std::map<double, std::string> scenario_of = prepare(ctx, plan);
  nlohmann::json summary = nlohmann::json::array();
  for (double m : plan.payloads) {
    const PayloadRun run = payloadRun(opt, m, scenario_of.at(m));
    demonstrate(ctx, plan, run);
    train(opt, plan, run);
    nlohmann::json entry = reproduce(ctx, plan, run);
    if (plan.with_partner) entry["partner"] = reproducePartner(ctx, plan, run);
    summary.push_back(entry);
  }
  return report(opt, summary, t_start);
}

}  // namespace cocarry::pipeline

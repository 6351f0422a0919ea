#pragma once
// The stages of cocarry-run, each with its inputs and outputs explicit: plan (validation), prepare,
// demonstrate, train, reproduce, report. runPipeline (pipeline.cpp) chains them; each throws with the reason when
// it fails.
#include <chrono>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cocarry/bus/bus.hpp"
#include "cocarry/bus/health.hpp"
#include "cocarry/sim/scenario.hpp"
#include "cocarry/tools/pipeline/goal_set.hpp"
#include "cocarry/tools/pipeline/partner_suite.hpp"
#include "cocarry/tools/pipeline/pipeline.hpp"

namespace cocarry::pipeline {

/// A run's options resolved against its scenario and checked, before anything moves.
struct RunPlan {
  sim::Scenario scenario;
  std::vector<double> payloads;
  int demos = 0;
  int64_t seed0 = 0;          // demonstration seed base
  std::string scenario_file;  // absolute path of the run folder's scenario.yaml
  bool with_partner = false;  // --partner given
  PartnerSuite partner;       // its suite (payloads resolved: each among `payloads`)
  bool with_goals = false;    // --goals given
  GoalSet goals;              // its goal set (payload resolved: among `payloads`)
};

/// Validation: the options against the scenario (--prepare, lift height within reach, each payload within the
/// plant's range and, unless it may be prepared, within the robot's capability; --reuse-demos: the same scenario
/// as the kept demonstrations). Creates the run folder and writes scenario.yaml there (not with --plan-only).
RunPlan planRun(const PipelineOptions& opt);
/// A worker's plan: the parent's (planRun) without writing anything; the payload is opt.worker_payload.
RunPlan workerPlan(const PipelineOptions& opt);
/// Whether payload m starts from the null-space optimum (prepare): --prepare always, or auto and the scenario's start
/// configuration cannot hold it, or holds its load (nearLimit: --prepare-load) near a joint's limit.
bool needsPreparation(const PipelineOptions& opt, const RunPlan& plan, double m);
/// Why payload m starts from the null-space optimum ("" if it does not need to: --prepare always gives "").
std::string preparationWhy(const PipelineOptions& opt, const RunPlan& plan, double m);
/// A payload's folder and file tag: "<m>kg".
std::string payloadTag(double m);
/// Whether the run's partner suite reproduces payload m.
bool isPartnerPayload(const RunPlan& plan, double m);
/// Whether --prepare auto judges payload m's start by all of it (a partner who may let go) rather than the robot's
/// share: --prepare-load full, or auto and the partner suite has a case in which the partner lets go at m.
bool preparesForFullLoad(const PipelineOptions& opt, const RunPlan& plan, double m);

/// What the stages that start processes on the bus share.
struct StageContext {
  const PipelineOptions& opt;
  bus::Bus& bus;
  bus::ProcessMonitor& mon;
  std::string logger_url;  // the bus URL with lcm-logger's receive buffer
};

/// Preparation: the scenario file each payload's trials start from. A payload the start configuration cannot hold
/// (or every payload, --prepare always) starts from the configuration the null-space reconfiguration reached
/// (scenario_prepared.yaml, computed once); every other payload from the plan's scenario file.
std::map<double, std::string> prepare(const StageContext& ctx, const RunPlan& plan);

/// One payload's trials and where they write (logs/<m>kg, models/<m>kg, csv/<m>kg under the run folder).
struct PayloadRun {
  double m = 0;          // payload [kg]
  std::string tag;       // "<m>kg"
  std::string scenario;  // scenario file its trials start from
  std::string logs, models, csv;
};
/// The payload's folders, created.
PayloadRun payloadRun(const PipelineOptions& opt, double m, const std::string& scenario);

/// Demonstrations: `plan.demos` runs of the admittance controller with the scripted demonstrator, each recorded by
/// lcm-logger to run.logs/demo_<i>.lcmlog and exported to CSV (--reuse-demos: the kept logs are checked instead).
void demonstrate(const StageContext& ctx, const RunPlan& plan, const PayloadRun& run);

/// Training: cocarry-learner on every log in run.logs, models to run.models.
void train(const PipelineOptions& opt, const RunPlan& plan, const PayloadRun& run);

/// Reproduction: the learned models driving the controller with the reproduction's user; the log goes to
/// logs/reproduction_<m>kg.lcmlog and CSV. Returns the payload's entry of run_status.json.
nlohmann::json reproduce(const StageContext& ctx, const RunPlan& plan, const PayloadRun& run);

/// Partner suite: for each case of plan.partner, a reproduction like reproduce()'s with the scenario of `run` plus the
/// case's partner: block (written to scenario_partner_<case>_<m>kg.yaml), logged to logs/partner_<case>_<m>kg.lcmlog
/// and csv/<m>kg/partner_<case>_*.csv. Returns the entries of run_status.json's "partner" list (none when `run` is
/// not one of the suite's payloads).
nlohmann::json reproducePartner(const StageContext& ctx, const RunPlan& plan, const PayloadRun& run,
                                int only_case = -1);

/// Goals (--goals): for each test goal of plan.goals, when `run` is the goal set's payload: a reference
/// demonstration to it (evaluation only: logs/goal_ref_<j>_<m>kg.lcmlog, never trained on; csv stem goal_ref_<j>)
/// and a reproduction with the TP carry published and cocarry-perception observing a marker at the flange's start
/// plus the goal (csv stem goal_<j>; a jump moves the marker by SIM_CONTROL during the carry). Returns the entries of
/// run_status.json's "goals" list (none when `run` is not the goal set's payload).
nlohmann::json reproduceGoals(const StageContext& ctx, const RunPlan& plan, const PayloadRun& run);

/// Report: writes run_status.json and runs tools/plots/report.py on the run folder. Returns its exit code (0 every
/// target met, 3 a target missed); throws if it could not run or was killed.
int report(const PipelineOptions& opt, const nlohmann::json& summary, std::chrono::steady_clock::time_point t_start);

}  // namespace cocarry::pipeline

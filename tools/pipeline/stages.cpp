#include "cocarry/tools/pipeline/stages.hpp"

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <cocarry/fault_t.hpp>
#include <cocarry/ground_truth_t.hpp>
#include <cocarry/sim_control_t.hpp>
#include <cocarry/task_status_t.hpp>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

#include "cocarry/bus/cli.hpp"
#include "cocarry/control/goal_tracker.hpp"
#include "cocarry/model/arm_kinematics.hpp"
#include "cocarry/processes/logger/csv_export.hpp"
#include "cocarry/tools/experiment/force_capability.hpp"
#include "cocarry/tools/pipeline/process_runner.hpp"
#include "cocarry/tools/session/session.hpp"
#include "cocarry/util/limits.hpp"
#include "cocarry/util/vocabulary.hpp"

namespace cocarry::pipeline {
namespace fs = std::filesystem;

namespace {

std::string fmt(double v, int p = 3) {
  std::ostringstream o;
  o << std::setprecision(p) << v;
  return o.str();
}

double wallSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// The robot model a scenario's plant uses (the project URDF unless the scenario names another).
RobotModel scenarioModel(const sim::Scenario& sc) {
  return RobotModel::load(sc.plant.urdf.empty() ? defaultUrdfPath() : sc.plant.urdf);
}

namespace {
/// Holding payload m's share at the scenario's start configuration: the largest |tau_i| / limit_i, its joint (0-6)
/// and torque [N m].
struct StartLoad {
  double ratio = 0, tau = 0, limit = 0;
  int joint = 0;
};
StartLoad startLoad(const sim::Scenario& sc, double m, bool full = false) {
  const RobotModel model = scenarioModel(sc);
  const ArmKinematics arm(model);
  const double share = full ? 1.0 : 1.0 - sc.plant.people.user_weight_share;
  const Vector7d tau = arm.gravityTorques(sc.plant.q_init.tail<7>(), GravityOptions{true, share * m, sc.plant.gravity});
  StartLoad l;
  for (int i = 0; i < 7; ++i) {
    const double r = std::abs(tau[i]) / model.joints[i].effort_limit;
    if (r > l.ratio) l = StartLoad{r, std::abs(tau[i]), model.joints[i].effort_limit, i};
  }
  return l;
}
}  // namespace

/// Why the robot cannot hold payload m at the scenario's start configuration ("" if it can): its motors carry its
/// share of the object at the tool point while the learned force drives it.
std::string infeasibility(const sim::Scenario& sc, double m) {
  if (!(m > 0) || m > kMaxObjectMass)
    return "payload " + fmt(m) + " kg: the plant takes 0 < m <= " + fmt(kMaxObjectMass) + " kg";
  const StartLoad l = startLoad(sc, m);
  if (l.ratio >= 1.0)
    return "payload " + fmt(m) + " kg is beyond the robot's capability: holding its share (" +
           fmt((1.0 - sc.plant.people.user_weight_share) * m) + " kg) at the start configuration needs " + fmt(l.tau) +
           " N m at joint " + std::to_string(l.joint + 1) + ", limit " + fmt(l.limit) + " N m";
  return "";
}
}  // namespace

bool isPartnerPayload(const RunPlan& plan, double m) {
  if (!plan.with_partner) return false;
  for (double p : plan.partner.payloads_kg)
    if (std::abs(p - m) < 1e-9) return true;
  return false;
}

bool preparesForFullLoad(const PipelineOptions& opt, const RunPlan& plan, double m) {
  if (opt.prepare_load == "full") return true;
  if (opt.prepare_load != "auto" || !isPartnerPayload(plan, m)) return false;
  for (const PartnerCase& c : plan.partner.cases)
    for (const sim::PartnerBehaviour& b : c.behaviours)
      if (b.kind == sim::PartnerKind::Release) return true;
  return false;
}

namespace {

/// Why --prepare auto prepares payload m although the start configuration can hold it ("" if it does not): its load
/// there (its share, or all of it: preparesForFullLoad) is at --prepare-torque-ratio of a joint's limit or more.
std::string nearLimit(const PipelineOptions& opt, const RunPlan& plan, double m) {
  if (!(m > 0) || m > kMaxObjectMass) return "";
  const bool full = preparesForFullLoad(opt, plan, m);
  const StartLoad l = startLoad(plan.scenario, m, full);
  if (l.ratio < opt.prepare_torque_ratio || (!full && l.ratio >= 1.0)) return "";
  const std::string why_full = opt.prepare_load == "full"
                                   ? "(--prepare-load full)"
                                   : "(--prepare-load auto: the partner suite lets go at " + fmt(m) + " kg)";
  return "payload " + fmt(m) + " kg: holding " + (full ? "all of it " + why_full : "its share") +
         " at the start configuration takes " + fmt(l.tau) + " N m at joint " + std::to_string(l.joint + 1) + ", " +
         fmt(l.ratio, 3) + " of its limit (--prepare-torque-ratio " + fmt(opt.prepare_torque_ratio) +
         (full ? ": were the partner to let go" : ": the lift's own push and the object's motion need the rest") + ")";
}

/// Refuses lift heights out of the arm's reach, before anything moves.
void checkReach(const sim::Scenario& sc) {
  const RobotModel model = scenarioModel(sc);
  const ArmKinematics arm(model);
  const Vector7d q = sc.plant.q_init.tail<7>();
  // Lift height: the flange must stay within the arm's reach from the shoulder (joint 2).
  ArmState s;
  arm.forward(q, s);
  double reach = 0;
  for (int i = 2; i < 7; ++i) reach += (s.joint_pos[i] - s.joint_pos[i - 1]).norm();
  reach += (s.flange.translation() - s.joint_pos[6]).norm();
  const Eigen::Vector3d top = s.flange.translation() + Eigen::Vector3d(0, 0, sc.plant.script.lift_height);
  if ((top - s.joint_pos[1]).norm() > 0.95 * reach)
    throw std::runtime_error("lift height " + fmt(sc.plant.script.lift_height) + " m is out of the arm's reach (" +
                             fmt(reach) + " m from the shoulder)");
}

/// The stock lcm-logger, recording one file. Its subscription queue is LCM's default 30 messages, which it cannot
/// change: descheduled for ~1 ms under a lockstep run's ~30 000 messages/s, it drops. So it runs at a higher
/// priority (nice -10; as root, else GNU nice warns and runs it unchanged) and with a 4 MB socket buffer. The learner
/// counts what is missing anyway. (Debian's lcm-logger 1.3.1 lists -l but refuses it: --lcm-url= works.)
std::vector<std::string> loggerArgv(const PipelineOptions& opt, const std::string& url, const std::string& file) {
  if (opt.recorder == "cocarry-logger") {
    std::vector<std::string> a = {
        "nice", "-n", "-10", session::binDir() + "/cocarry-logger", "record", "--url", url, "--out", file, "--force"};
    if (opt.allow_network) a.push_back("--allow-network");  // a ttl > 0 URL (two hosts), as every process gets
    return a;
  }
  return {"nice", "-n", "-10", "lcm-logger", "--quiet", "--lcm-url=" + url, "-f", file};
}

/// lcm-logger writes its backlog after SIGINT, which under load takes seconds: it gets 30 s, and a log whose writer
/// did not end cleanly is an error, not a silently short file.
const launch::StopPolicy kLoggerStop{30.0, 5.0};
void checkLogger(const std::vector<launch::ExitEvent>& ended, const std::string& log, const std::string& recorder) {
  for (const auto& e : ended)
    if (e.name == recorder && !e.status.success() && !(e.status.signaled && e.status.signal == SIGINT))
      throw std::runtime_error(recorder + " did not finish writing " + log + ": " + e.status.describe());
}

/// Each channel of `log` to <dir>/<stem>_<channel>.npy (named float64 columns, what the reports read) and, with
/// --csv, the same table as <stem>_<channel>.csv, through the logger library's guarded decode path.
// The logs hold the unprefixed channel names (the pipeline runs one robot), which name the files report.py reads.
void exportChannels(const PipelineOptions& opt, const std::string& log, const std::string& dir, const std::string& stem,
                    const std::vector<std::string>& channels) {
  std::vector<logger::ExportOptions> opts;
  std::string names;
  for (const auto& ch : channels) {
    logger::ExportOptions o;
    o.log_path = log;
    o.channel = ch;
    if (opt.csv) o.csv_path = dir + "/" + stem + "_" + ch + ".csv";
    o.npy_path = dir + "/" + stem + "_" + ch + ".npy";  // what the reports read (csvload.py)
    opts.push_back(o);
    names += (names.empty() ? "" : ", ") + ch;
  }
  try {
    logger::exportCsvs(opts);  // one pass over the log for every channel
  } catch (const std::exception& e) {
    throw std::runtime_error("exporting " + names + " from " + log + " failed: " + e.what());
  }
}

/// What every cocarry process of the run gets so that it joins the run's bus (two hosts: the URL with ttl=1 and the
/// explicit opt-in); nothing for the host-only default.
std::vector<std::string> busArgs(const PipelineOptions& opt) {
  std::vector<std::string> a;
  if (!opt.lcm_url.empty()) a = {"--lcm-url", opt.lcm_url};
  if (opt.allow_network) a.push_back("--allow-network");
  return a;
}

/// What the control loop's processes (plant, observer, controller) get: on the real-time clock, SCHED_FIFO at
/// opt.rt_priority (the loop's wake-ups are then not delayed by other work on the machine); nothing in lockstep,
/// whose figures do not depend on the loop's pace.
std::vector<std::string> loopArgs(const PipelineOptions& opt) {
  if (opt.clock != "realtime" || opt.rt_priority <= 0) return {};
  return {"--rt-priority", std::to_string(opt.rt_priority)};
}

/// A lockstep run on one core (PipelineOptions::pin_loop); the real-time loop stays where the kernel puts it.
void pinLockstep(const PipelineOptions& opt, session::Session& s) {
  if ((opt.pin_loop == "auto" || opt.pin_loop == "shared") && opt.clock == "lockstep")
    s.pinToOneCore(opt.cpu_lease_dir, opt.pin_loop == "shared");
}

/// " on core N" for a pinned session (the core it ended on), else nothing.
std::string onCore(const session::Session& s) {
  return s.pinnedCpu() >= 0 ? " on core " + std::to_string(s.pinnedCpu()) : "";
}

/// `spec` as a process of the robot's host: in opt.robot_netns when set (`ip netns exec` execs the command in
/// place, so the pid, the signals and the exit status are the process's own).
session::ProcSpec onRobot(const PipelineOptions& opt, session::ProcSpec spec) {
  if (opt.robot_netns.empty()) return spec;
  const std::string local = session::binDir() + "/" + spec.argv[0];
  if (spec.argv[0].find('/') == std::string::npos && access(local.c_str(), X_OK) == 0) spec.argv[0] = local;
  spec.argv.insert(spec.argv.begin(), {"ip", "netns", "exec", opt.robot_netns});
  return spec;
}

/// The run's cocarry-controller: `mode_args`, then the run's k_N and its extra controller arguments.
std::vector<std::string> controllerArgv(const PipelineOptions& opt, const std::vector<std::string>& mode_args) {
  std::vector<std::string> ctl = {"cocarry-controller"};
  ctl.insert(ctl.end(), mode_args.begin(), mode_args.end());
  ctl.push_back("--kn");
  ctl.push_back(fmt(opt.k_n, 6));
  ctl.insert(ctl.end(), opt.controller_args.begin(), opt.controller_args.end());
  const std::vector<std::string> b = busArgs(opt);
  ctl.insert(ctl.end(), b.begin(), b.end());
  const std::vector<std::string> l = loopArgs(opt);
  ctl.insert(ctl.end(), l.begin(), l.end());
  return ctl;
}

/// The run's cocarry-plant for one trial of `run`: the script from t = 0 with `seed`, `people` mode, ending
/// `exit_after_s` after the script.
std::vector<std::string> plantScriptArgv(const PipelineOptions& opt, const PayloadRun& run, const std::string& people,
                                         int64_t seed, double exit_after_s, int monitor_every) {
  return {"cocarry-plant",
          "--monitor-every",
          std::to_string(monitor_every),
          "--scenario",
          run.scenario,
          "--clock",
          opt.clock,
          "--people",
          people,
          "--payload",
          fmt(run.m, 6),
          "--script-start-s",
          "0",
          "--script-seed",
          std::to_string(seed),
          "--exit-after-script-s",
          fmt(exit_after_s, 6)};
}

/// The same on the run's bus.
std::vector<std::string> plantArgv(const PipelineOptions& opt, const PayloadRun& run, const std::string& people,
                                   int64_t seed, double exit_after_s, int monitor_every) {
  std::vector<std::string> argv = plantScriptArgv(opt, run, people, seed, exit_after_s, monitor_every);
  const std::vector<std::string> b = busArgs(opt);
  argv.insert(argv.end(), b.begin(), b.end());
  const std::vector<std::string> l = loopArgs(opt);
  argv.insert(argv.end(), l.begin(), l.end());
  return argv;
}

/// cocarry-observer on the run's bus.
std::vector<std::string> observerArgv(const PipelineOptions& opt) {
  std::vector<std::string> argv = {"cocarry-observer"};
  const std::vector<std::string> b = busArgs(opt);
  argv.insert(argv.end(), b.begin(), b.end());
  const std::vector<std::string> l = loopArgs(opt);
  argv.insert(argv.end(), l.begin(), l.end());
  return argv;
}

/// One demonstration with the script's variation `seed`, recorded to `log` (`label` names it in the progress).
/// `monitor_every`: the plant's --monitor-every (1 where a report reads GROUND_TRUTH).
void recordDemonstration(const StageContext& ctx, const PayloadRun& run, const std::string& log, int64_t seed,
                         const std::string& label, int monitor_every) {
  const PipelineOptions& opt = ctx.opt;
  const auto t0 = std::chrono::steady_clock::now();
  session::Session s(ctx.bus, ctx.mon, 10.0, kLoggerStop);
  pinLockstep(opt, s);
  s.add({opt.recorder, loggerArgv(opt, ctx.logger_url, log), false});
  s.add(onRobot(opt, {"cocarry-controller", controllerArgv(opt, {"--mode", "admittance"})}));
  s.add(onRobot(opt, {"cocarry-observer", observerArgv(opt)}));
  s.add(
      onRobot(opt, {"cocarry-plant", plantArgv(opt, run, "demo", seed, opt.demo_settle_s, monitor_every), true, true}));
  int stage = -1;
  double sim_t = 0;
  bus::Inbox<ground_truth_t> gt(ctx.bus, ctx.mon, bus::Channels().ground_truth, bus::InboxOptions{1, false},
                                [&](const ground_truth_t& g) {
                                  sim_t = g.utime * 1e-6;
                                  if (g.script_stage != stage) {
                                    stage = g.script_stage;
                                    std::cout << "  [" << run.tag << "] " << label << ": " << stageName(stage) << " at "
                                              << fmt(sim_t, 4) << " s" << std::endl;
                                  }
                                });
  s.start();
  if (!s.runUntil([] { return false; }, opt.stage_wall_timeout_s, "cocarry-plant"))
    throw std::runtime_error(label + " (" + run.tag + ") did not finish in " + fmt(opt.stage_wall_timeout_s) + " s");
  const std::string core = onCore(s);
  checkLogger(s.stop(), log, opt.recorder);
  for (const auto& f : s.faults()) std::cout << "    fault: " << f << std::endl;
  std::cout << "  [" << run.tag << "] " << label << " done: " << fmt(sim_t, 4) << " s simulated in "
            << fmt(wallSince(t0), 3) << " s" << core << " -> " << log << std::endl;
}

/// --goals: the goal set's demonstration goals become the scenario's (one demonstration per goal unless
/// --demonstrations says otherwise) and its payload is checked against the run's.
void resolveGoals(const PipelineOptions& opt, RunPlan& plan, bool check_payload) {
  if (opt.goals_file.empty()) return;
  plan.with_goals = true;
  plan.goals = loadGoalSet(opt.goals_file);
  plan.scenario.experiment.demonstration_goals = plan.goals.demonstrate;
  if (opt.demonstrations <= 0) plan.demos = static_cast<int>(plan.goals.demonstrate.size());
  for (int i = 1; i <= static_cast<int>(plan.goals.demonstrate.size()); ++i)
    plan.scenario.experiment.scriptToGoal(plan.scenario.plant.script, i);  // each fits the script (place_dz)
  // Default: the run's first payload (a worker's plan holds only its own: the scenario's or --payloads' first).
  if (plan.goals.payload_kg < 0)
    plan.goals.payload_kg = opt.payloads.empty() ? plan.scenario.experiment.payloads_kg.front() : opt.payloads.front();
  if (!check_payload) return;
  bool found = false;
  for (double p : plan.payloads) found = found || std::abs(p - plan.goals.payload_kg) < 1e-9;
  if (!found)
    throw std::runtime_error("--goals: " + plan.goals.source + " asks for " + fmt(plan.goals.payload_kg) +
                             " kg, which this run does not train");
}

/// A scenario file under the run folder: `base` with `script`.
std::string scenarioWithScript(const PipelineOptions& opt, const std::string& base, const sim::ScriptConfig& script,
                               const std::string& name) {
  sim::Scenario sc = sim::loadScenario(base);
  sc.plant.script = script;
  const std::string file = fs::absolute(opt.out_dir + "/" + name).string();
  std::ofstream(file) << sim::dumpScenario(sc);
  return file;
}

}  // namespace

RunPlan planRun(const PipelineOptions& opt) {
  RunPlan plan;
  plan.scenario = sim::loadScenario(opt.scenario.empty() ? sim::defaultScenarioPath() : opt.scenario);
  const sim::Scenario& sc = plan.scenario;
  plan.payloads = opt.payloads.empty() ? sc.experiment.payloads_kg : opt.payloads;
  plan.demos = opt.demonstrations > 0 ? opt.demonstrations : sc.experiment.demonstrations;
  plan.seed0 = opt.seed >= 0 ? opt.seed : static_cast<int64_t>(sc.experiment.demonstration_seed);
  resolveGoals(opt, plan, true);
  if (!(opt.prepare == "auto" || opt.prepare == "always" || opt.prepare == "never"))
    throw std::runtime_error("prepare must be auto, always or never, not " + opt.prepare);
  checkReach(sc);
  for (double m : plan.payloads)
    if (const std::string why = infeasibility(sc, m);
        !why.empty() && (opt.prepare == "never" || !(m > 0) || m > kMaxObjectMass))
      throw std::runtime_error(why);
  if (!opt.plan_only) fs::create_directories(opt.out_dir);
  if (opt.reuse_demos) {
    // The demonstrations were recorded under the run folder's scenario: it must be the one asked for now.
    const std::string kept = opt.out_dir + "/scenario.yaml";
    if (!fs::exists(kept)) throw std::runtime_error("--reuse-demos: " + kept + " not found (no earlier run there)");
    if (sim::dumpScenario(sim::loadScenario(kept)) != sim::dumpScenario(sc))
      throw std::runtime_error("--reuse-demos: the scenario differs from the one the demonstrations in " + opt.out_dir +
                               " were recorded with");
  }
  if (!opt.partner_suite.empty()) {
    plan.with_partner = true;
    plan.partner = loadPartnerSuite(opt.partner_suite);
    if (plan.partner.payloads_kg.empty()) plan.partner.payloads_kg = {plan.payloads.front()};
    for (double m : plan.partner.payloads_kg) {
      bool found = false;
      for (double p : plan.payloads) found = found || std::abs(p - m) < 1e-9;
      if (!found)
        throw std::runtime_error("--partner: " + plan.partner.source + " asks for " + fmt(m) +
                                 " kg, which this run does not train (payloads: --payloads or the scenario's)");
    }
  }
  if (opt.plan_only) return plan;
  { std::ofstream(opt.out_dir + "/scenario.yaml") << sim::dumpScenario(sc); }
  plan.scenario_file = fs::absolute(opt.out_dir + "/scenario.yaml").string();
  return plan;
}

RunPlan workerPlan(const PipelineOptions& opt) {
  RunPlan plan;
  plan.scenario = sim::loadScenario(opt.out_dir + "/scenario.yaml");
  plan.payloads = {opt.worker_payload};
  plan.demos = opt.demonstrations > 0 ? opt.demonstrations : plan.scenario.experiment.demonstrations;
  plan.seed0 = opt.seed >= 0 ? opt.seed : static_cast<int64_t>(plan.scenario.experiment.demonstration_seed);
  plan.scenario_file = fs::absolute(opt.out_dir + "/scenario.yaml").string();
  resolveGoals(opt, plan, false);    // checked by the parent's planRun
  if (!opt.partner_suite.empty()) {  // checked by the parent's planRun; the same default payload as there
    plan.with_partner = true;
    plan.partner = loadPartnerSuite(opt.partner_suite);
    if (plan.partner.payloads_kg.empty())
      plan.partner.payloads_kg = {opt.payloads.empty() ? plan.scenario.experiment.payloads_kg.front()
                                                       : opt.payloads.front()};
  }
  return plan;
}

namespace {
/// Where a payload's demonstrations record the start they were recorded from (startMarker: "prepared" or
/// "scenario"), so that --reuse-demos reproduces from that start whatever --prepare-load resolves to now.
std::string startMarkerPath(const PipelineOptions& opt, double m) {
  return opt.out_dir + "/logs/" + payloadTag(m) + "/start.txt";
}
}  // namespace

std::string preparationWhy(const PipelineOptions& opt, const RunPlan& plan, double m) {
  const std::string why = infeasibility(plan.scenario, m);
  if (!why.empty()) return why;
  // --reuse-demos: the start the kept demonstrations were recorded from, whatever --prepare-load auto resolves to
  // now (runs from before the marker: the robot's share, the default then).
  if (opt.reuse_demos && opt.prepare_load == "auto") {
    std::ifstream in(startMarkerPath(opt, m));
    std::string start;
    if (in >> start) {
      if (start != "prepared" && start != "scenario")
        throw std::runtime_error(startMarkerPath(opt, m) + ": '" + start + "' is neither prepared nor scenario");
      return start == "prepared" ? "payload " + fmt(m) +
                                       " kg: its kept demonstrations were recorded from the "
                                       "null-space optimum (" +
                                       startMarkerPath(opt, m) + ")"
                                 : "";
    }
    PipelineOptions share = opt;
    share.prepare_load = "share";
    return nearLimit(share, plan, m);
  }
  return nearLimit(opt, plan, m);
}

bool needsPreparation(const PipelineOptions& opt, const RunPlan& plan, double m) {
  return opt.prepare == "always" || (opt.prepare == "auto" && !preparationWhy(opt, plan, m).empty());
}

std::map<double, std::string> prepare(const StageContext& ctx, const RunPlan& plan) {
  // The null-space optimisation (the paper's, which runs throughout the task) is run to convergence before the
  // object is grasped, and the payload's trials start from the configuration it reached (same flange pose).
  // Checked again there.
  const PipelineOptions& opt = ctx.opt;
  const sim::Scenario& sc = plan.scenario;
  std::map<double, std::string> scenario_of;
  std::optional<experiment::ReconfigResult> prepared;
  for (double m : plan.payloads) {
    const std::string why = preparationWhy(opt, plan, m);
    scenario_of[m] = plan.scenario_file;
    if (!needsPreparation(opt, plan, m)) continue;
    if (!opt.robot_netns.empty())
      throw std::runtime_error("payload " + fmt(m) +
                               " kg needs the null-space reconfiguration, which does not run "
                               "on two hosts (--robot-netns); run it with --prepare never or on one host");
    if (!prepared) {
      const auto t0 = std::chrono::steady_clock::now();
      std::cout << "  preparing: " << (why.empty() ? "--prepare always" : why)
                << "; null-space reconfiguration before grasping" << std::endl;
      experiment::ForceCapabilityOptions fo;
      fo.out_dir = opt.out_dir + "/prepare";
      fo.scenario = plan.scenario_file;
      fo.k_n = opt.k_n;
      fo.wall_timeout_s = opt.stage_wall_timeout_s;
      fs::create_directories(fo.out_dir);
      prepared = experiment::reconfigure(ctx.bus, ctx.mon, fo);
      // A reconfiguration the arm could not follow (e.g. its own weight beyond a joint's limit: the flange falls
      // and sigma does not rise) is a failure, not a start configuration.
      if (!(prepared->max_drift <= opt.prepare_max_drift_m))
        throw std::runtime_error("the null-space reconfiguration failed: the flange drifted " +
                                 fmt(prepared->max_drift * 1e3) + " mm (limit " + fmt(opt.prepare_max_drift_m * 1e3) +
                                 " mm); see " + fo.out_dir);
      sim::Scenario sp = sc;
      for (int i = 0; i < 11; ++i) sp.plant.q_init[i] = prepared->q_final[static_cast<size_t>(i)];
      sp.plant.pose_init = prepared->pose_final;
      std::ofstream(opt.out_dir + "/scenario_prepared.yaml") << sim::dumpScenario(sp);
      std::cout << "  prepared: " << (prepared->converged ? "converged" : "time bound reached") << " after "
                << fmt(prepared->sim_s, 4) << " s sim (" << fmt(wallSince(t0), 3) << " s wall), sigma "
                << fmt(prepared->sigma0) << " -> " << fmt(prepared->sigma_final) << ", flange drift "
                << fmt(prepared->max_drift * 1e3, 2) << " mm, platform travel " << fmt(prepared->platform_travel)
                << " m -> " << opt.out_dir << "/scenario_prepared.yaml" << std::endl;
    }
    const std::string prepared_file = fs::absolute(opt.out_dir + "/scenario_prepared.yaml").string();
    if (const std::string still = infeasibility(sim::loadScenario(prepared_file), m); !still.empty())
      throw std::runtime_error(still + " (also after the null-space reconfiguration)");
    scenario_of[m] = prepared_file;
  }
  return scenario_of;
}

std::string payloadTag(double m) {
  std::ostringstream tag;
  tag << m << "kg";
  return tag.str();
}

PayloadRun payloadRun(const PipelineOptions& opt, double m, const std::string& scenario) {
  const std::string tag = payloadTag(m);
  PayloadRun run{
      m, tag, scenario, opt.out_dir + "/logs/" + tag, opt.out_dir + "/models/" + tag, opt.out_dir + "/csv/" + tag};
  fs::create_directories(run.logs);
  fs::create_directories(run.models);
  fs::create_directories(run.csv);
  return run;
}

void demonstrate(const StageContext& ctx, const RunPlan& plan, const PayloadRun& run) {
  if (!ctx.opt.reuse_demos)
    std::ofstream(startMarkerPath(ctx.opt, run.m))
        << (fs::absolute(run.scenario).string() == plan.scenario_file ? "scenario" : "prepared") << "\n";
  for (int i = 1; i <= plan.demos; ++i) {
    const std::string log = run.logs + "/demo_" + std::to_string(i) + ".lcmlog";
    if (ctx.opt.reuse_demos) {
      if (!fs::exists(log)) throw std::runtime_error("--reuse-demos: " + log + " not found");
      std::cout << "  [" << run.tag << "] demonstration " << i << "/" << plan.demos << ": kept " << log << std::endl;
      continue;
    }
    PayloadRun dr = run;
    const sim::Scenario& sc = plan.scenario;
    if (!sc.experiment.demonstration_goals.empty()) {  // to its goal (experiment.demonstration_goals)
      const sim::ScriptConfig script = sc.experiment.scriptToGoal(sim::loadScenario(run.scenario).plant.script, i);
      dr.scenario = scenarioWithScript(ctx.opt, run.scenario, script,
                                       "scenario_demo_" + std::to_string(i) + "_" + run.tag + ".yaml");
      std::cout << "  [" << run.tag << "] demonstration " << i << " to goal (" << fmt(script.carry_dx) << ", "
                << fmt(script.carry_dy) << ", " << fmt(script.place_dz) << ") m" << std::endl;
    }
    recordDemonstration(ctx, dr, log, plan.seed0 + i,
                        "demonstration " + std::to_string(i) + "/" + std::to_string(plan.demos),
                        sc.experiment.demonstration_goals.empty() ? ctx.opt.monitor_every : 1);
    exportChannels(ctx.opt, log, run.csv, "demo_" + std::to_string(i),
                   {bus::Channels().state, bus::Channels().demo_handle_ft, bus::Channels().ground_truth});
  }
}

void train(const PipelineOptions& opt, const RunPlan& plan, const PayloadRun& run) {
  if (opt.reuse_demos) {
    int n = 0;
    for (const auto& e : fs::directory_iterator(run.logs)) n += e.path().extension() == ".lcmlog";
    if (n != plan.demos)
      throw std::runtime_error("--reuse-demos: " + run.logs + " holds " + std::to_string(n) + " logs, not " +
                               std::to_string(plan.demos) + " (the learner trains on all of them)");
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::cout << "  [" << run.tag << "] training from " << plan.demos << " logs" << std::endl;
  std::vector<std::string> argv = {session::binDir() + "/cocarry-learner",
                                   "--logs",
                                   run.logs,
                                   "--out",
                                   run.models,
                                   "--seed",
                                   std::to_string(plan.seed0)};
  if (plan.scenario.experiment.demonstration_goals.size() >= 2) argv.push_back("--tp-carry");
  if (opt.bic) {
    argv.push_back("--bic");
  } else {
    for (const auto& [flag, k] : {std::pair<std::string, int>{"--k-lift", opt.k_lift},
                                  {"--k-carry", opt.k_carry},
                                  {"--k-lower", opt.k_lower}}) {
      argv.push_back(flag);
      argv.push_back(std::to_string(k));
    }
  }
  argv.insert(argv.end(), opt.learner_args.begin(), opt.learner_args.end());
  const launch::ExitStatus st = runToEnd("cocarry-learner", argv, [] { return bus::stopFlag().load(); });
  if (!st.success()) throw std::runtime_error("training (" + run.tag + ") failed: cocarry-learner " + st.describe());
  std::cout << "  [" << run.tag << "] trained in " << fmt(wallSince(t0), 3) << " s -> " << run.models << std::endl;
}

namespace {

/// One reproduction of `run` (its scenario file may carry a partner: block): log to logs/<stem>_<m>kg.lcmlog, CSV
/// csv/<m>kg/<stem>_*.csv, and the FAULT events seen, each with the plant time of the GROUND_TRUTH last seen before
/// it (the fault's own utime is its sender's wall clock), to csv/<m>kg/<stem>_events.json.
/// With `perception` (argv of cocarry-perception, without bus arguments): the learner also publishes the TP carry and
/// the perception process runs on the robot's side; `on_status` sees every TASK_STATUS (the goal jump).
nlohmann::json runReproduction(const StageContext& ctx, const RunPlan& plan, const PayloadRun& run,
                               const std::string& stem, const std::string& label, double after_fault_s = 0,
                               const std::vector<std::string>& extra_controller_args = {},
                               const std::vector<std::string>& perception = {},
                               const std::function<void(const task_status_t&)>& on_status = {}, int monitor_every = 1) {
  const PipelineOptions& opt = ctx.opt;
  std::vector<std::string> mode_args = {"--mode", "reproduce", "--wait-for-models"};
  mode_args.insert(mode_args.end(), extra_controller_args.begin(), extra_controller_args.end());
  const auto t0 = std::chrono::steady_clock::now();
  const std::string log = run.logs + "/" + stem + ".lcmlog.repro";
  session::Session s(ctx.bus, ctx.mon, 10.0, kLoggerStop);
  pinLockstep(opt, s);
  s.add({opt.recorder, loggerArgv(opt, ctx.logger_url, log), false});
  s.add(onRobot(opt, {"cocarry-controller", controllerArgv(opt, mode_args)}));
  std::vector<std::string> learner = {"cocarry-learner", "--models", run.models, "--publish", "--republish-s", "0.5"};
  if (!perception.empty()) learner.push_back("--tp-carry");
  for (const auto& a : busArgs(opt)) learner.push_back(a);
  s.add({"cocarry-learner", learner});
  if (!perception.empty()) {
    std::vector<std::string> pa = perception;
    for (const auto& a : busArgs(opt)) pa.push_back(a);
    s.add(onRobot(opt, {"cocarry-perception", pa}));
  }
  s.add(onRobot(opt, {"cocarry-observer", observerArgv(opt)}));
  s.add(onRobot(
      opt, {"cocarry-plant", plantArgv(opt, run, opt.reproduction_user, plan.seed0, 20, monitor_every), true, true}));
  int stage = -1;
  double sim_t = 0, done_at = -1;
  bool faulted = false;
  double fault_at = -1;
  // A goal refused before the task began (the controller's start gate: nothing moves): observed for
  // goal_refused_observe_s, then the reproduction ends.
  double refused_at = -1;
  // With perception: whether TASK_STATUS ever had a goal (fresh, stale, lost or refused); a goal never seen ends the
  // reproduction goal_unseen_observe_s after the start (the robot waits at the start gate).
  bool goal_seen = false;
  double first_t = -1;  // the first TASK_STATUS's time (plant time; the wall clock's in real time) [s]
  bus::Inbox<task_status_t> ts(
      ctx.bus, ctx.mon, bus::Channels().task_status, bus::InboxOptions{1, false}, [&](const task_status_t& t) {
        if (on_status) on_status(t);
        sim_t = t.utime * 1e-6;
        if (first_t < 0) first_t = sim_t;
        const bool refused_idle = t.goal_state == task_status_t::GOAL_REFUSED && t.stage == kStageIdle;
        if (refused_idle && refused_at < 0) {
          refused_at = sim_t;
          std::cout << "  [" << run.tag << "] " << label << ": goal refused at " << fmt(sim_t, 4) << " s (reason code "
                    << int(t.goal_reason) << ")" << std::endl;
        }
        if (!refused_idle) refused_at = -1;
        goal_seen = goal_seen || t.goal_state != task_status_t::GOAL_NONE;
        if (t.faulted && !faulted) fault_at = sim_t;
        faulted = faulted || t.faulted;
        if (t.stage != stage) {
          stage = t.stage;
          std::cout << "  [" << run.tag << "] " << label << ": " << stageName(stage) << " at " << fmt(sim_t, 4) << " s"
                    << std::endl;
          if (stage == kStageDone) done_at = sim_t;
        }
      });
  double plant_t = 0;
  bus::Inbox<ground_truth_t> gt(ctx.bus, ctx.mon, bus::Channels().ground_truth, bus::InboxOptions{1, false},
                                [&](const ground_truth_t& g) { plant_t = g.utime * 1e-6; });
  nlohmann::json events = nlohmann::json::array();
  bus::Inbox<fault_t> fl(ctx.bus, ctx.mon, bus::Channels().fault, bus::InboxOptions{64, true}, [&](const fault_t& f) {
    events.push_back({{"sim_t_s", plant_t},
                      {"reason", f.reason},
                      {"code", f.code},
                      {"active", static_cast<bool>(f.active)},
                      {"source", f.source},
                      {"detail", f.detail}});
  });
  s.start();
  // Done 2 s (sim) after the policy finished, on a safe stop (after_fault_s later, in plant time: GROUND_TRUTH flows
  // on while the controller holds), or when the plant ends (the user's script + margin).
  const bool ok = s.runUntil(
      [&] {
        return (done_at >= 0 && sim_t > done_at + 2.0) ||
               (faulted && std::max(sim_t, plant_t) >= fault_at + after_fault_s) ||
               (refused_at >= 0 && sim_t >= refused_at + opt.goal_refused_observe_s) ||
               (!perception.empty() && !goal_seen && stage == kStageIdle && first_t >= 0 &&
                sim_t >= first_t + opt.goal_unseen_observe_s);
      },
      opt.stage_wall_timeout_s, "cocarry-plant");
  const std::string core = onCore(s);
  checkLogger(s.stop(), log, opt.recorder);
  if (!ok) throw std::runtime_error(label + " (" + run.tag + ") did not finish in time");
  for (const auto& f : s.faults()) std::cout << "    fault: " << f << std::endl;
  std::cout << "  [" << run.tag << "] " << label << " " << (done_at >= 0 ? "completed" : "ended before completion")
            << (faulted ? " (safe stop)" : "") << " in " << fmt(wallSince(t0), 3) << " s wall" << core << std::endl;
  // Renamed so that the learner's --logs folder never mistakes it for a demonstration.
  const std::string kept = run.logs + "/../" + stem + "_" + run.tag + ".lcmlog";
  fs::rename(log, kept);
  std::vector<std::string> channels = {bus::Channels().state, bus::Channels().task_status,
                                       bus::Channels().wrench_estimate, bus::Channels().ground_truth};
  if (!perception.empty()) channels.push_back(bus::Channels().goal);
  exportChannels(ctx.opt, kept, run.csv, stem, channels);
  std::ofstream(run.csv + "/" + stem + "_events.json") << events.dump(2) << "\n";
  nlohmann::json out = {{"payload_kg", run.m},  {"completed", done_at >= 0}, {"refused_before_start", refused_at >= 0},
                        {"safe_stop", faulted}, {"faults", s.faults()},      {"scenario", run.scenario}};
  if (!perception.empty()) {
    out["goal_seen"] = goal_seen;
    if (!goal_seen)
      std::cout << "  [" << run.tag << "] " << label << ": the goal was never seen in " << fmt(sim_t - first_t, 4)
                << " s" << std::endl;
  }
  return out;
}

}  // namespace

nlohmann::json reproduce(const StageContext& ctx, const RunPlan& plan, const PayloadRun& run) {
  return runReproduction(ctx, plan, run, "reproduction", "reproduction", 0, ctx.opt.reproduction_controller_args, {},
                         {}, plan.with_goals ? 1 : ctx.opt.monitor_every);
}

nlohmann::json reproducePartner(const StageContext& ctx, const RunPlan& plan, const PayloadRun& run, int only_case) {
  nlohmann::json out = nlohmann::json::array();
  bool listed = false;
  for (double m : plan.partner.payloads_kg) listed = listed || std::abs(m - run.m) < 1e-9;
  if (!listed) return out;
  if (only_case >= static_cast<int>(plan.partner.cases.size()))
    throw std::runtime_error("partner case " + std::to_string(only_case) + ": the suite has " +
                             std::to_string(plan.partner.cases.size()) + " cases");
  const sim::Scenario base = sim::loadScenario(run.scenario);
  for (size_t ci = 0; ci < plan.partner.cases.size(); ++ci) {
    if (only_case >= 0 && static_cast<int>(ci) != only_case) continue;
    const PartnerCase& c = plan.partner.cases[ci];
    sim::Scenario sc = base;
    sc.plant.partner.behaviours = c.behaviours;
    const std::string file = fs::absolute(ctx.opt.out_dir + "/scenario_partner_" + c.name + "_" + run.tag + ".yaml");
    std::ofstream(file) << sim::dumpScenario(sc);
    PayloadRun pr = run;
    pr.scenario = file;
    // A safe stop is recorded for 3 s more (plant time): what the object does after it (a sink, a swing) is part of
    // the behaviour's figures.
    // The held object's length for the controller's pivot-encoder rules (docs/partner.md), unless given.
    std::vector<std::string> args = ctx.opt.partner_controller_args;
    if (std::find(args.begin(), args.end(), "--repro-object-length") == args.end()) {
      args.push_back("--repro-object-length");
      args.push_back(std::to_string(sc.plant.object.length));
    }
    nlohmann::json e = runReproduction(ctx, plan, pr, "partner_" + c.name, "partner " + c.name, 3.0, args);
    nlohmann::json behaviours = nlohmann::json::array();
    for (const sim::PartnerBehaviour& b : c.behaviours)
      behaviours.push_back({{"kind", sim::partnerKindName(b.kind)},
                            {"stage", stageName(b.stage)},
                            {"at_s", b.at_s},
                            {"duration_s", b.duration_s},
                            {"pace", b.pace},
                            {"curvature", b.curvature},
                            {"regrasp_after_s", b.regrasp_after_s},
                            {"force_n", b.force_n},
                            {"direction", {b.direction.x(), b.direction.y(), b.direction.z()}}});
    e["name"] = c.name;
    e["csv_stem"] = "partner_" + c.name;
    e["behaviours"] = behaviours;
    out.push_back(e);
  }
  return out;
}

namespace {

/// Column `col` of the first state of the run's first demonstration (where every reproduction starts): the flange's
/// position there is where the goal set's displacements start, as the script's carry_dx, carry_dy and place_dz.
double firstColumn(const PayloadRun& run, const std::string& col) {
  const logger::NpyTable t = logger::readNpyTable(run.csv + "/demo_1_STATE.npy");
  if (t.rows < 1) throw std::runtime_error("--goals: " + t.path + " holds no state (the robot's start)");
  return t.values[t.column(col)];
}

/// Columns prefix_0..2 of that first state.
Eigen::Vector3d firstState(const PayloadRun& run, const std::string& prefix) {
  Eigen::Vector3d p;
  for (int a = 0; a < 3; ++a) p[a] = firstColumn(run, prefix + "_" + std::to_string(a));
  return p;
}

nlohmann::json vec(const Eigen::Vector3d& v) {
  return {v.x(), v.y(), v.z()};
}

}  // namespace

nlohmann::json reproduceGoals(const StageContext& ctx, const RunPlan& plan, const PayloadRun& run) {
  nlohmann::json out = nlohmann::json::array();
  if (!plan.with_goals || std::abs(plan.goals.payload_kg - run.m) > 1e-9) return out;
  const PipelineOptions& opt = ctx.opt;
  const Eigen::Vector3d start = firstState(run, "ee_pose_task");
  // The platform (x, y, yaw) where the robot waits for its goal: it moves nothing before one is seen, and the pan
  // unit turns only towards a detection, so a marker outside the camera's view from there is never seen.
  const Eigen::Vector3d platform = firstState(run, "platform_pose");
  const sim::Scenario scenario = sim::loadScenario(run.scenario);
  const sim::ScriptConfig base = scenario.plant.script;
  // The controller's reachability check (its defaults; cocarry-run passes it the payload): the hold torque from the
  // arm's start configuration, the robot's share of the payload at the placing height.
  GoalTrackerOptions goal_limits;
  std::vector<std::string> controller_args = {"--payload-kg", fmt(run.m, 9)};
  for (const auto& o : plan.goals.obstacles) {
    const CircleObstacle c{start.head<2>() + Eigen::Vector2d(o[0], o[1]), o[2]};
    goal_limits.obstacles.push_back(c);
    controller_args.insert(
        controller_args.end(),
        {"--goal-obstacle", fmt(c.centre.x(), 9) + "," + fmt(c.centre.y(), 9) + "," + fmt(c.radius, 9)});
  }
  const ArmKinematics arm(scenarioModel(scenario));
  Vector7d q_start;
  for (int i = 0; i < kNumArmJoints; ++i) q_start[i] = firstColumn(run, "q_" + std::to_string(kNumWheels + i));
  GoalLoad load;
  load.payload_kg = run.m;
  load.hold = [&](double dz) { return holdTorqueAtHeight(arm, q_start, goal_limits.payload_share * run.m, dz); };
  for (std::size_t j = 0; j < plan.goals.test.size(); ++j) {
    const auto& g = plan.goals.test[j];
    const Eigen::Vector3d goal = start + Eigen::Vector3d(g[0], g[1], g[2]);
    const std::string js = std::to_string(j + 1);
    nlohmann::json e = {{"index", j + 1},
                        {"goal_offset", {g[0], g[1], g[2]}},
                        {"goal", vec(goal)},
                        {"flange_start", vec(start)},
                        {"csv_stem", "goal_" + js}};
    // The reference: the simulated demonstrator carrying to this goal (its own seed), for the evaluation only.
    sim::ScriptConfig ref = base;
    ref.carry_dx = g[0];
    ref.carry_dy = g[1];
    ref.place_dz = g[2];
    bool ref_ok = true;
    // What the controller will answer with its default limits (control/goal_tracker.hpp): a goal it refuses gets no
    // reference demonstration, and the report states the expected reason beside the one TASK_STATUS gave.
    GoalRefusalKind expect = GoalRefusalKind::kNone;
    const std::string expect_why = goalRefusal(start, goal, load, goal_limits, &expect);
    if (expect != GoalRefusalKind::kNone) {
      e["expected_refusal"] = {{"code", static_cast<int>(expect)}, {"reason", expect_why}};
      ref_ok = false;
      e["reference_skipped"] = "the robot refuses the goal: " + expect_why;
    }
    if (!inFieldOfView(platform, goal, opt.goal_camera)) {
      const double d = std::hypot(goal.x() - platform.x(), goal.y() - platform.y());
      const std::string why = d > opt.goal_camera.range_m
                                  ? "the marker is " + fmt(d, 3) +
                                        " m from the platform, beyond the camera's range of " +
                                        fmt(opt.goal_camera.range_m, 3) + " m"
                                  : "the marker is outside the camera's field of view (half angle " +
                                        fmt(opt.goal_camera.fov_half_angle_rad, 3) + " rad) from where the robot waits";
      e["expected_not_seen"] = {{"reason", why}, {"distance_m", d}};
      ref_ok = false;
      e["reference_skipped"] = "the robot cannot see the goal: " + why;
    }
    try {
      if (ref_ok) ref.validate();
    } catch (const InputError& err) {
      ref_ok = false;  // a goal the demonstrator cannot place at (beyond the script's ranges): no reference
      e["reference_skipped"] = err.what();
    }
    const GoalJump& jump = plan.goals.jumps[j];
    const GoalHide& hide = plan.goals.hides[j];
    // No reference for a goal that jumps or is hidden: the carry to it is not the demonstrator's to one goal.
    if (ref_ok && jump.at_s < 0 && hide.at_s < 0) {
      PayloadRun rr = run;
      rr.scenario = scenarioWithScript(opt, run.scenario, ref, "scenario_goal_ref_" + js + "_" + run.tag + ".yaml");
      const std::string log = run.logs + "/../goal_ref_" + js + "_" + run.tag + ".lcmlog";
      recordDemonstration(ctx, rr, log, plan.seed0 + 1000 + static_cast<int64_t>(j),
                          "reference demonstration to test goal " + js, 1);
      exportChannels(opt, log, run.csv, "goal_ref_" + js, {bus::Channels().state, bus::Channels().ground_truth});
      e["reference_stem"] = "goal_ref_" + js;
    }
    // The reproduction: TP carry, the goal seen by cocarry-perception.
    std::ostringstream marker;
    marker << std::setprecision(9) << goal.x() << "," << goal.y() << "," << goal.z();
    const std::vector<std::string> perception = {"cocarry-perception",
                                                 "--marker",
                                                 marker.str(),
                                                 "--fov-half-angle-rad",
                                                 fmt(opt.goal_camera.fov_half_angle_rad, 9),
                                                 "--pan-rate-rad-s",
                                                 fmt(opt.goal_camera.pan_rate_rad_s, 9),
                                                 "--range-m",
                                                 fmt(opt.goal_camera.range_m, 9),
                                                 "--seed",
                                                 std::to_string(plan.seed0 + 2000 + static_cast<int64_t>(j))};
    bool jumped = false, hidden = false;
    Eigen::Vector3d moved = goal;
    std::vector<std::function<void(const task_status_t&)>> watchers;
    if (hide.at_s >= 0) {
      e["hide"] = {{"at_s", hide.at_s}, {"for_s", hide.for_s}};
      watchers.push_back([&](const task_status_t& t) {
        if (hidden || t.stage != kStageCarry || t.stage_time_s < hide.at_s) return;
        sim_control_t c{};
        c.utime = bus::wallTimeUs();
        c.seq = 2;
        c.action = sim_control_t::ACTION_HIDE_GOAL;
        c.duration_s = hide.for_s;
        ctx.bus.publish(ctx.bus.channels().sim_control, c);
        hidden = true;
        std::cout << "  [" << run.tag << "] test goal " << js << ": marker hidden for " << fmt(hide.for_s, 3)
                  << " s at carry time " << fmt(t.stage_time_s, 4) << " s" << std::endl;
      });
    }
    if (jump.at_s >= 0) {
      moved = start + Eigen::Vector3d(jump.to[0], jump.to[1], jump.to[2]);
      e["jump"] = {{"at_s", jump.at_s}, {"goal_offset", {jump.to[0], jump.to[1], jump.to[2]}}, {"goal", vec(moved)}};
      watchers.push_back([&](const task_status_t& t) {
        if (jumped || t.stage != kStageCarry || t.stage_time_s < jump.at_s) return;
        sim_control_t c{};
        c.utime = bus::wallTimeUs();
        c.seq = 1;
        c.action = sim_control_t::ACTION_MOVE_GOAL;
        for (int a = 0; a < 3; ++a) c.goal_position[a] = moved[a];
        ctx.bus.publish(ctx.bus.channels().sim_control, c);
        jumped = true;
        std::cout << "  [" << run.tag << "] test goal " << js << ": marker moved at carry time "
                  << fmt(t.stage_time_s, 4) << " s" << std::endl;
      });
    }
    std::function<void(const task_status_t&)> on_status;
    if (!watchers.empty())
      on_status = [&](const task_status_t& t) {
        for (const auto& w : watchers) w(t);
      };
    nlohmann::json r =
        runReproduction(ctx, plan, run, "goal_" + js, "test goal " + js, 0, controller_args, perception, on_status);
    if (jump.at_s >= 0) e["jump"]["done"] = jumped;
    if (hide.at_s >= 0) e["hide"]["done"] = hidden;
    for (const auto& [k, v] : r.items()) e[k] = v;
    out.push_back(e);
  }
  return out;
}

int report(const PipelineOptions& opt, const nlohmann::json& summary, std::chrono::steady_clock::time_point t_start) {
  std::ofstream(opt.out_dir + "/run_status.json") << summary.dump(2) << "\n";
  std::cout << "cocarry-run: all stages ran in " << fmt(wallSince(t_start), 4) << " s; writing the report" << std::endl;
  std::vector<std::string> argv = {"/usr/bin/python3", std::string(COCARRY_SOURCE_DIR) + "/tools/plots/report.py",
                                   opt.out_dir};
  if (!opt.plots) argv.push_back("--no-plots");
  const launch::ExitStatus st = runToEnd("report.py", argv, [] { return bus::stopFlag().load(); });
  if (st.signaled) throw std::runtime_error("report generation failed: " + describeArgv(argv));
  return st.code;
}

}  // namespace cocarry::pipeline

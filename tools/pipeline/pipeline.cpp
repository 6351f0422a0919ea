#include "pipeline/pipeline.hpp"

#include <sys/wait.h>
#include <unistd.h>
#include <chrono>
#include <cmath>
#include <cocarry/ground_truth_t.hpp>
#include <cocarry/task_status_t.hpp>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "bus/cli.hpp"
#include "experiment/force_capability.hpp"
#include "model/arm_kinematics.hpp"
#include "session/session.hpp"
#include "sim/src/scenario.hpp"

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

const char* stageName(int s) {
  static const char* names[] = {"idle", "lift", "carry", "lower", "done"};
  return s >= 0 && s <= 4 ? names[s] : "?";
}

/// The robot model a scenario's plant uses (the project URDF unless the scenario names another).
RobotModel scenarioModel(const sim::Scenario& sc) {
  return RobotModel::load(sc.plant.urdf.empty() ? defaultUrdfPath() : sc.plant.urdf);
}

/// Why the robot cannot hold payload m at the scenario's start configuration ("" if it can): its motors carry its
/// share of the object at the tool point while the learned force drives it.
std::string infeasibility(const sim::Scenario& sc, double m) {
  if (!(m > 0) || m > sim::kMaxObjectMass)
    return "payload " + fmt(m) + " kg: the plant takes 0 < m <= " + fmt(sim::kMaxObjectMass) + " kg";
  const RobotModel model = scenarioModel(sc);
  const ArmKinematics arm(model);
  const double share = 1.0 - sc.plant.people.user_weight_share;
  const Vector7d tau = arm.gravityTorques(sc.plant.q_init.tail<7>(), GravityOptions{true, share * m, sc.plant.gravity});
  for (int i = 0; i < 7; ++i)
    if (std::abs(tau[i]) >= model.joints[i].effort_limit)
      return "payload " + fmt(m) + " kg is beyond the robot's capability: holding its share (" + fmt(share * m) +
             " kg) at the start configuration needs " + fmt(std::abs(tau[i])) + " N m at joint " +
             std::to_string(i + 1) + ", limit " + fmt(model.joints[i].effort_limit) + " N m";
  return "";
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
/// change: descheduled for ~1 ms under a lockstep run's ~30 000 messages/s, it drops (measured: 337-765 of 41 492
/// states of a demonstration while a JVM started beside it). So it runs at a higher priority (nice -10; as root,
/// else GNU nice warns and runs it unchanged) and with a 4 MB socket buffer. The learner counts what is missing
/// anyway. (Debian's lcm-logger 1.3.1 lists -l but refuses it: --lcm-url= works.)
std::vector<std::string> loggerArgv(const std::string& url, const std::string& file) {
  return {"nice", "-n", "-10", "lcm-logger", "--quiet", "--lcm-url=" + url, "-f", file};
}

/// lcm-logger writes its backlog after SIGINT: under load (a build beside the run) 3 s were not enough and the
/// reproduction's log lost its last 6 s (measured). It gets 30 s, and a log whose writer did not end cleanly is an
/// error, not a silently short file.
const launch::StopPolicy kLoggerStop{30.0, 5.0};
void checkLogger(const std::vector<launch::ExitEvent>& ended, const std::string& log) {
  for (const auto& e : ended)
    if (e.name == "lcm-logger" && !e.status.success() && !(e.status.signaled && e.status.signal == SIGINT))
      throw std::runtime_error("lcm-logger did not finish writing " + log + ": " + e.status.describe());
}

struct RunDirs {
  std::string logs, models, csv;
};

void exportCsv(const std::string& log, const std::string& dir, const std::string& stem,
               const std::vector<std::string>& channels) {
  for (const auto& ch : channels) {
    const std::string out = dir + "/" + stem + "_" + ch + ".csv";
    const std::string cmd = "'" + session::binDir() + "/cocarry-logger' export --log '" + log + "' --channel " + ch +
                            " --csv '" + out + "' > /dev/null 2>&1";
    if (std::system(cmd.c_str()) != 0) throw std::runtime_error("exporting " + ch + " from " + log + " failed");
  }
}

}  // namespace

int runPipeline(const PipelineOptions& opt) {
  const auto t_start = std::chrono::steady_clock::now();
  sim::Scenario sc = sim::loadScenario(opt.scenario.empty() ? sim::defaultScenarioPath() : opt.scenario);
  std::vector<double> payloads = opt.payloads.empty() ? sc.experiment.payloads_kg : opt.payloads;
  const int demos = opt.demonstrations > 0 ? opt.demonstrations : sc.experiment.demonstrations;
  const int64_t seed0 = opt.seed >= 0 ? opt.seed : static_cast<int64_t>(sc.experiment.demonstration_seed);
  if (!(opt.prepare == "auto" || opt.prepare == "always" || opt.prepare == "never"))
    throw std::runtime_error("prepare must be auto, always or never, not " + opt.prepare);
  checkReach(sc);
  for (double m : payloads)
    if (const std::string why = infeasibility(sc, m);
        !why.empty() && (opt.prepare == "never" || !(m > 0) || m > sim::kMaxObjectMass))
      throw std::runtime_error(why);
  fs::create_directories(opt.out_dir);
  if (opt.reuse_demos) {
    // The demonstrations were recorded under the run folder's scenario: it must be the one asked for now.
    const std::string kept = opt.out_dir + "/scenario.yaml";
    if (!fs::exists(kept)) throw std::runtime_error("--reuse-demos: " + kept + " not found (no earlier run there)");
    if (sim::dumpScenario(sim::loadScenario(kept)) != sim::dumpScenario(sc))
      throw std::runtime_error("--reuse-demos: the scenario differs from the one the demonstrations in " + opt.out_dir +
                               " were recorded with");
  }
  { std::ofstream(opt.out_dir + "/scenario.yaml") << sim::dumpScenario(sc); }
  const std::string scenario_file = fs::absolute(opt.out_dir + "/scenario.yaml").string();
  std::cout << "cocarry-run: " << payloads.size() << " payload(s), " << demos << " demonstration(s) each, clock "
            << opt.clock << ", run folder " << opt.out_dir << std::endl;

  bus::Bus bus(bus::BusOptions{});
  bus::ProcessMonitor mon(bus, "cocarry-run");
  const std::string logger_url = bus::withRecvBuffer(bus.url(), opt.logger_recv_buf_bytes);
  // ---------------- preparation ----------------
  // A payload the start configuration cannot hold (or every payload, --prepare always): the null-space optimisation
  // (the paper's, which runs throughout the task) is run to convergence before the object is grasped, and that
  // payload's trials start from the configuration it reached (same flange pose). Checked again there.
  std::map<double, std::string> scenario_of;
  std::optional<experiment::ReconfigResult> prepared;
  for (double m : payloads) {
    const std::string why = infeasibility(sc, m);
    scenario_of[m] = scenario_file;
    if (opt.prepare == "never" || (opt.prepare == "auto" && why.empty())) continue;
    if (!prepared) {
      const auto t0 = std::chrono::steady_clock::now();
      std::cout << "  preparing: " << (why.empty() ? "--prepare always" : why)
                << "; null-space reconfiguration before grasping" << std::endl;
      experiment::ForceCapabilityOptions fo;
      fo.out_dir = opt.out_dir + "/prepare";
      fo.scenario = scenario_file;
      fo.k_n = opt.k_n;
      fo.wall_timeout_s = opt.stage_wall_timeout_s;
      fs::create_directories(fo.out_dir);
      prepared = experiment::reconfigure(bus, mon, fo);
      // A reconfiguration the arm could not follow (e.g. its own weight beyond a joint's limit: at 20 m/s^2 the
      // flange fell 870 mm and sigma did not move) is a failure, not a start configuration.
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
  nlohmann::json summary = nlohmann::json::array();
  for (double m : payloads) {
    const std::string& payload_scenario = scenario_of[m];
    std::ostringstream tag;
    tag << m << "kg";
    RunDirs d{opt.out_dir + "/logs/" + tag.str(), opt.out_dir + "/models/" + tag.str(),
              opt.out_dir + "/csv/" + tag.str()};
    fs::create_directories(d.logs);
    fs::create_directories(d.models);
    fs::create_directories(d.csv);
    // ---------------- demonstrations ----------------
    for (int i = 1; i <= demos; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      const std::string log = d.logs + "/demo_" + std::to_string(i) + ".lcmlog";
      if (opt.reuse_demos) {
        if (!fs::exists(log)) throw std::runtime_error("--reuse-demos: " + log + " not found");
        std::cout << "  [" << tag.str() << "] demonstration " << i << "/" << demos << ": kept " << log << std::endl;
        continue;
      }
      session::Session s(bus, mon, 10.0, kLoggerStop);
      s.add({"lcm-logger", loggerArgv(logger_url, log), false});
      std::vector<std::string> ctl = {"cocarry-controller", "--mode", "admittance", "--kn", fmt(opt.k_n, 6)};
      ctl.insert(ctl.end(), opt.controller_args.begin(), opt.controller_args.end());
      s.add({"cocarry-controller", ctl});
      s.add({"cocarry-observer", {"cocarry-observer"}});
      s.add({"cocarry-plant",
             {"cocarry-plant", "--scenario", payload_scenario, "--clock", opt.clock, "--people", "demo", "--payload",
              fmt(m, 6), "--script-start-s", "0", "--script-seed", std::to_string(seed0 + i), "--exit-after-script-s",
              fmt(opt.demo_settle_s, 6)},
             true,
             true});
      int stage = -1;
      double sim_t = 0;
      bus::Inbox<ground_truth_t> gt(
          bus, mon, bus.channels().ground_truth, bus::InboxOptions{1, false}, [&](const ground_truth_t& g) {
            sim_t = g.utime * 1e-6;
            if (g.script_stage != stage) {
              stage = g.script_stage;
              std::cout << "  [" << tag.str() << "] demonstration " << i << "/" << demos << ": " << stageName(stage)
                        << " at " << fmt(sim_t, 4) << " s" << std::endl;
            }
          });
      s.start();
      if (!s.runUntil([] { return false; }, opt.stage_wall_timeout_s, "cocarry-plant"))
        throw std::runtime_error("demonstration " + std::to_string(i) + " (" + tag.str() + ") did not finish in " +
                                 fmt(opt.stage_wall_timeout_s) + " s");
      checkLogger(s.stop(), log);
      for (const auto& f : s.faults()) std::cout << "    fault: " << f << std::endl;
      std::cout << "  [" << tag.str() << "] demonstration " << i << "/" << demos << " done: " << fmt(sim_t, 4)
                << " s simulated in " << fmt(wallSince(t0), 3) << " s -> " << log << std::endl;
      exportCsv(log, d.csv, "demo_" + std::to_string(i), {"STATE", "DEMO_HANDLE_FT", "GROUND_TRUTH"});
    }
    // ---------------- learning ----------------
    if (opt.reuse_demos) {
      int n = 0;
      for (const auto& e : fs::directory_iterator(d.logs)) n += e.path().extension() == ".lcmlog";
      if (n != demos)
        throw std::runtime_error("--reuse-demos: " + d.logs + " holds " + std::to_string(n) + " logs, not " +
                                 std::to_string(demos) + " (the learner trains on all of them)");
    }
    {
      const auto t0 = std::chrono::steady_clock::now();
      std::cout << "  [" << tag.str() << "] training from " << demos << " logs" << std::endl;
      std::vector<std::string> argv = {
          session::binDir() + "/cocarry-learner", "--logs", d.logs, "--out", d.models, "--seed", std::to_string(seed0)};
      if (opt.bic)
        argv.push_back("--bic");
      else {
        for (const auto& kv : {std::pair<std::string, int>{"--k-lift", opt.k_lift},
                               {"--k-carry", opt.k_carry},
                               {"--k-lower", opt.k_lower}}) {
          argv.push_back(kv.first);
          argv.push_back(std::to_string(kv.second));
        }
      }
      launch::ProcessGroup g;
      g.add("cocarry-learner", argv);
      g.start(0);
      launch::ExitStatus st;
      for (;;) {
        bool ended = false;
        for (const auto& e : g.poll()) {
          st = e.status;
          ended = true;
        }
        if (ended) break;
        if (bus::stopFlag()) throw std::runtime_error("interrupted");
        usleep(20000);
      }
      if (!st.success())
        throw std::runtime_error("training (" + tag.str() + ") failed: cocarry-learner " + st.describe());
      std::cout << "  [" << tag.str() << "] trained in " << fmt(wallSince(t0), 3) << " s -> " << d.models << std::endl;
    }
    // ---------------- reproduction ----------------
    {
      const auto t0 = std::chrono::steady_clock::now();
      const std::string log = d.logs + "/reproduction.lcmlog.repro";
      session::Session s(bus, mon, 10.0, kLoggerStop);
      s.add({"lcm-logger", loggerArgv(logger_url, log), false});
      std::vector<std::string> ctl = {"cocarry-controller", "--mode", "reproduce",
                                      "--wait-for-models",  "--kn",   fmt(opt.k_n, 6)};
      ctl.insert(ctl.end(), opt.controller_args.begin(), opt.controller_args.end());
      s.add({"cocarry-controller", ctl});
      s.add({"cocarry-learner", {"cocarry-learner", "--models", d.models, "--publish", "--republish-s", "0.5"}});
      s.add({"cocarry-observer", {"cocarry-observer"}});
      s.add({"cocarry-plant",
             {"cocarry-plant", "--scenario", payload_scenario, "--clock", opt.clock, "--people", opt.reproduction_user,
              "--payload", fmt(m, 6), "--script-start-s", "0", "--script-seed", std::to_string(seed0),
              "--exit-after-script-s", "20"},
             true,
             true});
      int stage = -1;
      double sim_t = 0, done_at = -1;
      bool faulted = false;
      bus::Inbox<task_status_t> ts(bus, mon, bus.channels().task_status, bus::InboxOptions{1, false},
                                   [&](const task_status_t& t) {
                                     sim_t = t.utime * 1e-6;
                                     faulted = faulted || t.faulted;
                                     if (t.stage != stage) {
                                       stage = t.stage;
                                       std::cout << "  [" << tag.str() << "] reproduction: " << stageName(stage)
                                                 << " at " << fmt(sim_t, 4) << " s" << std::endl;
                                       if (stage == 4) done_at = sim_t;
                                     }
                                   });
      s.start();
      // Done 2 s (sim) after the policy finished, on a safe stop, or when the plant ends (the user's script + margin).
      const bool ok = s.runUntil([&] { return (done_at >= 0 && sim_t > done_at + 2.0) || faulted; },
                                 opt.stage_wall_timeout_s, "cocarry-plant");
      checkLogger(s.stop(), log);
      if (!ok) throw std::runtime_error("reproduction (" + tag.str() + ") did not finish in time");
      for (const auto& f : s.faults()) std::cout << "    fault: " << f << std::endl;
      std::cout << "  [" << tag.str() << "] reproduction " << (done_at >= 0 ? "completed" : "ended before completion")
                << (faulted ? " (safe stop)" : "") << " in " << fmt(wallSince(t0), 3) << " s wall" << std::endl;
      // Rename so that the learner's --logs folder never mistakes it for a demonstration.
      fs::rename(log, d.logs + "/../reproduction_" + tag.str() + ".lcmlog");
      exportCsv(d.logs + "/../reproduction_" + tag.str() + ".lcmlog", d.csv, "reproduction",
                {"STATE", "TASK_STATUS", "WRENCH_ESTIMATE", "GROUND_TRUTH"});
      summary.push_back({{"payload_kg", m},
                         {"completed", done_at >= 0},
                         {"safe_stop", faulted},
                         {"faults", s.faults()},
                         {"scenario", payload_scenario}});
    }
  }
  std::ofstream(opt.out_dir + "/run_status.json") << summary.dump(2) << "\n";
  std::cout << "cocarry-run: all stages ran in " << fmt(wallSince(t_start), 4) << " s; writing the report" << std::endl;
  const std::string cmd = std::string("/usr/bin/python3 ") + COCARRY_SOURCE_DIR + "/tools/plots/report.py '" +
                          opt.out_dir + "'" + (opt.plots ? "" : " --no-plots");
  const int rc = std::system(cmd.c_str());
  if (rc == -1 || !WIFEXITED(rc)) throw std::runtime_error("report generation failed: " + cmd);
  return WEXITSTATUS(rc);
}

}  // namespace cocarry::pipeline

#include "cocarry/tools/experiment/force_capability.hpp"

#include <cmath>
#include <cocarry/robot_state_t.hpp>
#include <cocarry/task_status_t.hpp>
#include <cocarry/wrench_estimate_t.hpp>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cocarry/model/force_capability.hpp"
#include "cocarry/model/wmm_kinematics.hpp"
#include "cocarry/sim/scenario.hpp"
#include "cocarry/tools/session/session.hpp"

namespace cocarry::experiment {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kDeg = M_PI / 180.0;

std::string joinValues(const std::vector<double>& v, int precision = 17) {
  std::ostringstream o;
  o << std::setprecision(precision);
  for (size_t i = 0; i < v.size(); ++i) o << (i ? "," : "") << v[i];
  return o.str();
}

struct PayloadResult {
  std::string config;
  double payload = 0;
  std::array<double, 7> max_abs_tau{}, mean_tau{};
  std::array<bool, 7> saturated{};
  int first_saturated = -1;  // joint (1-based) that saturated first, -1 none
  std::vector<std::string> faults;
  double wrench_z_mean = 0;  // observer estimate over the last second [N]
};

void writeStateCsvHeader(std::ofstream& o) {
  o << "t";
  for (int i = 1; i <= 7; ++i) o << ",tau" << i;
  for (int i = 1; i <= 7; ++i) o << ",sat" << i;
  for (int i = 0; i < 11; ++i) o << ",q" << i;
  o << ",ee_x,ee_y,ee_z\n";
}
void writeStateCsvRow(std::ofstream& o, const robot_state_t& s) {
  o << std::setprecision(9) << s.utime * 1e-6;
  for (double t : s.tau_measured) o << "," << t;
  for (bool b : s.saturated) o << "," << (b ? 1 : 0);
  for (double q : s.q) o << "," << q;
  o << "," << s.ee_pose_task[0] << "," << s.ee_pose_task[1] << "," << s.ee_pose_task[2] << "\n";
}

std::vector<std::string> baseArgs(const ForceCapabilityOptions& opt) {
  std::vector<std::string> a;
  if (!opt.scenario.empty()) a = {"--scenario", opt.scenario};
  return a;
}

}  // namespace

ReconfigResult reconfigure(bus::Bus& bus, bus::ProcessMonitor& mon, const ForceCapabilityOptions& opt) {
  session::Session s(bus, mon);
  if (opt.pin_loop != "off") s.pinToOneCore(opt.cpu_lease_dir, opt.pin_loop == "shared");
  s.add({"cocarry-controller",
         {"cocarry-controller", "--mode", "reconfigure", "--kn", std::to_string(opt.k_n), "--weights",
          joinValues(opt.weights)}});
  s.add({"cocarry-observer", {"cocarry-observer"}});
  std::vector<std::string> plant = {"cocarry-plant", "--duration-s", std::to_string(opt.max_reconfig_s + 1)};
  for (auto& a : baseArgs(opt)) plant.push_back(a);
  s.add({"cocarry-plant", plant, true, true});

  ReconfigResult r;
  std::ofstream csv(opt.out_dir + "/reconfiguration.csv");
  csv << "t,sigma,sigma1,sigma2,drift_mm\n";
  std::ofstream states_csv(opt.out_dir + "/reconfiguration_states.csv");
  writeStateCsvHeader(states_csv);
  Eigen::Vector3d x0 = Eigen::Vector3d::Zero();
  Eigen::Quaterniond r0;
  bool have0 = false;
  robot_state_t last{};
  int64_t n = 0;
  double px = 0, py = 0;
  bus::Inbox<robot_state_t> states(
      bus, mon, bus.channels().state, bus::InboxOptions{100000, false}, [&](const robot_state_t& st) {
        const Eigen::Vector3d x(st.ee_pose_task[0], st.ee_pose_task[1], st.ee_pose_task[2]);
        const Eigen::Quaterniond q(st.ee_pose_task[3], st.ee_pose_task[4], st.ee_pose_task[5], st.ee_pose_task[6]);
        if (!have0) {
          x0 = x;
          r0 = q;
          have0 = true;
          px = st.platform_pose[0];
          py = st.platform_pose[1];
        }
        r.max_drift = std::max(r.max_drift, (x - x0).norm());
        r.max_orientation_drift = std::max(r.max_orientation_drift, r0.angularDistance(q));
        r.platform_travel += std::hypot(st.platform_pose[0] - px, st.platform_pose[1] - py);
        px = st.platform_pose[0];
        py = st.platform_pose[1];
        if (n++ % 20 == 0) writeStateCsvRow(states_csv, st);
        last = st;
      });
  std::vector<std::pair<double, double>> sigma;  // (t, sigma)
  bus::Inbox<task_status_t> status(bus, mon, bus.channels().task_status, bus::InboxOptions{10000, false},
                                   [&](const task_status_t& t) {
                                     const double ts = t.utime * 1e-6;
                                     sigma.emplace_back(ts, t.sigma);
                                     csv << std::setprecision(9) << ts << "," << t.sigma << "," << t.sigma1 << ","
                                         << t.sigma2 << "," << r.max_drift * 1e3 << "\n";
                                   });
  s.start();
  const auto converged = [&]() {
    if (sigma.size() < 10) return false;
    const double t = sigma.back().first;
    if (t < opt.converge_window_s + 1.0) return false;
    if (t >= opt.max_reconfig_s) return true;
    // sigma at t - window
    size_t i = sigma.size() - 1;
    while (i > 0 && sigma[i].first > t - opt.converge_window_s) --i;
    const double rise = sigma.back().second - sigma[i].second;
    r.converged = rise < opt.converge_rel * std::abs(sigma.back().second);
    return r.converged;
  };
  if (!s.runUntil(converged, opt.wall_timeout_s, "cocarry-plant"))
    throw session::SessionError("reconfiguration did not finish within " + std::to_string(opt.wall_timeout_s) +
                                " s wall");
  s.stop();
  if (sigma.empty() || n == 0) throw session::SessionError("no state or task status recorded during reconfiguration");
  r.sigma0 = sigma.front().second;
  r.sigma_final = sigma.back().second;
  r.sim_s = last.utime * 1e-6;
  r.q_final.assign(last.q, last.q + 11);
  r.pose_final = PlatformPose{last.platform_pose[0], last.platform_pose[1], last.platform_pose[2]};
  for (const auto& f : s.faults()) std::cerr << "  fault during reconfiguration: " << f << std::endl;
  return r;
}

namespace {

PayloadResult payloadRun(bus::Bus& bus, bus::ProcessMonitor& mon, const ForceCapabilityOptions& opt,
                         const std::string& config, const std::vector<double>& q, double payload) {
  session::Session s(bus, mon);
  if (opt.pin_loop != "off") s.pinToOneCore(opt.cpu_lease_dir, opt.pin_loop == "shared");
  s.add({"cocarry-controller", {"cocarry-controller", "--mode", "reconfigure", "--no-nullspace"}});
  s.add({"cocarry-observer", {"cocarry-observer"}});
  std::vector<std::string> plant = {"cocarry-plant",
                                    "--duration-s",
                                    std::to_string(opt.hold_s),
                                    "--q-init",
                                    joinValues(q),
                                    "--payload",
                                    std::to_string(payload),
                                    "--payload-at-s",
                                    std::to_string(opt.payload_at_s)};
  for (auto& a : baseArgs(opt)) plant.push_back(a);
  s.add({"cocarry-plant", plant, true, true});
  PayloadResult r;
  r.config = config;
  r.payload = payload;
  std::ostringstream name;
  name << opt.out_dir << "/torques_" << config << "_" << payload << "kg.csv";
  std::ofstream csv(name.str());
  writeStateCsvHeader(csv);
  int64_t n = 0, n_mean = 0, n_wz = 0;
  const double t_mean = opt.hold_s - 1.0;
  bus::Inbox<robot_state_t> states(bus, mon, bus.channels().state, bus::InboxOptions{100000, false},
                                   [&](const robot_state_t& st) {
                                     const double t = st.utime * 1e-6;
                                     if (n++ % 5 == 0) writeStateCsvRow(csv, st);
                                     for (int i = 0; i < 7; ++i) {
                                       if (t >= opt.payload_at_s)
                                         r.max_abs_tau[i] = std::max(r.max_abs_tau[i], std::abs(st.tau_measured[i]));
                                       r.saturated[i] = r.saturated[i] || st.saturated[i];
                                     }
                                     for (int i = 0; i < 7 && r.first_saturated < 0; ++i)
                                       if (st.saturated[i]) r.first_saturated = i + 1;
                                     if (t >= t_mean) {
                                       for (int i = 0; i < 7; ++i) r.mean_tau[i] += st.tau_measured[i];
                                       ++n_mean;
                                     }
                                   });
  bus::Inbox<wrench_estimate_t> wrench(bus, mon, bus.channels().wrench_estimate, bus::InboxOptions{100000, false},
                                       [&](const wrench_estimate_t& w) {
                                         if (w.utime * 1e-6 >= t_mean && w.valid) {
                                           r.wrench_z_mean += w.force[2];
                                           ++n_wz;
                                         }
                                       });
  s.start();
  if (!s.runUntil([] { return false; }, opt.wall_timeout_s, "cocarry-plant"))
    throw session::SessionError("payload run " + config + " did not finish in time");
  s.stop();
  if (n_mean == 0) throw session::SessionError("payload run " + config + ": no states recorded");
  for (auto& v : r.mean_tau) v /= static_cast<double>(n_mean);
  if (n_wz) r.wrench_z_mean /= static_cast<double>(n_wz);
  r.faults = s.faults();
  return r;
}

}  // namespace

int runForceCapability(const ForceCapabilityOptions& opt) {
  fs::create_directories(opt.out_dir);
  const RobotModel model = RobotModel::load(defaultUrdfPath());
  const WmmKinematics kin(model);
  bus::Bus bus(bus::BusOptions{});
  bus::ProcessMonitor mon(bus, "cocarry-experiment");
  const CapabilityParams cap_params;
  const ForceCapability cap(kin.arm(), cap_params);

  std::cout << "[1/2] null-space reconfiguration from q0 (k_N = " << opt.k_n << ", W = " << joinValues(opt.weights, 3)
            << ")" << std::endl;
  const ReconfigResult rc = reconfigure(bus, mon, opt);
  std::cout << "      " << (rc.converged ? "converged" : "stopped at the time bound") << " after " << rc.sim_s
            << " s sim: sigma " << rc.sigma0 << " -> " << rc.sigma_final << ", max flange drift " << rc.max_drift * 1e3
            << " mm" << std::endl;

  // The initial configuration is the scenario's (the one the plant started the reconfiguration from), not a copy.
  const sim::Scenario sc = sim::loadScenario(opt.scenario.empty() ? sim::defaultScenarioPath() : opt.scenario);
  const std::vector<double> q0(sc.plant.q_init.data(), sc.plant.q_init.data() + sc.plant.q_init.size());
  std::cout << "[2/2] payloads at the initial and the final configuration" << std::endl;
  std::vector<PayloadResult> runs;
  for (const auto& [name, q] : {std::pair<std::string, std::vector<double>>{"initial", q0}, {"final", rc.q_final}}) {
    for (double m : std::vector<double>{0.0, opt.payloads[0], opt.payloads.size() > 1 ? opt.payloads[1] : 3.0}) {
      runs.push_back(payloadRun(bus, mon, opt, name, q, m));
      const auto& r = runs.back();
      std::cout << "      " << std::setw(7) << name << " " << m << " kg: max |tau| = [";
      for (int i = 0; i < 7; ++i)
        std::cout << (i ? ", " : "") << std::fixed << std::setprecision(2) << r.max_abs_tau[i];
      std::cout << "] N m" << std::defaultfloat;
      for (int i = 0; i < 7; ++i)
        if (r.saturated[i]) std::cout << "  joint " << i + 1 << " SATURATED";
      std::cout << std::endl;
    }
  }

  // Load torques: measured (with payload minus without, same configuration) and model (J_tool^T m g).
  json report;
  report["reconfiguration"] = {{"k_n", opt.k_n},
                               {"weights", opt.weights},
                               {"converged", rc.converged},
                               {"sim_time_s", rc.sim_s},
                               {"sigma_initial", rc.sigma0},
                               {"sigma_final", rc.sigma_final},
                               {"max_flange_drift_mm", rc.max_drift * 1e3},
                               {"max_orientation_drift_deg", rc.max_orientation_drift / kDeg},
                               {"platform_travel_m", rc.platform_travel},
                               {"platform_pose_final", {rc.pose_final.x, rc.pose_final.y, rc.pose_final.yaw}},
                               {"q_final_rad", rc.q_final}};
  std::vector<double> qf_deg;
  for (int i = 4; i < 11; ++i) qf_deg.push_back(rc.q_final[i] / kDeg);
  report["reconfiguration"]["q_final_arm_deg"] = qf_deg;
  const Vector7d w_tau = cap_params.w_tau;
  std::map<std::string, std::map<double, const PayloadResult*>> by;
  for (const auto& r : runs) by[r.config][r.payload] = &r;
  json jruns = json::array();
  std::map<std::string, double> weighted_1kg_measured, weighted_1kg_model;
  std::map<std::string, bool> any_sat_3kg;
  for (const auto& r : runs) {
    const Vector11d qv = Eigen::Map<const Vector11d>((r.config == "initial" ? q0 : rc.q_final).data());
    ArmState as;
    kin.arm().forward(qv.tail<7>(), as);
    const Vector7d tau_model = kin.arm().pointJacobian(as, as.tool.translation()).topRows<3>().transpose() *
                               Eigen::Vector3d(0, 0, r.payload * sc.plant.gravity);
    Vector7d tau_meas = Vector7d::Zero();
    const PayloadResult* base = by[r.config][0.0];
    for (int i = 0; i < 7; ++i) tau_meas[i] = r.mean_tau[i] - base->mean_tau[i];
    const bool sat = std::any_of(r.saturated.begin(), r.saturated.end(), [](bool b) { return b; });
    json j = {{"config", r.config},
              {"payload_kg", r.payload},
              {"max_abs_tau_Nm", r.max_abs_tau},
              {"mean_tau_Nm", r.mean_tau},
              {"saturated", r.saturated},
              {"any_saturated", sat},
              {"first_saturated_joint", r.first_saturated},
              {"load_tau_measured_Nm", std::vector<double>(tau_meas.data(), tau_meas.data() + 7)},
              {"load_tau_model_Nm", std::vector<double>(tau_model.data(), tau_model.data() + 7)},
              {"weighted_load_tau_measured_Nm", weightedTorqueNorm(tau_meas, w_tau)},
              {"weighted_load_tau_model_Nm", weightedTorqueNorm(tau_model, w_tau)},
              {"observer_force_z_N", r.wrench_z_mean},
              {"faults", r.faults}};
    jruns.push_back(j);
    if (r.payload == opt.payloads[0]) {
      weighted_1kg_measured[r.config] = weightedTorqueNorm(tau_meas, w_tau);
      weighted_1kg_model[r.config] = weightedTorqueNorm(tau_model, w_tau);
    }
    if (opt.payloads.size() > 1 && r.payload == opt.payloads[1]) any_sat_3kg[r.config] = sat;
  }
  report["payload_runs"] = jruns;
  const double red_meas = 100.0 * (1 - weighted_1kg_measured["final"] / weighted_1kg_measured["initial"]);
  const double red_model = 100.0 * (1 - weighted_1kg_model["final"] / weighted_1kg_model["initial"]);
  const bool t_drift = rc.max_drift < 5e-3, t_red = red_meas >= 20.0;
  const bool t_sat = any_sat_3kg["initial"] && !any_sat_3kg["final"];
  report["summary"] = {
      {"weighted_load_torque_1kg_initial_Nm", weighted_1kg_measured["initial"]},
      {"weighted_load_torque_1kg_final_Nm", weighted_1kg_measured["final"]},
      {"reduction_percent_measured", red_meas},
      {"reduction_percent_model", red_model},
      {"paper", {{"weighted_1kg_initial_Nm", 1.182}, {"weighted_1kg_final_Nm", 0.869}, {"reduction_percent", 26.5}}},
      {"targets",
       {{"drift_below_5mm", t_drift},
        {"reduction_at_least_20_percent", t_red},
        {"3kg_saturates_initial_not_final", t_sat}}}};
  // Side view points of both configurations.
  {
    std::ofstream o(opt.out_dir + "/configurations.csv");
    o << "config,point,x,y,z\n";
    for (const auto& [name, q] : {std::pair<std::string, std::vector<double>>{"initial", q0}, {"final", rc.q_final}}) {
      const Vector11d qv = Eigen::Map<const Vector11d>(q.data());
      // The platform pose is not in q (wheel angles): the final one is the reconfiguration's last state's.
      WmmState ws;
      kin.compute(name == "final" ? rc.pose_final : PlatformPose{}, qv.tail<7>(), ws);
      o << name << ",base," << ws.arm_base_world.translation().x() << "," << ws.arm_base_world.translation().y() << ","
        << ws.arm_base_world.translation().z() << "\n";
      for (int i = 0; i < 7; ++i) {
        const Eigen::Vector3d p = ws.arm_base_world * ws.arm.joint_pos[i];
        o << name << ",joint" << i + 1 << "," << p.x() << "," << p.y() << "," << p.z() << "\n";
      }
      const Eigen::Vector3d f = ws.flange_world.translation(), t = ws.tool_world.translation();
      o << name << ",flange," << f.x() << "," << f.y() << "," << f.z() << "\n";
      o << name << ",tool," << t.x() << "," << t.y() << "," << t.z() << "\n";
    }
  }
  std::ofstream(opt.out_dir + "/report.json") << report.dump(2) << "\n";

  // Readable table beside the paper's numbers.
  std::ostringstream md;
  md << std::fixed << std::setprecision(3);
  md << "# Force-capability experiment (paper IV-B), simulated\n\n";
  md << "Reconfiguration: k_N = " << opt.k_n << ", W = [" << joinValues(opt.weights, 3) << "], "
     << (rc.converged ? "converged" : "time bound reached") << " after " << rc.sim_s << " s (sim). sigma " << rc.sigma0
     << " -> " << rc.sigma_final << ". Max flange drift " << rc.max_drift * 1e3
     << " mm (target < 5 mm), orientation drift " << rc.max_orientation_drift / kDeg << " deg, platform travel "
     << rc.platform_travel << " m.\n\n";
  md << "Final arm configuration [deg]: " << joinValues(qf_deg, 4) << "\n\n";
  md << "| configuration | payload [kg] | max abs tau per joint [N m] | saturated joints | weighted load torque "
        "measured / model [N m] |\n";
  md << "|---|---|---|---|---|\n";
  for (const auto& j : jruns) {
    std::ostringstream taus, sats;
    taus << std::fixed << std::setprecision(2);
    for (int i = 0; i < 7; ++i) taus << (i ? ", " : "") << j["max_abs_tau_Nm"][i].get<double>();
    if (j["first_saturated_joint"].get<int>() > 0)
      sats << "J" << j["first_saturated_joint"].get<int>() << " first; all: ";
    for (int i = 0; i < 7; ++i)
      if (j["saturated"][i].get<bool>()) sats << "J" << i + 1 << " ";
    md << "| " << j["config"].get<std::string>() << " | " << j["payload_kg"].get<double>() << " | " << taus.str()
       << " | " << (sats.str().empty() ? "none" : sats.str()) << " | "
       << j["weighted_load_tau_measured_Nm"].get<double>() << " / " << j["weighted_load_tau_model_Nm"].get<double>()
       << " |\n";
  }
  md << "\n| quantity | this simulation | paper |\n|---|---|---|\n";
  md << "| weighted load torque, 1 kg, initial [N m] | " << weighted_1kg_measured["initial"] << " | 1.182 |\n";
  md << "| weighted load torque, 1 kg, final [N m] | " << weighted_1kg_measured["final"] << " | 0.869 |\n";
  md << "| reduction [%] (measured / model) | " << red_meas << " / " << red_model << " | 26.5 |\n";
  md << "| 3 kg saturates at initial / final | " << (any_sat_3kg["initial"] ? "yes" : "no") << " / "
     << (any_sat_3kg["final"] ? "yes" : "no") << " | yes (joint 2) / no |\n\n";
  md << "Targets: drift < 5 mm " << (t_drift ? "MET" : "MISSED") << "; reduction >= 20 % " << (t_red ? "MET" : "MISSED")
     << "; 3 kg saturates initial, not final " << (t_sat ? "MET" : "MISSED") << ".\n\n";
  md << "Why the absolute figures differ from the paper: the paper's 1.182 N m for 1 kg is not reproduced by any "
        "normalisation of the Gen3's URDF Jacobian (experiment-notes: 2.242 N m at the flange); our payload hangs at "
        "the gripper's tool frame (0.145 m beyond the flange), which raises it further. Compare reductions in %.\n";
  std::ofstream(opt.out_dir + "/report.md") << md.str();
  std::cout << "\n" << md.str() << std::endl;
  if (opt.plots) {
    const std::string cmd = "/usr/bin/python3 " + std::string(COCARRY_SOURCE_DIR) +
                            "/tools/plots/force_capability.py '" + opt.out_dir + "'";
    if (std::system(cmd.c_str()) != 0) std::cerr << "plotting failed (" << cmd << ")" << std::endl;
  }
  return (t_drift && t_red && t_sat) ? kExitOk : kExitTargetMissed;
}

}  // namespace cocarry::experiment

#pragma once
// The paper's experiment IV-B in simulation: null-space reconfiguration from q0 until sigma converges, then the
// known payloads at the initial and at the final configuration, all as separate processes on the bus.
#include <string>
#include <vector>

#include "cocarry/model/wmm_kinematics.hpp"
#include "cocarry/tools/session/session.hpp"

namespace cocarry::experiment {

struct ForceCapabilityOptions {
  std::string out_dir;
  std::string scenario;  // plant scenario file ("" = default)
  double k_n = 0.7;      // null-space gain used (the paper's 0.07 converges 10x slower; see report)
  std::vector<double> weights = {0.1, 0.1, 0.1, 0.1, 1, 1, 1, 1, 1, 1, 1};  // W: wheels cheap (planar motion)
  double max_reconfig_s = 120.0;                                            // sim time bound of the reconfiguration [s]
  double converge_window_s = 5.0;                                           // sigma converged when it rises less than
  double converge_rel = 1e-3;                 //   converge_rel * sigma over converge_window_s
  std::vector<double> payloads = {1.0, 3.0};  // [kg]
  double payload_at_s = 0.5;                  // payload attached at this sim time [s]
  double hold_s = 3.0;                        // each payload run lasts this long [s]
  double wall_timeout_s = 300;                // per run
  // The runs are lockstep: each on one core, leased in cpu_lease_dir among the machine's cocarry runs
  // (launch::CpuLease), while another lease is held ("shared", the default) or always ("auto"); "off" leaves them where
  // the kernel puts them.
  std::string pin_loop = "shared";
  std::string cpu_lease_dir = "/tmp/cocarry-cpu-leases";
  bool plots = true;
};

struct ReconfigResult {
  std::vector<double> q_final;  // 11: wheel angles, arm joints [rad]
  PlatformPose pose_final;
  double sigma0 = 0, sigma_final = 0, sim_s = 0, max_drift = 0, max_orientation_drift = 0;
  bool converged = false;
  double platform_travel = 0;
};

/// The null-space reconfiguration alone (plant without payload, observer, controller in reconfigure mode) from the
/// scenario's start until sigma converges or max_reconfig_s; writes reconfiguration.csv and
/// reconfiguration_states.csv to opt.out_dir (which must exist). Throws session::SessionError on failure.
ReconfigResult reconfigure(bus::Bus& bus, bus::ProcessMonitor& mon, const ForceCapabilityOptions& opt);

/// Runs everything, writes report.json / report.md / CSVs / PNGs to out_dir; returns 0 if the targets are met,
/// 3 if the run worked but a target was missed, throws on failure.
int runForceCapability(const ForceCapabilityOptions& opt);

}  // namespace cocarry::experiment

#pragma once
// The project's main job: demonstrate, learn, reproduce (the paper's experiment IV-C), every step as separate
// processes on the bus, everything of a run in one folder.
#include <cmath>
#include <string>
#include <vector>

#include "cocarry/bus/bus.hpp"
#include "cocarry/processes/perception/perception_node.hpp"
#include "cocarry/util/limits.hpp"

namespace cocarry::pipeline {

struct PipelineOptions {
  std::string out_dir;           // run folder
  std::string scenario;          // scenario YAML (payloads, demonstrations, seeds, script, people)
  std::vector<double> payloads;  // overrides the scenario's
  int demonstrations = -1;       // overrides the scenario's (-1: scenario)
  int64_t seed = -1;             // demonstration seed base (-1: scenario)
  int k_lift = 10, k_carry = 12, k_lower = 10;
  bool bic = false;
  std::string clock = "lockstep";     // or realtime
  int rt_priority = 20;               // real-time clock: SCHED_FIFO priority of plant, observer, controller (0: off)
  double stage_wall_timeout_s = 600;  // any one run
  // Each lockstep run's processes (and the worker running them) on one core, leased in cpu_lease_dir among every
  // cocarry run on the machine (launch::CpuLease: the loop runs one process at a time, and wake-ups across cores
  // cost this VM ~20 % of the loop's CPU). "auto": lockstep runs only; "shared" (the default since session 20): the
  // same while another lease is held (a loop alone runs faster unpinned); "off": where the kernel puts them.
  std::string pin_loop = "shared";
  std::string cpu_lease_dir = "/tmp/cocarry-cpu-leases";
  bool plots = true;
  bool csv = false;  // also export every table as CSV beside its .npy (csv/<payload>/)
  double k_n = 0.7;  // null-space gain of the run's controllers (the paper's 0.07 is 10x slower; docs/parameters.md)
  std::vector<std::string> controller_args;  // extra arguments for every cocarry-controller of the run
  std::vector<std::string> learner_args;     // extra arguments for every cocarry-learner training of the run
  double demo_settle_s = 5.0;  // a demonstration is recorded this long after the script's lowering ends [s]: the
                               // admittance (Psi_z / K = 400 / 300 N s/m / N/m = 1.3 s) lags the demonstrator by
                               // ~1.4 cm when the script ends; a shorter recording cuts the lowering short, and the
                               // segmentation takes the unsettled end as the lowering's rest level
  bool plan_only = false;      // print what the run would do (payloads, their starts and why, partner cases), exit
  bool reuse_demos = false;    // keep the demonstration logs already in the run folder: retrain and reproduce only
  int64_t logger_recv_buf_bytes = kRecvBufBytes;  // lcm-logger's socket receive buffer (see loggerArgv) [bytes]
  // The recorder of every run: "cocarry-logger" (`cocarry-logger record`: lcm-logger's log format, one thread fewer
  // per message and a 10^6-message subscription queue, so it does not drop when descheduled; BENCHMARKS.md,
  // "Session 7") or "lcm-logger" (the stock tool, whose fixed 30-message queue loses states beside a lockstep loop
  // faster than real time: 62-70 % of them beside the 11x loop under SCHED_FIFO, RELIABILITY.md).
  std::string recorder = "cocarry-logger";
  // The plant's --monitor-every in the demonstrations and the normal reproductions: FT_SENSOR and GROUND_TRUTH with
  // every N-th STATE (and at every stage change). Nothing downstream of those runs reads either channel (the learner
  // and report.py read STATE, DEMO_HANDLE_FT, TASK_STATUS); the partner suite's and the goals' runs, whose reports
  // read GROUND_TRUTH at every state, always publish both with every state.
  int monitor_every = 10;
  // auto: a payload the start configuration cannot hold starts from the null-space optimum (reconfigured before
  // grasping); always: every payload does; never: such a payload is refused.
  std::string prepare = "auto";
  /// auto: a payload whose share at the start configuration needs this fraction of a joint's torque limit or more
  /// is prepared too (at 4 kg the paper's q0 holds it at 0.97 of joint 2's: the lift's force MAE was 11 %) [-]
  double prepare_torque_ratio = 0.9;
  /// ... of holding its share (share), or all of it (full: were the partner to let go, the robot takes the whole
  /// load; at 3 kg from q0 a release during the lift sank 22.7 cm at 1.08 m/s, prepared 0 mm); auto: all of it for
  /// a payload the partner suite (--partner) runs a release at, its share otherwise
  std::string prepare_load = "auto";
  double prepare_max_drift_m = 0.005;  // the reconfiguration failed if the flange moved more than this (IV-B's 5 mm)
  // The user of the reproduction: "follow" (follows the robot's lead, people.user_follow_delay late) or "user" (the
  // demonstrations' script, blind to what the robot does: the robot then fights a partner on another timetable).
  std::string reproduction_user = "follow";
  // Two hosts (tools/netns/cocarry-twohost, docs/two-hosts.md). The bus URL of the run and of every cocarry process
  // it starts (empty: $LCM_DEFAULT_URL or the host-only default); a ttl > 0 URL needs allow_network, which is then
  // passed on to them too.
  std::string lcm_url;
  bool allow_network = false;
  // Non-empty: the robot's processes (plant, observer, controller) run in this network namespace
  // (`ip netns exec NAME`); the recorder, the learner, the report and cocarry-run itself stay where cocarry-run runs.
  std::string robot_netns;
  // --partner: a partner suite file (tools/pipeline/partner_suite.hpp; "default": config/partner_suite.yaml),
  // reproduced against after each of its payloads' normal reproduction. Empty: none.
  std::string partner_suite;
  // The partner suite's reproductions run with these controller arguments added (following the partner, the
  // anomaly monitor and its reactions: docs/partner.md).
  std::vector<std::string> partner_controller_args{"--repro-follow", "--repro-monitor"};
  // The normal reproductions' added controller arguments: the paper's fixed timetable, with the anomaly monitor on,
  // so that the report's false alarms of the normal reproductions are counted, not zero by construction.
  std::vector<std::string> reproduction_controller_args{"--repro-monitor"};
  // --goals: a goal set (tools/pipeline/goal_set.hpp; "default": config/goals_default.yaml): demonstrations to its
  // demonstration goals (the learner then also fits the TP carry), and after the normal reproduction of its payload
  // one reference demonstration and one reproduction with cocarry-perception in the loop per test goal. Empty: none.
  std::string goals_file;
  // The goal camera (cocarry-perception; its defaults are PerceptionOptions'): a mast camera on a pan unit. The
  // whole-body controller's null space turns the base by up to ~4 rad during a carry (measured), so a camera fixed
  // along the platform heading with a 1.2 rad half field of view loses the goal for seconds and the carry holds (goal
  // lost, measured); the pan unit turns the camera towards the last detection, faster than the base's yaw rate
  // (docs/goals.md). cocarry-run passes range_m, fov_half_angle_rad and pan_rate_rad_s to the process, and predicts
  // from them which test goal the robot cannot see from where it waits (inFieldOfView at the platform's start).
  PerceptionOptions goal_camera;
  // A reproduction whose goal the robot refuses before the task began: observed for this long (plant time) after the
  // refusal, to show nothing moves, then ended [s].
  double goal_refused_observe_s = 3.0;
  // A reproduction with perception whose goal has not been seen this long (plant time) after the plant started: the
  // robot waits at the start gate (nothing moves); ended, reported as not seen [s]. A marker in view is seen within
  // a few frames (15 Hz, 5 % dropouts, <= 0.1 s latency).
  double goal_unseen_observe_s = 3.0;
  // --goals: the payload's normal reproduction (the single-frame GMR, the goals' comparison and IV-C's row). Off
  // (--no-single-frame) where neither is wanted, e.g. a test of the goal rules that reuses a run's demonstrations.
  bool single_frame = true;
  // Payloads at once, each in its own private network namespace (demonstrations, training, reproduction); 0: one
  // per core. More lockstep loops than cores starve each other: measured with 3 on 2 cores under heavy load, the
  // plants' 0.5 s lockstep timeout fired (a demonstration free-running at real time is a broken one).
  int jobs = 0;
  // Internal (a worker of a parallel run): this payload only, from this scenario file, writing
  // run_status_<m>kg.json; the parent plans, prepares and reports.
  double worker_payload = -1;
  std::string worker_scenario;
  // Internal: the worker's share of the partner suite (--worker-partner): -1 every case after the reproduction (as a
  // serial run), -2 none (the parent runs them as workers of their own), i >= 0 only case i, on the payload's
  // models and demonstrations already in the run folder (no demonstrations, training or normal reproduction).
  int worker_partner = -1;
  std::vector<std::string> argv;  // the command line, for the workers
};

/// Returns 0 when every stage ran and every target was met, 3 when it ran but a target was missed; throws with
/// the reason when a stage failed.
int runPipeline(const PipelineOptions& opt);

}  // namespace cocarry::pipeline

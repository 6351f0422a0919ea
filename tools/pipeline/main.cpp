// cocarry-run: the main job. Demonstrations (lcm-logger records each), offline training, reproduction, report.
#include <chrono>
#include <ctime>
#include <iomanip>
#include <iostream>

#include "cocarry/bus/cli.hpp"
#include "cocarry/bus/sched.hpp"
#include "cocarry/tools/pipeline/pipeline.hpp"
#include "cocarry/tools/session/session.hpp"

using namespace cocarry;

int main(int argc, char** argv) {
  CLI::App app{"cocarry-run: demonstrate, learn, reproduce (the paper's experiment IV-C), as separate processes"};
  pipeline::PipelineOptions o;
  app.add_option("--out", o.out_dir, "run folder (default runs/<time>)")
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  app.add_option("--scenario", o.scenario, "scenario YAML (default config/scenario_default.yaml)");
  app.add_option("--payloads", o.payloads, "payloads [kg], e.g. 1,3,5 (default: the scenario's)")->delimiter(',');
  app.add_option("--demos", o.demonstrations, "demonstrations per payload (default: the scenario's)");
  app.add_option("--seed", o.seed, "demonstration seed base (default: the scenario's)");
  app.add_option("--k-lift", o.k_lift, "GMM components, lifting");
  app.add_option("--k-carry", o.k_carry, "GMM components, carrying");
  app.add_option("--k-lower", o.k_lower, "GMM components, lowering");
  app.add_flag("--bic", o.bic, "choose component counts by BIC");
  app.add_option("--clock", o.clock, "plant clock")->check(CLI::IsMember({"lockstep", "realtime"}));
  app.add_option("--rt-priority", o.rt_priority,
                 "real-time clock: the plant, observer and controller run under SCHED_FIFO at this priority (1-99; "
                 "0: the ordinary scheduler). When this process may not use SCHED_FIFO (not root, no CAP_SYS_NICE) "
                 "the default falls back to 0 with a warning; a value given here is then an error")
      ->check(CLI::Range(0, 99))
      ->capture_default_str();
  app.add_option("--pin-loop", o.pin_loop,
                 "auto: each lockstep run's processes on one core, leased among the machine's cocarry runs "
                 "(--cpu-lease-dir); shared: the same, but only while another lease is held (a loop alone is left "
                 "where the kernel puts it); off: the kernel places them")
      ->check(CLI::IsMember({"auto", "shared", "off"}))
      ->capture_default_str();
  app.add_option("--cpu-lease-dir", o.cpu_lease_dir, "directory of the core leases (--pin-loop auto, shared)");
  app.add_option("--stage-timeout-s", o.stage_wall_timeout_s, "wall-clock bound of any one run [s]");
  app.add_flag("!--no-plots", o.plots, "skip the figures");
  app.add_flag("--csv", o.csv,
               "also write every exported table as CSV beside its .npy in csv/<payload>/ (the reports read the .npy; "
               "cocarry-logger export makes either from any log later)");
  app.add_option("--kn", o.k_n, "null-space gain k_N of the controllers (paper: 0.07, which only rescales time)");
  app.add_option("--controller-arg", o.controller_args, "extra cocarry-controller argument (repeatable)")
      ->allow_extra_args(false);
  app.add_option("--learner-arg", o.learner_args,
                 "extra cocarry-learner argument of every training, e.g. --learner-arg=--stiffness-unconstrained "
                 "(repeatable)")
      ->allow_extra_args(false);
  app.add_option("--demo-settle-s", o.demo_settle_s,
                 "record each demonstration this long after the script's lowering ends [s]")
      ->check(CLI::Range(0.0, 60.0));
  app.add_option("--reproduction-user", o.reproduction_user,
                 "the reproduction's simulated user: follow (follows the robot's lead) or user (the script)")
      ->check(CLI::IsMember({"follow", "user"}));
  app.add_option("--prepare", o.prepare,
                 "auto: a payload the start configuration cannot hold, or holds near a joint's limit "
                 "(--prepare-torque-ratio), starts from the null-space optimum, reconfigured before grasping; "
                 "always: every payload; never: refuse one it cannot hold")
      ->check(CLI::IsMember({"auto", "always", "never"}));
  app.add_option("--prepare-torque-ratio", o.prepare_torque_ratio,
                 "auto: also prepare a payload whose share at the start configuration needs this fraction of a "
                 "joint's torque limit or more")
      ->check(CLI::Range(0.1, 1.0))
      ->capture_default_str();
  app.add_option("--prepare-load", o.prepare_load,
                 "the load --prepare-torque-ratio is of: share (the robot's share of the payload), full (all of "
                 "it: a partner who may let go; the robot then holds it where its torque margin allows) or auto "
                 "(full for a payload at which the --partner suite has a release, share otherwise)")
      ->check(CLI::IsMember({"auto", "share", "full"}))
      ->capture_default_str();
  app.add_option("--prepare-max-drift-m", o.prepare_max_drift_m,
                 "the preparing reconfiguration fails if the flange moves more than this [m]")
      ->check(CLI::PositiveNumber);
  app.add_flag("--plan-only", o.plan_only,
               "check the options, print what the run would do (each payload's start configuration and why, the "
               "partner suite's cases) and exit, recording nothing");
  app.add_flag("--reuse-demos", o.reuse_demos,
               "keep the demonstration logs of an earlier run in --out (same scenario, payloads and count): "
               "retrain from them and reproduce");
  app.add_option(
      "--lcm-url", o.lcm_url,
      "LCM URL of the run and of every process it starts (default: $LCM_DEFAULT_URL or the host-only "
      "udpm://239.255.76.67:7667?ttl=0, which lcm-spy can watch; mpudpm://239.255.76.67:7668?ttl=0 wakes each "
      "process only for its channels, but lcm-spy cannot see it: README, \"Watching a run\")");
  app.add_flag("--allow-network", o.allow_network,
               "allow a URL with ttl > 0 (traffic leaves the host; passed on to every process; README, trust model)");
  app.add_option("--robot-netns", o.robot_netns,
                 "run the plant, observer and controller in this network namespace (ip netns exec; two hosts: "
                 "tools/netns/cocarry-twohost)");
  app.add_option("--partner", o.partner_suite,
                 "partner suite (behaviours, payloads, times; 'default': config/partner_suite.yaml): after the "
                 "normal reproduction of each of its payloads, one reproduction per behaviour; report section "
                 "'partner'");
  app.add_option("--reproduction-controller-arg", o.reproduction_controller_args,
                 "controller arguments of the normal reproductions (repeatable; replaces the default)")
      ->capture_default_str();
  app.add_option("--partner-controller-arg", o.partner_controller_args,
                 "controller arguments of the partner suite's reproductions (repeatable; replaces the default)")
      ->capture_default_str();
  app.add_option("--goals", o.goals_file,
                 "goal set (demonstration goals, test goals; 'default': config/goals_default.yaml): demonstrations to "
                 "several goals, a TP carry, and per test goal a reproduction with cocarry-perception in the loop "
                 "beside a reference demonstration; report section 'goals' (docs/goals.md)");
  app.add_option("--goal-range-m", o.goal_camera.range_m,
                 "--goals: the goal camera's detection range from the platform (cocarry-perception) [m]")
      ->check(CLI::Range(0.1, 100.0))
      ->capture_default_str();
  app.add_option("--goal-fov-half-angle-rad", o.goal_camera.fov_half_angle_rad,
                 "--goals: the goal camera's half field of view about its axis (cocarry-perception) [rad]")
      ->check(CLI::Range(1e-3, M_PI + 1e-9))
      ->capture_default_str();
  app.add_option("--goal-pan-rate-rad-s", o.goal_camera.pan_rate_rad_s,
                 "--goals: the goal camera's pan unit, top rate towards the last detection (0: fixed along the "
                 "platform heading; the base turns by up to ~4 rad during a carry) [rad/s]")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option("--goal-refused-observe-s", o.goal_refused_observe_s,
                 "--goals: a reproduction whose goal is refused before the task began is observed this long after "
                 "the refusal (nothing may move), then ended [s]")
      ->check(CLI::Range(0.1, 60.0))
      ->capture_default_str();
  app.add_option("--goal-unseen-observe-s", o.goal_unseen_observe_s,
                 "--goals: a reproduction whose goal has not been seen this long after the start (plant time; the "
                 "robot waits, nothing may move) is ended and reported as not seen [s]")
      ->check(CLI::Range(0.5, 60.0))
      ->capture_default_str();
  app.add_flag("!--no-single-frame", o.single_frame,
               "--goals: skip the payload's normal (single-frame) reproduction: the goals section then has no "
               "single-frame comparison and the report no IV-C row for it");
  app.add_option("--recorder", o.recorder,
                 "recorder of every run: cocarry-logger (cocarry-logger record: lcm-logger's format, cheaper, never "
                 "drops for a full queue) or lcm-logger (the stock tool: loses states beside a lockstep loop faster "
                 "than real time)")
      ->check(CLI::IsMember({"lcm-logger", "cocarry-logger"}))
      ->capture_default_str();
  app.add_option("--monitor-every", o.monitor_every,
                 "demonstrations and normal reproductions: the plant publishes FT_SENSOR and GROUND_TRUTH with every "
                 "N-th state (and at every stage change; the partner suite and goals always with every state)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--jobs", o.jobs,
                 "payloads run at once, each in its own private network namespace, and a partner suite's cases once "
                 "their payload has trained (0: one per core; 1: one after another, in this namespace)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--worker-payload", o.worker_payload, "(internal) a parallel run's worker: this payload only")
      ->group("");
  app.add_option("--worker-scenario", o.worker_scenario, "(internal) the worker's scenario file")->group("");
  app.add_option("--worker-partner", o.worker_partner,
                 "(internal) the worker's partner cases: -1 all, -2 none, i only case i (on trained models)")
      ->check(CLI::Range(-2, 1000))
      ->group("");
  CLI11_PARSE(app, argc, argv);
  o.argv.assign(argv, argv + argc);
  try {
    if (o.clock == "realtime" && o.rt_priority > 0 && !bus::mayUseFifo(o.rt_priority)) {
      if (app.count("--rt-priority") > 0)
        throw std::runtime_error("--rt-priority " + std::to_string(o.rt_priority) +
                                 ": this process may not use SCHED_FIFO (run as root, or with CAP_SYS_NICE or an "
                                 "RLIMIT_RTPRIO of at least the priority); --rt-priority 0 runs the loop without it");
      std::cerr << "cocarry-run: WARNING: SCHED_FIFO not permitted here: the real-time loop runs with the ordinary "
                   "scheduler (--rt-priority 0), and other work on this machine can delay its ticks"
                << std::endl;
      o.rt_priority = 0;
    }
    session::ensureNetns(argc, argv);
    bus::installStopSignals();
    if (o.out_dir.empty()) {
      const std::time_t t = std::time(nullptr);
      char buf[32];
      std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", std::localtime(&t));
      o.out_dir = std::string("runs/") + buf;
    }
    const auto t0 = std::chrono::steady_clock::now();
    const int rc = pipeline::runPipeline(o);
    if (o.worker_payload > 0 || o.plan_only) return rc;
    std::cout << "cocarry-run: wall time " << std::fixed << std::setprecision(1)
              << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s" << std::endl;
    std::cout << "cocarry-run: " << (rc == 0 ? "all targets met" : "finished; some targets missed (see report)")
              << ". Run folder: " << o.out_dir << std::endl;
    return rc;
  } catch (const std::exception& e) {
    std::cerr << "cocarry-run: FAILED: " << e.what() << std::endl;
    return 1;
  }
}

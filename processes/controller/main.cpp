// cocarry-controller: whole-body admittance / tracking / reconfiguration / reproduction controller.
// Answers every STATE with one COMMAND; reads WRENCH_ESTIMATE, CONTROLLER_MODE and GMM_MODEL.
#include <cstdlib>
#include <iostream>
#include <map>

#include "cocarry/bus/cli.hpp"
#include "cocarry/bus/run_loop.hpp"
#include "cocarry/bus/sched.hpp"
#include "cocarry/processes/controller/controller_node.hpp"
#include "cocarry/util/parse.hpp"

using namespace cocarry;

int main(int argc, char** argv) {
  CLI::App app{"cocarry-controller: whole-body admittance control with force-capability optimisation"};
  bus::BusOptions bus_opt;
  bus::SchedOptions sched_opt;
  ControllerParams p;
  ControllerNodeOptions node_opt;
  ReproductionParams repro;
  std::string urdf = defaultUrdfPath();
  std::string mode_name = modeName(ControlMode::Idle);
  const auto vec = [](const auto& v) { return std::vector<double>(v.data(), v.data() + v.size()); };
  std::vector<double> lambda = vec(p.admittance.lambda), psi = vec(p.admittance.psi), gamma = vec(p.admittance.gamma),
                      w, w_tau = vec(p.capability.w_tau), u = vec(p.capability.u);
  bool no_nullspace = false;
  bus::addBusOptions(app, bus_opt);
  bus::addSchedOptions(app, sched_opt);
  int64_t recv_buf_bytes = kRecvBufBytes;
  app.add_option("--recv-buf-bytes", recv_buf_bytes,
                 "socket receive buffer to ask for (udpm; capped by net.core.rmem_max; 0: the kernel's) [bytes]")
      ->check(CLI::Range(int64_t{0}, int64_t{1} << 30))
      ->capture_default_str();
  bus::addConfigOption(app);
  app.add_option("--urdf", urdf, "robot model")->check(CLI::ExistingFile);
  app.add_option("--mode", mode_name, "initial mode")
      ->check(CLI::Validator(
          [](std::string& s) {
            const int m = modeFromName(s);
            return m >= 0 && m != static_cast<int>(ControlMode::SafeStop) ? std::string() : "unknown mode '" + s + "'";
          },
          "MODE"));
  app.add_option("--dt", p.dt, "loop period [s]");
  app.add_option("--lambda", lambda, "admittance Lambda, 3 values [N s^2/m]")->expected(3)->delimiter(',');
  app.add_option("--psi", psi, "admittance Psi, 3 values [N s/m]")->expected(3)->delimiter(',');
  app.add_option("--gamma", gamma, "admittance Gamma, 3 values [N/m]")->expected(3)->delimiter(',');
  app.add_option("--deadband", p.admittance.deadband, "force dead-band [N]");
  app.add_option("--kx", p.k_x, "position gain K_x [1/s]");
  app.add_option("--ko", p.k_o, "orientation gain K_o [1/s]");
  app.add_option("--weights", w, "pseudoinverse weights W, 11 values (wheels FL FR RL RR, joints 1-7)")
      ->expected(11)
      ->delimiter(',');
  app.add_option("--kn", p.k_n, "null-space gain k_N");
  app.add_flag("--no-nullspace", no_nullspace, "disable the force-capability optimisation");
  app.add_option("--w-tau", w_tau, "torque-limit scaling W_tau, 7 values")->expected(7)->delimiter(',');
  app.add_option("--u", u, "force direction u, 3 values")->expected(3)->delimiter(',');
  app.add_option("--alpha", p.capability.alpha, "sigma2 normalisation alpha");
  app.add_option("--w1", p.capability.w1, "weight of sigma1");
  app.add_option("--w2", p.capability.w2, "weight of sigma2");
  app.add_option("--velocity-fraction", p.velocity_fraction, "fraction of the URDF velocity limits used");
  app.add_option("--joint-limit-margin", p.joint_limit_margin, "distance kept from position limits [rad]");
  app.add_option("--joint-limit-avoid-speed", p.joint_limit_avoid_speed,
                 "null-space velocity away from an arm joint's limit at its margin (0: off) [rad/s]")
      ->capture_default_str();
  app.add_option("--joint-limit-avoid-zone", p.joint_limit_avoid_zone,
                 "... rising from 0 over this distance from the margin [rad]")
      ->capture_default_str();
  app.add_flag("--null-space-exclude,!--no-null-space-exclude", p.null_space_exclude,
               "only the task's solution pins an input at its bound; one the null-space motion alone takes out is left "
               "out of that motion (default; --no-null-space-exclude: whatever the sum takes out is pinned, the rule "
               "before session 19; ControllerParams::null_space_exclude)");
  app.add_option("--joint-limit-tolerance", p.joint_limit_tolerance,
                 "a joint beyond its limit by more than this latches the safe stop [rad]")
      ->capture_default_str();
  app.add_option("--max-arm-accel", p.max_arm_accel, "command rate limit, arm [rad/s^2]");
  app.add_option("--max-wheel-accel", p.max_wheel_accel, "command rate limit, wheels [rad/s^2]");
  app.add_option("--max-ee-speed", p.max_ee_speed, "reference speed limit [m/s]");
  app.add_option("--max-tracking-error", p.max_tracking_error, "the reference leads the flange by at most this [m]")
      ->capture_default_str();
  app.add_option("--saturated-tracking-error", p.saturated_tracking_error,
                 "... and by at most this while an arm joint is at its torque limit (anti-windup) [m]")
      ->capture_default_str();
  app.add_option("--saturated-joint-margin", p.saturated_joint_margin,
                 "a joint at its torque limit is bounded at its velocity plus this against its load [rad/s]")
      ->capture_default_str();
  app.add_option("--stale-state-s", p.stale_state_s, "state age limit [s]");
  app.add_option("--stale-wrench-s", p.stale_wrench_s, "wrench estimate age limit [s]");
  app.add_option("--monitor-settle-tick-gap-s", p.monitor_settle_tick_gap_s,
                 "a state this much later than the previous tick's (the controller paused) restarts the partner "
                 "monitor's settling time too [s]");
  app.add_option("--monitor-settle-wrench-lag-s", p.monitor_settle_wrench_lag_s,
                 "a wrench estimate lagging its state by more than this restarts the partner monitor's settling time "
                 "(--repro-restart-settle-s) [s]")
      ->capture_default_str();
  app.add_option("--saturation-ratio", p.saturation_ratio, "|tau| >= ratio*limit is saturation");
  app.add_option("--saturation-descent", p.saturation_descent,
                 "on a sustained torque saturation, reconfigure down the gravity-torque gradient, flange held, before "
                 "holding (0: zero "
                 "command)");
  app.add_option("--saturation-descent-speed", p.descent_speed, "commanded flange speed bound of that descent [m/s]");
  app.add_option("--saturation-descent-settle-speed", p.descent_settle_speed,
                 "the descent's flange speed bound once no joint is at its torque limit [m/s]")
      ->capture_default_str();
  app.add_option("--saturation-descent-clear-ratio", p.descent_clear_ratio,
                 "the descent ends when every arm |tau|/limit is below this");
  app.add_option("--saturation-static-ratio", p.saturation.static_ratio,
                 "a saturated joint whose static torque estimate is this fraction of its limit is sustained (stop)")
      ->capture_default_str();
  app.add_option("--saturation-sustain-s", p.saturation.sustain_s,
                 "a joint yielding this long (saturated, one torque sign, behind its command by the yield speed; "
                 "control/saturation.hpp) is sustained (stop); other saturations are ridden out [s]")
      ->capture_default_str();
  app.add_option("--saturation-yield-speed", p.saturation.yield_speed,
                 "a saturated joint lagging its command by this much in its torque's direction is yielding [rad/s]")
      ->capture_default_str();
  app.add_option("--saturation-recover-accel", p.saturation.recover_accel,
                 "a saturated joint whose lag shrinks faster than this is recovering, not yielding [rad/s^2]")
      ->capture_default_str();
  app.add_option("--saturation-clear-s", p.saturation.clear_s,
                 "a saturation ends after this long unsaturated (shorter gaps join the episode) [s]")
      ->capture_default_str();
  app.add_option("--payload-filter-s", p.payload_filter_s,
                 "low-pass time constant of the payload in the static torque estimate [s]")
      ->capture_default_str();
  app.add_option("--status-every", node_opt.status_every, "TASK_STATUS every N states")->check(CLI::PositiveNumber);
  app.add_option("--repro-tolerance-z", repro.tolerance_z, "lift/lower target reached within [m]");
  app.add_option("--repro-tolerance-xy", repro.tolerance_xy, "carry target reached within [m]");
  app.add_option("--repro-settle-speed", repro.settle_speed,
                 "a stage ends at its target once its motion is slower than this [m/s] (0: at once)");
  app.add_option("--repro-timeout-factor", repro.timeout_factor, "stage time-out / longest demonstration");
  app.add_option("--repro-carry-end-gain", repro.carry_end_gain,
                 "single-frame carry: feed-forward along start -> target at most this x the distance left to the "
                 "target (none past it: no creeping on; 0: off) [1/s]")
      ->capture_default_str();
  app.add_option("--repro-tp-approach-gain", repro.tp_approach_gain,
                 "TP carry's approach floor: speed towards the goal at least gain x distance (0: off) [1/s]")
      ->capture_default_str();
  app.add_option("--repro-tp-approach-speed", repro.tp_approach_speed, "TP carry's approach floor's top speed [m/s]")
      ->capture_default_str();
  app.add_option("--repro-tp-approach-from", repro.tp_approach_from,
                 "TP carry's approach floor: blended in from this progress along start -> goal to 1 [-]")
      ->capture_default_str();
  app.add_option("--repro-carry-input-noise", repro.carry_input_noise,
                 "carry GMR query-input noise [m] (bounds the sideways gain of thin components; 0: plain GMR)");
  app.add_flag("!--repro-absolute-height", repro.vertical_stage_frame,
               "query the lift/lower impedance at the absolute height (default: in the stage's frame)");
  app.add_flag("!--repro-carry-absolute", repro.carry_stage_frame,
               "query the carry GMR at the absolute position (default: in the carry's frame)");
  app.add_flag("!--repro-carry-gmr-only", repro.carry_compliant, "carry by GMR alone (no horizontal compliance)");
  // Following the partner and reacting to what they do (docs/partner.md).
  app.add_flag("--repro-follow", repro.follow, "carry at the partner's pace (force along the path), not GMR's alone");
  app.add_option("--repro-follow-force-ref", repro.follow_force_ref, "force along the path that doubles the pace [N]");
  app.add_option("--repro-follow-rate-max", repro.follow_rate_max, "pace bound relative to the demonstrations");
  app.add_option("--repro-follow-tau", repro.follow_tau, "pace estimate time constant [s]");
  app.add_option("--repro-follow-ti", repro.follow_ti, "integral time of the pace law [s] (0: proportional only)");
  app.add_option("--repro-follow-lag-ref", repro.follow_lag_ref,
                 "the far end's lead along the carry (pivot encoder) that doubles, behind it stops, the pace [m] "
                 "(0: off)")
      ->capture_default_str();
  app.add_option("--repro-follow-lag-td", repro.follow_lag_td,
                 "... plus this many seconds of the lead's rate (the partner's speed relative to the robot's) [s] "
                 "(0: off)")
      ->capture_default_str();
  app.add_option("--repro-follow-lag-rate-window-s", repro.follow_lag_rate_window_s,
                 "the window the lead's rate is taken over [s] (at most 0.25)")
      ->capture_default_str();
  app.add_flag("--repro-monitor", repro.monitor, "anomaly score, partner events and reactions (docs/partner.md)");
  app.add_option("--repro-monitor-lift", repro.monitor_lift, "the score raises events in the lift (1/0)")
      ->capture_default_str();
  app.add_option("--repro-monitor-carry", repro.monitor_carry, "the score raises events in the carry (1/0)")
      ->capture_default_str();
  app.add_option("--repro-monitor-lower", repro.monitor_lower, "the score raises events in the lowering (1/0)")
      ->capture_default_str();
  app.add_option("--repro-lower-swing-events", repro.lower_swing_events,
                 "the pivot encoder's swing rules (push, stumble) raise events in the lowering too (1/0)")
      ->capture_default_str();
  app.add_option("--repro-outside-horizontal-margin", repro.outside_horizontal_margin,
                 "lift and lowering unscored: the score's horizontal part alone raises events at this multiple of the "
                 "stage's threshold (0: off)")
      ->capture_default_str();
  app.add_option("--repro-lift-swing-events", repro.lift_swing_events,
                 "the pivot encoder's swing rules (push, stumble; the swing across the object) raise events in the "
                 "lift too (1/0)")
      ->capture_default_str();
  app.add_flag("--repro-anomaly-nll", repro.nll_events,
               "also raise events when the (position, force) NLL exceeds its calibrated threshold");
  app.add_option("--repro-anomaly-on-ticks", repro.hysteresis.on_ticks, "ticks over the threshold to raise an event");
  app.add_option("--repro-anomaly-off-ticks", repro.hysteresis.off_ticks, "ticks under clear ratio to clear it");
  app.add_option("--repro-anomaly-clear-ratio", repro.hysteresis.clear_ratio, "clear below this * threshold");
  app.add_option("--repro-support-floor", repro.scorer.support_floor, "support force measurement accuracy [N]");
  app.add_option("--repro-support-damping", repro.support_damping,
                 "Psi_z of the support force -f_z + Psi_z z' (the admittance's) [N s/m]");
  app.add_option("--repro-stop-rate", repro.stop_rate, "following: pace below this mid-carry is a stop");
  app.add_option("--repro-stop-speed", repro.stop_speed, "fixed pace: flange speed below this is a stop [m/s]");
  app.add_option("--repro-stop-force", repro.stop_force_n,
                 "fixed timetable: the partner holds back with at least this along the path to count as stopped [N]");
  app.add_option("--repro-impulse-force", repro.impulse_force_n, "horizontal force of an impulse (else a push) [N]");
  app.add_option("--repro-push-lead-cos", repro.push_lead_cos,
                 "a push whose force points along the carry's learned direction within this cosine is the partner "
                 "leading: no event (above 1: off) [-]")
      ->capture_default_str();
  app.add_option("--repro-impulse-rate", repro.impulse_rate_n_s,
                 "... or a horizontal force that rose at least this fast as the score went over is an impulse [N/s]");
  app.add_option("--repro-impulse-rise-window-s", repro.impulse_rise_window_s,
                 "the rise is measured from the smallest horizontal force in this window before the score went over "
                 "[s]")
      ->capture_default_str();
  app.add_option("--repro-impulse-max-s", repro.impulse_max_s, "an impulse lasting longer is a push [s]");
  app.add_option("--repro-impulse-swing-accel", repro.impulse_swing_accel,
                 "pivot encoder: a swing accelerating at this or more is an impulse (a stumble) [m/s^2]");
  app.add_option("--repro-capacity-ratio", repro.capacity_ratio, "|tau| / limit that is capacity_exceeded");
  app.add_option("--repro-capacity-clear-ratio", repro.capacity_clear_ratio, "... cleared below this");
  app.add_option("--repro-force-bound", repro.force_bound, "push / impulse: horizontal force yielded to [N]");
  app.add_option("--repro-hold-stiffness", repro.hold_stiffness, "reaction hold spring in the admittance [N/m]");
  app.add_option("--repro-stop-drop-ratio", repro.stop_drop_ratio,
                 "lowering and lift: the far end's vertical speed falling by this fraction between the encoder's "
                 "windows arms the stop rule");
  app.add_option("--repro-lift-stop-rule", repro.lift_stop_rule,
                 "the lift has the lowering's stop rule (pivot encoder: the grasp rises, the partner's end stands) "
                 "(1/0)")
      ->capture_default_str();
  app.add_option("--repro-lower-lead-m", repro.lower_lead_m,
                 "lowering: the robot's end goes at most this far below the partner's before it waits for them "
                 "(pivot encoder; 0: off) [m]");
  app.add_option("--repro-stop-slow-window-s", repro.stop_slow_window_s,
                 "carry, a slow robot: the stop rule on displacements over two windows this long [s]");
  app.add_option("--repro-stop-slow-travel-m", repro.stop_slow_travel_m,
                 "... the grasp moving this far across the object in a window while the far end stands [m]");
  app.add_option("--repro-stop-slow-expect-speed", repro.stop_slow_expect_speed,
                 "... where GMR expects at least this speed [m/s]");
  app.add_option("--repro-lower-level-phase", repro.lower_level_phase,
                 "lowering: the partner's level it follows is taken when the carry is this far (phase) [-]");
  app.add_option("--repro-stop-walk-on-m", repro.stop_walk_on_m,
                 "a stop the robot stands for lasts until the far end has moved this far from where it stood [m]");
  app.add_option("--repro-stop-walk-on-s", repro.stop_walk_on_s,
                 "... or has moved at half of the stop's expected speed for this long [s]");
  app.add_option(
      "--repro-hold-damping", repro.hold_damping,
      "lift / lowering: a reaction's hold brakes the vertical admittance velocity with this damping [N s/m]");
  app.add_option("--repro-return-stiffness", repro.return_stiffness, "push: spring back to its start [N/m]");
  app.add_option("--repro-descent-speed", repro.descent_speed, "controlled descent speed [m/s]");
  app.add_option("--repro-safe-height", repro.safe_height, "descent ends this far above the start height [m]");
  app.add_option("--repro-restart-settle-s", repro.restart_settle_s,
                 "after the controller's own stop on stale inputs, no partner event is raised for this long [s]")
      ->capture_default_str();
  app.add_option("--repro-resume-s", repro.resume_s,
                 "after an event clears, the feed-forward ramps back over this [s]");
  app.add_option("--repro-stop-ramp-s", repro.stop_ramp_s, "a stop's feed-forward goes to zero over this [s]");
  // Pivot encoder rules (STATE.pivot_encoder, docs/partner.md): on when the encoder is there and the length is given.
  app.add_option("--repro-object-length", repro.object_length,
                 "grasp -> far end of the held object, for the pivot encoder's rules [m] (0: off)");
  app.add_option("--repro-encoder-tau", repro.encoder_tau, "pivot encoder axis low-pass time constant [s]");
  app.add_option("--repro-encoder-window", repro.encoder_window_s, "far-end velocity difference window [s]");
  app.add_option("--repro-stop-far-ratio", repro.stop_far_ratio,
                 "stopped: far end's speed along the path below this fraction of GMR's [-]");
  app.add_option("--repro-stop-expect-speed", repro.stop_expect_speed,
                 "... while the grasp moves across the object and GMR expects at least this [m/s]");
  app.add_option("--repro-stop-decel", repro.stop_decel,
                 "... after the far end's speed across the object fell at least this fast [m/s^2]");
  app.add_option("--repro-push-swing-speed", repro.push_swing_speed,
                 "pushing: far end's horizontal speed relative to the grasp at or above this [m/s]");
  app.add_option(
         "--repro-push-lead-force", repro.push_lead_force_n,
         "pivot encoder: a swing ahead towards the carry's side with the flange pulled forward along the object "
         "by at least this is the partner leading, no event (inf: off) [N]")
      ->capture_default_str();
  app.add_option("--repro-push-lead-return", repro.push_lead_return_m,
                 "... the lead lasts until the far end has swung back to within this of where it began, or the pull "
                 "has fallen under half of --repro-push-lead-force [m]")
      ->capture_default_str();
  app.add_option("--repro-release-fall-speed", repro.release_fall_speed,
                 "released: far end falling relative to the grasp at this speed or faster [m/s]");
  app.add_option("--repro-release-level", repro.release_level_m,
                 "released until the far end is back within this of its carry height [m]");
  app.add_option("--repro-level-settle-speed", repro.level_settle_speed,
                 "that height is taken as a stage begins once the far end's vertical speed relative to the grasp has "
                 "been under this [m/s] ...")
      ->capture_default_str();
  app.add_option("--repro-level-settle-s", repro.level_settle_s, "... for this long [s]")->capture_default_str();
  app.add_option(
      "--wrench-sync-timeout-s", node_opt.wrench_sync_timeout_s,
      "real-time plant: wait this long for the wrench of the previous state before answering (0: never) [s]");
  app.add_option("--lockstep-wrench-sync-timeout-s", node_opt.lockstep_wrench_sync_timeout_s,
                 "lockstep plant: the same wait (sim time stands still meanwhile) [s]");
  app.add_flag("--wake-on-every-wrench", node_opt.wake_on_every_wrench,
               "wake for every WRENCH_ESTIMATE (default: only while a state waits for its estimate; otherwise the "
               "estimate is taken when the next state arrives)");
  app.add_flag("--wait-for-models", node_opt.wait_for_models, "reproduce: answer no state before the models are in");
  std::string carry_tp_model;
  app.add_option("--carry-tp-model", carry_tp_model,
                 "TP-GMM carry model (cocarry-gmm tp-fit): the carry heads for the goal on GOAL (docs/goals.md)")
      ->check(CLI::ExistingFile);
  app.add_option("--goal-stale-s", node_opt.goal.stale_s, "no valid GOAL for this long: goal flagged stale [s]");
  app.add_option("--goal-lost-s", node_opt.goal.lost_s, "no valid GOAL for this long: the carry stops and holds [s]");
  app.add_option("--goal-tau-s", node_opt.goal.tau_s, "goal re-targeting filter time constant [s]");
  app.add_option("--goal-max-travel-m", node_opt.goal.max_base_travel_m, "farthest reachable goal [m]");
  app.add_option("--goal-max-height-offset-m", node_opt.goal.max_height_offset_m,
                 "placing height at most this above/below the flange [m]");
  app.add_option("--goal-hold-ramp-s", node_opt.goal_hold_ramp_s, "lost goal: carry ramped to rest over [s]");
  app.add_option("--payload-kg", node_opt.payload_kg,
                 "payload assumed by the goal reachability check (0: its capability is not judged) [kg]")
      ->capture_default_str();
  app.add_option("--payload-share", node_opt.goal.payload_share,
                 "fraction of the payload's weight the robot holds (the partner the rest) [-]")
      ->capture_default_str();
  std::vector<std::string> obstacles;
  app.add_option("--goal-obstacle", obstacles,
                 "a modelled obstacle x,y,r in the task frame, radius including the robot's and the object's "
                 "clearance (repeatable): a goal inside or behind one is refused [m]");
  app.add_option("--goal-max-torque-ratio", node_opt.goal.max_torque_ratio,
                 "a goal whose placing height needs more than this fraction of a joint's torque limit to hold the "
                 "payload's share is refused (payload beyond the arm's capability) [-]")
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    p.admittance.lambda = Eigen::Vector3d(lambda[0], lambda[1], lambda[2]);
    p.admittance.psi = Eigen::Vector3d(psi[0], psi[1], psi[2]);
    p.admittance.gamma = Eigen::Vector3d(gamma[0], gamma[1], gamma[2]);
    p.admittance.dt = p.dt;
    if (!w.empty()) p.w = Eigen::Map<const Vector11d>(w.data());
    p.capability.w_tau = Eigen::Map<const Vector7d>(w_tau.data());
    p.capability.u = Eigen::Vector3d(u[0], u[1], u[2]);
    if (!(p.capability.u.norm() > 0)) throw InputError("--u must be a non-zero direction");
    p.nullspace = !no_nullspace;
    for (const auto& o : obstacles) node_opt.goal.obstacles.push_back(parseObstacle(o));
    p.validate();
    if (app.count("--repro-support-damping") == 0) repro.support_damping = p.admittance.psi.z();
    repro.validate();
    if (!carry_tp_model.empty()) node_opt.carry_tp = learning::loadTpModel(carry_tp_model);
    node_opt.validate();
    const RobotModel model = RobotModel::load(urdf);
    const WmmKinematics kin(model);
    // GMM_MODEL is a bulk channel: give the socket room for a burst of models next to the 1 kHz state traffic (the
    // kernel's default buffer overflows under a burst and drops datagrams silently). The kernel caps the request at
    // net.core.rmem_max.
    if (bus_opt.url.empty()) {
      const char* env = std::getenv("LCM_DEFAULT_URL");
      bus_opt.url = (env && *env) ? env : bus::kDefaultUrl;
    }
    bus_opt.url = bus::withRecvBuffer(bus_opt.url, recv_buf_bytes);
    const std::string sched = bus::applySched(sched_opt);
    bus::Bus bus(bus_opt);
    bus::ProcessMonitor monitor(bus, "cocarry-controller");
    ControllerNode node(bus, monitor, kin, p, static_cast<ControlMode>(modeFromName(mode_name)), node_opt, repro);
    bus::installStopSignals();
    monitor.publishHealth();
    std::cerr << "cocarry-controller: mode " << mode_name << ", null space " << (p.nullspace ? "on" : "off") << ", on "
              << bus.url() << (sched.empty() ? "" : ", " + sched) << std::endl;
    return bus::RunLoop(bus, node).run([] { return bus::stopFlag().load(); });
  } catch (const std::exception& e) {
    std::cerr << "cocarry-controller: " << e.what() << std::endl;
    return 1;
  }
}

#pragma once
// Whole-body velocity controller of the WMM (no LCM):
//   x_dot_r = x_dot_d + K_x (x_d - x)            position, eq. (3); orientation held by omega_r = K_o e_o
//   v_r     = J# x_dot_r + (I - J# J) v_N          J: 6x11 task-frame pose Jacobian, J# weighted damped pinv
//   v_N     = k_N [0_4; grad sigma(q_m)]           eqs. (4)-(6), force capability along u
// The reference x_d comes from the mode: admittance (eq. 2, driven by the wrench estimate), tracking,
// reconfiguration (held), or a TaskPolicy (learned reproduction). Limits are enforced by scaling the null-space
// part first and the task part only if it alone violates a bound and the sum does too (a null-space motion away
// from a bound may be what keeps a joint inside it), so the task direction is never distorted.
// Safety: non-finite input, stale state or wrench -> zero velocity and a named reason; torque saturation or a
// joint past its limit -> latched safe stop (zero velocity: the plant's motors hold the arm and the object).
// A state that says the plant is holding (its command watchdog fired) is answered from rest: zero command, rate
// limiter at zero, references re-seeded, however many such states come (a backlog after a stall included).
#include <array>
#include <memory>
#include <string>

#include "cocarry/control/admittance.hpp"
#include "cocarry/control/saturation.hpp"
#include "cocarry/model/force_capability.hpp"
#include "cocarry/model/pseudoinverse.hpp"
#include "cocarry/model/robot_state.hpp"
#include "cocarry/util/vocabulary.hpp"

namespace cocarry {

enum class StopReason {
  None = 0,
  StaleState,
  StaleWrench,
  TorqueSaturation,
  JointLimit,
  NonFinite,
  NoPolicy,
  PlantHolding,  // the plant's watchdog holds the robot (or it just started): we answer from rest; not a fault
};
const char* toString(StopReason r);
const char* toString(ControlMode m);

struct ControllerParams {
  double dt = kControlDt;       // loop period [s] (admittance.dt must equal it)
  AdmittanceParams admittance;  // eq. (2)
  double k_x = 50.0;            // position gain K_x [1/s]
  double k_o = 50.0;            // orientation gain K_o [1/s]
  // Pseudoinverse weights W (cost v^T W v; wheels 0..3 in (rad/s)^-2, arm 4..10). The paper does not give W.
  // A wheel rate of 1 rad/s moves the platform only r = 0.076 m/s, so W_wheel = 1 makes platform motion ~170x dearer
  // than arm motion and the arm stretches to singularity on a long carry. W_wheel = 5e-4 ~ 0.1 r^2 prices 1 m/s of
  // platform motion like 0.3 rad/s of one joint: the platform carries large displacements, the arm stays folded.
  Vector11d w = (Vector11d() << 5e-4, 5e-4, 5e-4, 5e-4, 1, 1, 1, 1, 1, 1, 1).finished();
  PinvOptions pinv;
  bool nullspace = true;             // force-capability optimisation on
  double k_n = 0.07;                 // null-space gain k_N
  CapabilityParams capability;       // u, W_tau, alpha, w1, w2
  double velocity_fraction = 1.0;    // fraction of the URDF velocity limits used (0..1]
  double joint_limit_margin = 0.05;  // keep this far from position limits [rad]
  double joint_limit_gain = 5.0;     // allowed speed towards a limit = gain * distance [1/s]
  // Joint-limit avoidance in the null space (0, the default: off, the paper's v_N alone): within
  // joint_limit_avoid_zone of the margin an arm joint gets a null-space velocity away from its limit, rising linearly
  // to joint_limit_avoid_speed at the margin, added to k_N grad sigma (gradient projection). The task is untouched
  // (projected). Not the default: it did not end the 5 kg lowering's stall (5.7 cm above the placing height with
  // or without it at 0.2 and 0.5 rad/s, session 18; the cause was the pinning, see null_space_exclude); at 2 kg the
  // lowering force MAE is 9.0 / 8.6 % at 0.2 / 0.5 (9.4 % off); and the goals' TP carry at 0.5 trained a different
  // model (log-likelihood 29.7 vs 28.8 nats) that missed its velocity target (26 %) [rad/s, rad].
  double joint_limit_avoid_speed = 0.0;
  double joint_limit_avoid_zone = 0.3;
  // What the null-space motion may pin. true (the default): only the task's own solution pins an input at its
  // bound; an input the null-space motion alone would take out of its bounds is left out of that motion (the task's
  // value kept). false (before session 19): an input that task + null-space motion takes out is pinned and the task
  // solved again without it, whoever took it out. Why (sessions 18-19, docs/parameters.md): near the sigma optimum
  // the gradient's projection asked 21 rad/s of a wheel, the old rule pinned the wheel at its 20 rad/s bound, solved
  // the task around it, then pinned the elbow, and the rest was near-singular: the 4 and 5 kg lowerings stalled 5 cm
  // above the placing height and the 1-3 kg demonstrations stopped 4-5 mm short of the demonstrator's. With it every
  // lowering of 1-5 kg reaches its placing height (within 0.2 mm); together with tolerance_z = 1 mm
  // (ReproductionParams) the lowering force MAE is 2.3-6.9 % (paper 8.35 %).
  bool null_space_exclude = true;
  // A joint counts as past its limit (latched safe stop) when beyond it by more than this [rad]: a joint pressed into
  // its hard stop by an external load sits at the limit, not past it (the plant's stop let the wrist 1.4 mrad past at
  // the impact and 0.0 mrad after, its motor saturated at 16 N m, when the partner re-grasped and pulled the box;
  // RELIABILITY.md "Partner behaviours"). About 3.5 times that.
  double joint_limit_tolerance = 5e-3;
  double max_arm_accel = 5.0;        // command rate limit, arm [rad/s^2]
  double max_wheel_accel = 40.0;     // command rate limit, wheels [rad/s^2]
  double stop_accel_factor = 3.0;    // stops (faults, safe stop) ramp down this many times faster
  double max_ee_speed = 0.5;         // Cartesian reference speed limit [m/s] (Kinova twist limit)
  double max_tracking_error = 0.05;  // reference never leads the flange by more [m]
  // ... and by at most this while an arm joint is at its torque limit [m] (anti-windup). The saturated motor already
  // gives all it has; a reference left 5 cm above a yielding flange winds up into a jump once the load passes (a
  // released 5 kg box's swing yielded the grasp 5.6 cm and the lead threw it back 6 cm above where it began, at
  // 0.5 m/s, saturating again until the saturation judge's safe stop). Too small a lead lets the motor off its limit
  // while the flange still yields (3 mm: the 3 kg release from q0 dropped 3.2 cm, the 5 kg one 6.7 cm); at 1 cm (and
  // saturated_joint_margin below) 2.6 and 5.8 cm, never above the release height, the task completed; at 3 cm the
  // 5 kg release in the lift rose 6.7 cm above it again (docs/partner.md "The swing's peaks").
  double saturated_tracking_error = 0.01;
  // A joint at its torque limit cannot go faster against its load than it goes: the task solve bounds it there
  // (plus this, so that its motor stays at the limit and a yield still shows as the saturation judge's lag, above
  // its yield_speed) and gives the rest of the task to the joints that can [rad/s]. Without it the solve asked the
  // saturated joint for the flange's whole correction while the others stood by (docs/partner.md "The swing's
  // peaks").
  double saturated_joint_margin = 0.15;
  double stale_state_s = 0.02;   // state older than this by receipt -> zero command [s]
  double stale_wrench_s = 0.02;  // wrench estimate older than this (receipt or state clock) -> zero [s]
  // A wrench estimate lagging its state by more than this (the observer late, still under the stale limit) restarts
  // the partner monitor's settling time (PolicyInput::since_restart_s, as the restart after stale inputs does): when
  // the observer catches up its estimate jumps, and that jump is the observer's, not the partner's [s].
  double monitor_settle_wrench_lag_s = 0.005;
  // A state more than this later (state clock) than the one of the controller's previous tick (the controller itself
  // descheduled: it skipped states and resumes on the latest) restarts the settling time too: its command was held
  // through the gap and the flange force's transient after it is the robot's. In a suite the observer stalled 26 ms
  // with the controller waiting for its estimate; it resumed on fresh inputs (no stale stop, no lag), the flange
  // force jumped 3.3 -> 8.4 N as it did, and that was named partner_impulse, held as partner_pushing against the fast
  // partner to the end (partner.lead0.6_realtime). Lockstep never skips a state [s].
  double monitor_settle_tick_gap_s = 0.005;
  double saturation_ratio = 0.999;  // |tau| >= ratio * limit counts as saturated
  bool stop_on_saturation = true;   // a sustained saturation latches the safe stop
  // Momentary or sustained (control/saturation.hpp): only a sustained saturation (the static load beyond a joint's
  // limit, or a saturation lasting saturation.sustain_s) latches the safe stop; a momentary one (a dynamic peak: the
  // swing of a released box) is ridden out, the mode's commands continue, and it is reported (ControllerOutput::
  // saturation; the node raises FAULT torque_peak while it lasts).
  SaturationParams saturation;
  double payload_filter_s = 0.5;  // low-pass time constant of the payload the static estimate uses [s]
  // Torque saturation's safe stop (a sustained one): a zero command cannot hold a load beyond a motor's torque (the
  // arm sinks until it hangs), so with saturation_descent the stop first moves the arm down the gradient of the
  // gravity-torque cost sum_i (tau_i / limit_i)^4 (the arm's and tool's gravity plus the payload estimated from the
  // wrench, model/arm_kinematics.hpp), the joints at their torque limit left out (they cannot follow), which folds
  // the load towards the saturated joints' axes, with the commanded flange speed at most descent_speed while a joint
  // is at its limit (the fall lasts until the fold has shortened the lever) and descent_settle_speed after, until
  // every |tau| / limit is under descent_clear_ratio; then it holds (zero command). false: zero command at once.
  bool saturation_descent = true;
  double descent_speed = 0.5;  // commanded flange speed bound during the descent [m/s] (the fold must outrun the fall:
                               // 3 kg at q0 sinks at 1.4 m/s^2 from the first state; RELIABILITY.md)
  double descent_settle_speed = 0.1;  // ... once no joint is at its limit (the fall arrested), down to the clear ratio
  double descent_clear_ratio = 0.9;   // descent ends when every arm |tau| / limit is below this [-]
  double descent_max_payload = 20.0;  // payload estimate bound [kg] (the wrench estimate in a fall is rough)
  double track_tolerance = 1e-3;      // TRACK: target reached [m]
  void validate() const;              // throws InputError naming the bad value
};

/// What a task policy (e.g. learned reproduction) asks of the controller each tick.
struct PolicyOutput {
  Eigen::Vector3d xdot_ff = Eigen::Vector3d::Zero();       // feed-forward reference velocity [m/s]
  Eigen::Vector3d force_offset = Eigen::Vector3d::Zero();  // added to the measured force on compliant axes [N]
  std::array<bool, 3> compliant{{false, false, false}};    // axes driven by the admittance
  bool done = false;
  // Status, for TASK_STATUS and reports.
  int stage = kStageIdle;                            // policy-defined stage code (kStageIdle: none)
  double stage_time = 0, stage_max = 0;              // [s]
  Eigen::Vector3d target = Eigen::Vector3d::Zero();  // current stage target [m]
  bool fallback = false;                             // a learned model was queried far from its data
  // Partner monitoring (control/reproduction.hpp; docs/partner.md).
  double anomaly_score = 0, anomaly_threshold = 0;    // [sigma]
  double anomaly_nll = 0, anomaly_nll_threshold = 0;  // [nats per dimension]
  double phase = 0, phase_rate = 1;                   // [-]
  int event = 0;                                      // task_status_t EVENT_*
  /// The policy wants PolicyInput::static_torque_ratio from the next tick on (a reaction that judges the margin:
  /// one gravity pass per tick while it lasts, none otherwise).
  bool wants_static_load = false;
};

struct PolicyInput {
  double t = 0;                                     // time since the policy started [s]
  Eigen::Vector3d x = Eigen::Vector3d::Zero();      // flange position [m]
  Eigen::Vector3d xdot = Eigen::Vector3d::Zero();   // flange velocity (J qd) [m/s]
  Eigen::Vector3d force = Eigen::Vector3d::Zero();  // measured external force [N]
  double torque_ratio = 0;                          // largest arm |tau_measured| / tau_limit [-]
  /// Largest arm |tau_g(q)| / tau_limit with the low-passed payload from the wrench (the load at rest in this
  /// configuration: a swing's peaks, which the measured torque follows, do not count), when the policy asked for it
  /// (PolicyOutput::wants_static_load); negative: not computed [-].
  double static_torque_ratio = -1;
  /// Pivot encoder, when fitted (RobotStateData::pivot_encoder): the held object's long axis (grasp -> far end), a
  /// unit vector in the task frame [-].
  Eigen::Vector3d object_axis = Eigen::Vector3d::UnitX();
  bool object_axis_valid = false;
  /// Since the controller last restarted from its own stop on stale inputs (state or wrench late: it zeroes its
  /// command and re-seeds once they are fresh), or last answered with a wrench estimate lagging its state by more
  /// than ControllerParams::monitor_settle_wrench_lag_s, or on a state more than
  /// ControllerParams::monitor_settle_tick_gap_s after its previous tick's; large when none happened [s].
  double since_restart_s = 1e9;
};

class TaskPolicy {
 public:
  virtual ~TaskPolicy() = default;
  virtual void start(const PolicyInput& in) = 0;
  virtual PolicyOutput update(const PolicyInput& in) = 0;
};

struct ControllerInput {
  RobotStateData state;
  Vector6d wrench = Vector6d::Zero();  // external flange wrench estimate, task frame [N, N m]
  bool wrench_valid = false;
  int64_t wrench_utime = 0;  // state clock of the state the estimate came from [us]
  double state_age_s = 0;    // since receipt [s] (wall clock)
  double wrench_age_s = 0;   // since receipt [s] (wall clock)
};

struct ControllerOutput {
  Vector11d v = Vector11d::Zero();  // command [rad/s]
  ControlMode mode = ControlMode::Idle;
  StopReason reason = StopReason::None;  // why the command is zero (None if running)
  int reason_joint = -1;                 // joint index for saturation / limit reasons
  Eigen::Vector3d x = Eigen::Vector3d::Zero(), xdot = Eigen::Vector3d::Zero(), x_ref = Eigen::Vector3d::Zero();
  CapabilityValue capability;
  double task_scale = 1, null_scale = 1;
  int pinned = 0;                // inputs held at a bound by the limit handling this tick
  double sigma_min = 0;          // smallest singular value of J W^-1/2 when below pinv.epsilon (it damps), else epsilon
  SaturationVerdict saturation;  // this tick's torque saturation (a momentary one is ridden out, not a stop)
  PolicyOutput policy;
};

class WholeBodyController {
 public:
  WholeBodyController(const WmmKinematics& kin, const ControllerParams& p);

  /// Mode request; the references are re-seeded from the measured state at the next tick.
  void setMode(ControlMode m);
  void setNullspace(bool on) { p_.nullspace = on; }
  void setTrackTarget(const Eigen::Vector3d& x, double speed);
  void setPolicy(std::shared_ptr<TaskPolicy> policy) {
    policy_ = std::move(policy);
    need_seed_ = true;
    policy_started_ = false;
    policy_t_ = 0;
  }
  bool hasPolicy() const { return policy_ != nullptr; }
  /// Leaves a latched safe stop (operator action) into `m`.
  void resetSafeStop(ControlMode m);
  /// An operator's mode request, the way the bus delivers them: while a safe stop is latched only IDLE is taken
  /// (it acknowledges the stop and clears it; motion needs a second, separate request), anything else is refused
  /// and false returned. Otherwise as setMode.
  bool requestMode(ControlMode m);

  const ControllerOutput& tick(const ControllerInput& in);

  ControlMode mode() const { return mode_; }
  const ControllerParams& params() const { return p_; }
  const WmmState& kinematics() const { return ws_; }

  /// Bounds of each input for the current state: exposed for tests.
  void inputBounds(const RobotStateData& s, Vector11d& lo, Vector11d& hi) const;
  /// The largest s in [0,1] with lo <= base + s*dir <= hi (base must itself be within bounds).
  static double maxScale(const Vector11d& base, const Vector11d& dir, const Vector11d& lo, const Vector11d& hi);

 private:
  // The steps of tick, in order. The first three return false when the tick's output is already decided (a zero
  // command and its reason).
  /// Safety: finite input (then the kinematics of the state), latched stops, idle, a holding plant, stale inputs.
  bool safeToMove(const ControllerInput& in);
  /// A sustained torque saturation or a joint past its limit, while moving: latches the safe stop (returns true).
  bool latchSafeStop(const RobotStateData& s);
  /// This tick's saturation verdict (out_.saturation): saturated joints and their static torque estimates.
  void judgeSaturation(const ControllerInput& in);
  /// Stale state or wrench: zero now, re-seed once they are fresh again.
  bool inputsFresh(const ControllerInput& in);
  /// References: re-seeds (and starts the policy) if needed, then the mode's reference velocity x_dot_d.
  bool referenceVelocity(const ControllerInput& in, Eigen::Vector3d& xdot_d);
  /// Limits and integrates the reference x_d; returns the task twist x_dot_r (eq. 3, orientation held).
  Vector6d taskVelocity(Eigen::Vector3d xdot_d);
  /// Null space: v_N = k_N [0_4; grad sigma] (and the capability value of the state), from the forward pass in ws_.
  Vector11d nullSpaceVelocity(const RobotStateData& s);
  /// Task solve with limits: J# x_dot_r + (I - J# J) v_N within the input bounds, pinning then scaling.
  Vector11d solveWithLimits(const RobotStateData& s, const Vector6d& xr, const Vector11d& vn);

  /// Torque saturation's descent (ControllerParams::saturation_descent); false once the torques are under the clear
  /// ratio (the caller then holds).
  bool descend(const ControllerInput& in);
  void seed(const RobotStateData& s);
  void zero(StopReason r, int joint = -1);
  Vector11d rateLimited(const Vector11d& target, double accel_factor) const;

  const WmmKinematics& kin_;
  ControllerParams p_;
  ForceCapability capability_;
  AdmittanceFilter admittance_;
  std::shared_ptr<TaskPolicy> policy_;
  ControlMode mode_ = ControlMode::Idle;
  StopReason latched_reason_ = StopReason::None;
  SaturationJudge saturation_;
  PayloadFilter payload_filter_;
  std::array<bool, kNumArmJoints> at_torque_limit_{};  // this tick's saturated joints (judgeSaturation)
  int latched_joint_ = -1;
  bool descent_done_ = false;
  double descent_payload_kg_ = 0.0;
  double last_payload_kg_ = 0.0;  // from the last valid wrench estimate [kg]
  bool need_seed_ = true;
  bool policy_started_ = false;
  bool stale_ = false;
  Eigen::Vector3d x_ref_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d r_ref_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d track_target_ = Eigen::Vector3d::Zero();
  double track_speed_ = 0.05;
  double policy_t_ = 0;
  Vector11d v_prev_ = Vector11d::Zero();
  double since_restart_s_ = 1e9;  // PolicyInput::since_restart_s
  int64_t last_tick_utime_ = 0;   // state clock of the previous tick's state (0: none yet) [us]
  Vector11d vmax_;
  WmmState ws_;
  ControllerOutput out_;
};

}  // namespace cocarry

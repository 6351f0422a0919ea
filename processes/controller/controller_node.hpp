#pragma once
// The controller process's bus side: turns messages into ControllerInput, the output into COMMAND,
// TASK_STATUS and FAULT. All control maths is in common/control.
#include <cocarry/controller_mode_t.hpp>
#include <cocarry/gmm_model_t.hpp>
#include <cocarry/goal_t.hpp>
#include <cocarry/robot_command_t.hpp>
#include <cocarry/robot_state_t.hpp>
#include <cocarry/task_status_t.hpp>
#include <cocarry/tpgmm_model_t.hpp>
#include <cocarry/wrench_estimate_t.hpp>
#include <memory>
#include <optional>

#include "cocarry/bus/health.hpp"
#include "cocarry/bus/inbox.hpp"
#include "cocarry/bus/node.hpp"
#include "cocarry/control/goal_tracker.hpp"
#include "cocarry/control/reproduction.hpp"
#include "cocarry/control/whole_body_controller.hpp"
#include "cocarry/learning/tpgmm.hpp"

namespace cocarry {

struct ControllerNodeOptions {
  int status_every = 20;             // publish TASK_STATUS every N states (50 Hz at 1 kHz)
  double stale_state_fault_s = 0.1;  // no state at all for this long -> fault (nothing to command)
  bool wait_for_models = false;      // reproduce mode: answer no state before the learned models are in
  // Answer state n only once the wrench estimate of state n-1 is in (or this wall time has passed): the observer's
  // lag then never depends on scheduling, so lockstep runs are deterministic and faster than real time without
  // spurious stale-wrench stops. 0 disables.
  // In lockstep nothing moves while we wait (sim time stands still), so the wait may be long; staleness of the
  // wrench is then judged in sim time only. With a real-time plant the wait is short and wall-clock age counts.
  double wrench_sync_timeout_s = 0.002;         // real-time plant [s]
  double lockstep_wrench_sync_timeout_s = 0.3;  // lockstep plant (below the plant's 0.5 s lockstep timeout) [s]
  // The wrench estimate is an input of the answer to a state, not an event of its own: it wakes the controller only
  // while a state waits for it; otherwise it is taken when the next state wakes the loop (one wake-up per tick, not
  // two). True: every estimate wakes it (as before session 16).
  bool wake_on_every_wrench = false;
  // Carrying to a goal seen at run time (docs/goals.md). With a TP carry model the carry heads for the tracked GOAL;
  // a lost (or refused) goal stops the carry, ramped over goal_hold_ramp_s, and holds.
  std::optional<learning::TpGmmModel>
      carry_tp;                   // initial TP carry model (frames: start, goal); TPGMM_MODEL replaces it
  GoalTrackerOptions goal;        // silence rules, re-targeting, reachability
  double goal_hold_ramp_s = 0.5;  // carry velocity ramped to rest over this on a lost goal [s]
  double payload_kg = 0.0;        // payload the reachability check assumes [kg]
  void validate() const;          // throws InputError naming the option
};

class ModelStore;  // learned models (reproduction), defined with the reproduction policy

/// The controller as a clocked state machine (bus::Node): states, wrench estimates, modes and models arrive through
/// its Inboxes; time only through onTime. Answers every state with one COMMAND (after the wrench-sync wait), raises
/// stale-state / stale-wrench / saturation faults, swaps models only to newer valid ones, and keeps a latched safe
/// stop until IDLE acknowledges it.
class ControllerNode final : public bus::Node {
 public:
  ControllerNode(bus::Bus& bus, bus::ProcessMonitor& monitor, const WmmKinematics& kin, const ControllerParams& p,
                 ControlMode initial, const ControllerNodeOptions& opt, const ReproductionParams& repro);
  ~ControllerNode() override;
  /// Fires the wrench-sync timeout and the stale-state check, and publishes health when due.
  void onTime(int64_t now_us) override;
  int64_t deadlineUs() const override;
  WholeBodyController& controller() { return controller_; }
  const WholeBodyController& controller() const { return controller_; }
  /// States held back for their wrench estimate, and how many of those waits timed out.
  int64_t wrenchSyncWaits() const { return wrench_sync_waits_; }
  int64_t wrenchSyncTimeouts() const { return wrench_sync_timeouts_; }
  /// TP carry model version in use (-1: none).
  int64_t tpModelVersion() const { return tp_version_; }
  /// The goal hold around the reproduction in use (nullptr before a complete model set).
  const GoalHoldPolicy* goalHold() const { return active_.held.get(); }

 private:
  void onState(const robot_state_t& m);
  void onWrench(const wrench_estimate_t& w);
  void answer(const robot_state_t& m, int64_t now_us);
  void wrenchWakes(bool on);  // whether WRENCH_ESTIMATE wakes the loop (ControllerNodeOptions::wake_on_every_wrench)
  void onMode(const controller_mode_t& m);
  void onModel(const gmm_model_t& m);
  void onGoal(const goal_t& m);
  void onTpModel(const tpgmm_model_t& m);
  /// Installs a complete model set: the reproduction, wrapped in the goal hold.
  void install(const StageModels& models);
  /// Goal freshness into the policy (goal, hold) and the TASK_STATUS goal fields.
  void applyGoal(int64_t now_us);
  int64_t goalClockUs() const;
  void reportReason(const ControllerOutput& out);
  void reportEvent(const ControllerOutput& out);
  /// A momentary torque saturation (ridden out, no stop): FAULT torque_peak while it lasts.
  void reportPeak(const ControllerOutput& out);

  bus::Bus& bus_;
  bus::ProcessMonitor& monitor_;
  const WmmKinematics& kin_;
  WholeBodyController controller_;
  ControllerNodeOptions opt_;
  bus::Inbox<wrench_estimate_t> wrench_;
  bus::Inbox<robot_state_t> state_;
  bus::Inbox<controller_mode_t> mode_;
  bus::Inbox<gmm_model_t> models_;
  bus::Inbox<goal_t> goals_;
  bus::Inbox<tpgmm_model_t> tp_models_;
  std::unique_ptr<ModelStore> store_;
  ReproductionParams repro_;
  struct Policy {
    std::shared_ptr<ReproductionPolicy> repro;
    std::shared_ptr<GoalHoldPolicy> held;  // what the controller runs
  };
  Policy active_, pending_policy_;
  GoalTracker tracker_;
  GoalFreshness freshness_ = GoalFreshness::kNone;
  GoalRefusalKind refusal_ = GoalRefusalKind::kNone;  // of the latest valid goal
  Eigen::Vector3d refused_goal_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d last_x_ = Eigen::Vector3d::Zero();  // flange position of the last state answered [m]
  bool have_x_ = false;
  Eigen::Vector3d task_start_x_ = Eigen::Vector3d::Zero();  // flange position before the reproduction's lift [m]
  Vector7d task_start_q_ = Vector7d::Zero();                // arm configuration then [rad]
  /// What the goal check knows of the load: the payload, and its hold torque from the task's start configuration.
  GoalLoad goalLoad() const;
  int64_t tp_version_ = -1;  // TP carry model version in use (-1: none, or the --carry-tp-model file's)
  int64_t cmd_seq_ = 0;
  int64_t states_seen_ = 0;
  int64_t last_state_seq_ = -1;
  int64_t last_utime_ = 0;  // plant clock of the last state answered
  bool have_last_utime_ = false;
  int64_t last_mode_seq_ = -1;
  StopReason last_reason_ = StopReason::None;
  bool peak_active_ = false;
  int partner_event_ = kEventNone;
  bool announced_wrench_wait_ = false;  // start-up wait for the observer printed (not a fault)
  bool announced_done_ = false;         // the reproduction's end printed (until a new one begins)
  bool announced_refusal_ = false;      // a mode refused under a latched safe stop printed
  bool goal_lockstep_ = false;          // the last state came from a lockstep plant (goal rules on its clock)
  bool nullspace_ = true;               // the null space as the mode asked (off while a task waits for its goal)
  bool pending_ = false;
  robot_state_t pending_state_{};
  int64_t pending_since_us_ = 0;
  double pending_timeout_s_ = 0;
  int64_t wrench_sync_waits_ = 0, wrench_sync_timeouts_ = 0;
  bool wrench_wakes_ = true;  // the subscription's wake setting (every subscription wakes from the start)
  bool wake_warned_ = false;
};

}  // namespace cocarry

#include "cocarry/processes/controller/controller_node.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "cocarry/bus/convert.hpp"
#include "cocarry/bus/gmm_convert.hpp"
#include "cocarry/bus/tpgmm_convert.hpp"
#include "cocarry/util/error.hpp"

namespace cocarry {

// Learned models per stage. A model replaces the one in use only if its version is newer; a model that fails
// validation (in the Inbox, in conversion, or in building the policy) is rejected and the old one kept.
class ModelStore {
 public:
  StageModels models;
  std::array<int64_t, 3> versions{{-1, -1, -1}};
  bool policy_dirty = false;
};

namespace {
int32_t faultCode(StopReason r) {
  switch (r) {
    case StopReason::StaleState:
      return fault_t::REASON_STALE_STATE;
    case StopReason::StaleWrench:
      return fault_t::REASON_STALE_WRENCH;
    case StopReason::TorqueSaturation:
      return fault_t::REASON_TORQUE_SATURATION;
    case StopReason::JointLimit:
      return fault_t::REASON_JOINT_LIMIT;
    case StopReason::NonFinite:
      return fault_t::REASON_NONFINITE;
    case StopReason::NoPolicy:
      return fault_t::REASON_MODEL_REJECTED;
    default:
      return 0;
  }
}
}  // namespace

void ControllerNodeOptions::validate() const {
  goal.validate();
  if (!(goal_hold_ramp_s > 0) || !std::isfinite(goal_hold_ramp_s))
    throw InputError("goal_hold_ramp_s must be positive");
  if (!(payload_kg >= 0) || !std::isfinite(payload_kg)) throw InputError("payload_kg must be >= 0");
}

ControllerNode::ControllerNode(bus::Bus& bus, bus::ProcessMonitor& monitor, const WmmKinematics& kin,
                               const ControllerParams& p, ControlMode initial, const ControllerNodeOptions& opt,
                               const ReproductionParams& repro)
    : bus_(bus),
      monitor_(monitor),
      kin_(kin),
      controller_(kin, p),
      opt_(opt),
      // Increasing state_seq: a replayed (old) estimate must not replace the current one (it would stop the
      // admittance controller as if the observer were stale).
      // onWrench answers a state held back for its wrench estimate as soon as the estimate is in: a state never
      // waits out the whole sync timeout, so the loop runs at the observer's pace, not the timeout's.
      wrench_(bus, monitor, bus.channels().wrench_estimate, bus::InboxOptions{1, true},
              [this](const wrench_estimate_t& w) { onWrench(w); }),
      state_(bus, monitor, bus.channels().state, bus::InboxOptions{1, true},
             [this](const robot_state_t& m) { onState(m); }),
      mode_(bus, monitor, bus.channels().controller_mode, bus::InboxOptions{8, true},
            [this](const controller_mode_t& m) { onMode(m); }),
      // Bulk channel: a deep queue, so a burst of models is taken in full (LCM drops the newest arrivals, silently,
      // while a subscription's queue is full, and the newest model is the one that counts).
      models_(bus, monitor, bus.channels().gmm_model, bus::InboxOptions{4096, false},
              [this](const gmm_model_t& m) { onModel(m); }),
      // Perception publishes every frame with seq + 1 (valid or not): a replayed observation must not refresh it.
      goals_(bus, monitor, bus.channels().goal, bus::InboxOptions{8, true}, [this](const goal_t& m) { onGoal(m); }),
      tp_models_(bus, monitor, bus.channels().tpgmm_model, bus::InboxOptions{16, false},
                 [this](const tpgmm_model_t& m) { onTpModel(m); }),
      store_(std::make_unique<ModelStore>()),
      repro_(repro),
      tracker_((opt.validate(), opt.goal)) {
  store_->models.carry_tp = opt_.carry_tp;
  if (opt_.carry_tp) tp_version_ = opt_.carry_tp->version;
  nullspace_ = controller_.params().nullspace;
  controller_.setMode(initial);
  wrenchWakes(opt_.wake_on_every_wrench);
}

void ControllerNode::wrenchWakes(bool on) {
  if (on == wrench_wakes_) return;
  try {
    wrench_.setWake(on);
    wrench_wakes_ = on;
  } catch (const std::exception& e) {  // (epoll refused: the estimates keep waking the loop, nothing is lost)
    if (!wake_warned_) std::cerr << "cocarry-controller: WRENCH_ESTIMATE wake-up unchanged: " << e.what() << std::endl;
    wake_warned_ = true;
  }
}

ControllerNode::~ControllerNode() = default;

void ControllerNode::onMode(const controller_mode_t& m) {
  const auto mode = static_cast<ControlMode>(m.mode);
  nullspace_ = m.nullspace;
  controller_.setNullspace(m.nullspace);
  if (mode == ControlMode::Track)
    controller_.setTrackTarget(Eigen::Vector3d(m.x_target[0], m.x_target[1], m.x_target[2]), m.max_speed);
  // A latched safe stop (torque saturation, joint limit) is acknowledged by IDLE only: a tool that keeps sending its
  // mode (as an experiment runner does) must not re-arm the robot by itself. Printed once per latched stop.
  const bool was_stopped = controller_.mode() == ControlMode::SafeStop;
  if (!controller_.requestMode(mode)) {
    if (!announced_refusal_)
      std::cerr << "cocarry-controller: mode " << toString(mode)
                << " refused: safe stop latched; send IDLE to acknowledge it, then the mode" << std::endl;
    announced_refusal_ = true;
    return;
  }
  announced_refusal_ = false;
  if (was_stopped) std::cerr << "cocarry-controller: safe stop acknowledged (IDLE)" << std::endl;
  std::cerr << "cocarry-controller: mode " << toString(mode) << (m.nullspace ? " (null space on)" : "") << std::endl;
}

void ControllerNode::onModel(const gmm_model_t& msg) {
  const int idx = msg.stage - 1;
  if (msg.version <= store_->versions[idx]) return;  // re-publication of what we have, or an older model
  try {
    learning::GmmModel m = bus::fromMessage(msg);
    StageModels candidate = store_->models;
    (idx == 0 ? candidate.lift : idx == 1 ? candidate.carry : candidate.lower) = m;
    if (candidate.complete()) install(candidate);
    store_->models = candidate;
    store_->versions[idx] = msg.version;
    monitor_.clear(fault_t::REASON_MODEL_REJECTED);
    std::cerr << "cocarry-controller: accepted " << stageName(msg.stage) << " model v" << msg.version << " (K "
              << msg.num_components << ")" << std::endl;
  } catch (const std::exception& e) {
    auto& st = monitor_.channel(bus_.channels().gmm_model);
    st.rejected_invalid++;
    st.last_reject_reason = e.what();
    monitor_.raise(fault_t::REASON_MODEL_REJECTED, "model_rejected",
                   std::string(stageName(msg.stage)) + " model v" + std::to_string(msg.version) + ": " + e.what());
  }
}

void ControllerNode::onTpModel(const tpgmm_model_t& msg) {
  if (msg.version <= tp_version_) return;  // re-publication of what we have, or an older model
  try {
    StageModels candidate = store_->models;
    candidate.carry_tp = bus::fromMessage(msg);
    if (candidate.complete()) install(candidate);
    store_->models = candidate;
    tp_version_ = msg.version;
    monitor_.clear(fault_t::REASON_MODEL_REJECTED);
    std::cerr << "cocarry-controller: accepted TP carry model v" << msg.version << " (K " << msg.num_components << ")"
              << std::endl;
  } catch (const std::exception& e) {
    auto& st = monitor_.channel(bus_.channels().tpgmm_model);
    st.rejected_invalid++;
    st.last_reject_reason = e.what();
    monitor_.raise(fault_t::REASON_MODEL_REJECTED, "model_rejected",
                   "TP carry model v" + std::to_string(msg.version) + ": " + e.what());
  }
}

void ControllerNode::install(const StageModels& models) {
  Policy p;
  p.repro = std::make_shared<ReproductionPolicy>(models, repro_);  // validates what the stages need
  p.held = std::make_shared<GoalHoldPolicy>(p.repro, kStageCarry, opt_.goal_hold_ramp_s);
  if (controller_.mode() != ControlMode::Reproduce || !controller_.hasPolicy()) {
    active_ = p;
    controller_.setPolicy(p.held);
  } else {
    pending_policy_ = p;  // never swap models under a running reproduction
  }
}

void ControllerNode::onGoal(const goal_t& m) {
  if (!m.valid) return;  // out of view: silence, not a goal (the silence rules take it from here)
  GoalObservation g;
  g.utime = m.utime;
  g.position = Eigen::Vector3d(m.position[0], m.position[1], m.position[2]);
  g.heading = m.heading;
  g.heading_known = m.heading_known;
  g.valid = true;
  // Reachability from where the task starts: before any state it cannot be judged, so the goal is not taken (the
  // detector publishes again at its frame rate).
  if (!have_x_) return;
  // Refused when the observation and the filtered goal (the observation itself for the first) are both beyond a
  // limit, for the observation's reason: judged on each observation alone, a goal 8 cm above the start height was
  // refused mid-carry whenever the 1 cm detector noise reached 2 sigma (measured); the filter passes about 1/6 of it.
  // A reachable observation clears a refusal at once and restarts the filter there (the refused goal's trace is
  // not carried towards).
  GoalRefusalKind kind = GoalRefusalKind::kNone;
  const GoalLoad load = goalLoad();
  const std::string why = goalRefusal(task_start_x_, g.position, load, opt_.goal, &kind);
  if (kind == GoalRefusalKind::kNone) {
    if (refusal_ != GoalRefusalKind::kNone) {
      monitor_.clear(fault_t::REASON_UNREACHABLE);
      tracker_.reset();
    }
    refusal_ = GoalRefusalKind::kNone;
    tracker_.observe(g, goalClockUs());
    return;
  }
  tracker_.observe(g, goalClockUs());
  GoalRefusalKind filtered = GoalRefusalKind::kNone;
  goalRefusal(task_start_x_, tracker_.goal(), load, opt_.goal, &filtered);
  if (filtered == GoalRefusalKind::kNone) return;  // a noise excursion: the filtered goal is reachable
  if (refusal_ == GoalRefusalKind::kNone) std::cerr << "cocarry-controller: goal refused: " << why << std::endl;
  refusal_ = kind;
  refused_goal_ = g.position;
  monitor_.raise(fault_t::REASON_UNREACHABLE, "unreachable", "goal refused: " + why);
}

GoalLoad ControllerNode::goalLoad() const {
  GoalLoad load;
  load.payload_kg = opt_.payload_kg;
  if (opt_.payload_kg > 0)
    load.hold = [this](double dz) {
      return holdTorqueAtHeight(kin_.arm(), task_start_q_, opt_.goal.payload_share * opt_.payload_kg, dz);
    };
  return load;
}

int64_t ControllerNode::goalClockUs() const {
  // The goal's silence rules run on the plant's clock in lockstep (the last state's utime: the goal's 1 s and 5 s
  // are the task's seconds; on the receipt clock a loaded machine's lockstep, at 0.5x real time, went stale after
  // 0.56 s of plant time, measured) and on the receipt clock in real time (what the controller has now).
  return goal_lockstep_ ? last_utime_ : goals_.receiptUs();
}

void ControllerNode::applyGoal(int64_t now_us) {
  freshness_ = tracker_.update(now_us);
  if (!active_.held) return;
  const bool usable = tracker_.hasGoal() && refusal_ == GoalRefusalKind::kNone &&
                      (freshness_ == GoalFreshness::kFresh || freshness_ == GoalFreshness::kStale);
  if (store_->models.carry_tp) {
    if (usable) active_.repro->setGoal(tracker_.goal(), tracker_.heading(), tracker_.headingKnown());
    // Lost or refused: hold (a TP carry has no goal to head for). Before a reachable goal the task does not begin
    // (the start gate): a refused goal moves nothing.
    active_.held->setHold(!usable);
    active_.held->setStartGate(usable);
  } else {
    active_.held->setHold(false);  // the single-frame carry does not depend on the goal
    active_.held->setStartGate(true);
  }
}

void ControllerNode::onState(const robot_state_t& m) {
  if (opt_.wait_for_models && controller_.mode() == ControlMode::Reproduce && !controller_.hasPolicy() &&
      !pending_policy_.held)
    return;  // a lockstep plant waits, without moving, until the models are in
  const double timeout =
      m.plant_mode == robot_state_t::PLANT_LOCKSTEP ? opt_.lockstep_wrench_sync_timeout_s : opt_.wrench_sync_timeout_s;
  const int64_t now = state_.receiptUs();  // this state's receipt: the time of this event
  const bool observer_alive =
      wrench_.has() && now - wrench_.receiptUs() < static_cast<int64_t>(std::max(timeout, 0.1) * 1e6);
  if (timeout > 0 && observer_alive && wrench_.latest().state_seq < m.seq - 1) {
    // A newer state replaces the one waiting, but not the time the wait began: restarted on every state (1 kHz), the
    // wait would answer nothing while the observer is stalled until it counted as dead, and the plant's watchdog
    // would fire before the controller's own stale_wrench stop.
    if (!pending_) pending_since_us_ = now;
    pending_ = true;
    wrenchWakes(true);  // the estimate it waits for ends the wait as soon as it is in
    pending_state_ = m;
    pending_timeout_s_ = timeout;
    ++wrench_sync_waits_;
    return;
  }
  answer(m, now);
}

void ControllerNode::onWrench(const wrench_estimate_t& w) {
  if (pending_ && w.state_seq >= pending_state_.seq - 1) {
    pending_ = false;
    answer(pending_state_, wrench_.receiptUs());
  }
}

void ControllerNode::answer(const robot_state_t& m, int64_t now_us) {
  pending_ = false;
  wrenchWakes(opt_.wake_on_every_wrench);
  ControllerInput in;
  in.state = bus::fromMessage(m);
  in.state_age_s = 0.0;  // handled on receipt
  // Resume from rest, never with a step, when the plant is not doing what our last command asked: while a state says
  // the plant is holding (its watchdog fired: we stalled, or it stalled, or it has just started) the controller answers
  // from rest (WholeBodyController: zero, rate limiter at zero, references re-seeded). A restarted plant (its clock
  // went back: a new plant starts again at utime 0, at rest) is answered the same way. (A plant that merely answered
  // late is still executing our last command: continuing from it is right, so a gap alone does not count.) Otherwise
  // a controller resuming after a stall would step from zero to its old velocity, a restarted plant would be driven
  // from the old plant's references, and a backlog of holding states would wind the command up.
  const bool restarted = have_last_utime_ && m.utime < last_utime_;
  if (restarted) in.state.holding = true;
  last_utime_ = m.utime;
  have_last_utime_ = true;
  if (wrench_.has()) {
    const wrench_estimate_t& w = wrench_.latest();
    in.wrench = bus::wrenchFromMessage(w);
    in.wrench_valid = w.valid;
    in.wrench_utime = w.utime;
    // Lockstep: sim time stands still while processes wait, so wall-clock age says nothing; the controller's
    // sim-time lag check (state utime - wrench utime) applies. Real time: age since receipt.
    in.wrench_age_s = m.plant_mode == robot_state_t::PLANT_LOCKSTEP ? 0.0 : (now_us - wrench_.receiptUs()) * 1e-6;
  }
  if (pending_policy_.held && controller_.mode() != ControlMode::Reproduce) {
    active_ = pending_policy_;
    controller_.setPolicy(active_.held);
    pending_policy_ = Policy{};
  }
  goal_lockstep_ = m.plant_mode == robot_state_t::PLANT_LOCKSTEP;
  applyGoal(goal_lockstep_ ? m.utime : now_us);
  // Before the task began (a TP carry waiting for a reachable goal) nothing moves: the null space's reconfiguration
  // is off too (with it on, the arm reconfigured under a held flange and the base rolled 0.23 m in 3 s, measured).
  const bool waiting = controller_.mode() == ControlMode::Reproduce && active_.held && !active_.held->begun() &&
                       store_->models.carry_tp.has_value();
  if (controller_.params().nullspace != (nullspace_ && !waiting)) controller_.setNullspace(nullspace_ && !waiting);
  const ControllerOutput& out = controller_.tick(in);
  last_x_ = out.x;
  have_x_ = out.x.allFinite();
  // Reachability is judged from where the task started (the placing height is about the start height, not about
  // the lifted flange): the flange while no reproduction stage has begun.
  if (out.mode != ControlMode::Reproduce || out.policy.stage <= kStageIdle) {
    task_start_x_ = out.x;
    task_start_q_ = in.state.qArm();
  }
  robot_command_t cmd{};
  cmd.utime = m.utime;
  cmd.seq = ++cmd_seq_;
  cmd.state_seq = m.seq;
  bus::copyTo(cmd.v_ref, out.v);
  cmd.mode = static_cast<int8_t>(out.mode);
  bus_.publish(bus_.channels().command, cmd);
  reportReason(out);
  reportEvent(out);
  reportPeak(out);
  // The reproduction's end, once (a script or test can stop the run there instead of waiting out a fixed time).
  const bool done = out.mode == ControlMode::Reproduce && out.policy.stage == kReproDone;
  if (done && !announced_done_)
    std::cerr << "cocarry-controller: reproduction done at state " << m.seq << " (t " << m.utime * 1e-6 << " s)"
              << std::endl;
  announced_done_ = done;

  if (++states_seen_ % opt_.status_every == 0) {
    task_status_t st{};
    st.utime = m.utime;
    st.mode = static_cast<int8_t>(out.mode);
    st.stage = static_cast<int8_t>(out.mode == ControlMode::Reproduce ? out.policy.stage : kStageIdle);
    st.stage_time_s = out.policy.stage_time;
    st.stage_max_s = out.policy.stage_max;
    bus::copyTo(st.ee_position, out.x);
    bus::copyTo(st.ee_velocity, out.xdot);
    bus::copyTo(st.stage_target, out.x_ref);
    st.sigma = out.capability.sigma;
    st.sigma1 = out.capability.sigma1;
    st.sigma2 = out.capability.sigma2;
    st.support_force = out.policy.force_offset.z();
    for (int i = 0; i < 3; ++i) st.model_versions[i] = store_->versions[i];
    st.faulted = out.mode == ControlMode::SafeStop;
    st.anomaly_score = out.policy.anomaly_score;
    st.anomaly_threshold = out.policy.anomaly_threshold;
    st.anomaly_nll = out.policy.anomaly_nll;
    st.anomaly_nll_threshold = out.policy.anomaly_nll_threshold;
    st.phase = out.policy.phase;
    st.phase_rate = out.policy.phase_rate;
    st.event = static_cast<int8_t>(partner_event_);
    st.goal_reason = static_cast<int8_t>(refusal_);
    if (refusal_ != GoalRefusalKind::kNone) {
      st.goal_state = task_status_t::GOAL_REFUSED;
      bus::copyTo(st.goal_position, refused_goal_);
    } else {
      st.goal_state = freshness_ == GoalFreshness::kFresh   ? task_status_t::GOAL_FRESH
                      : freshness_ == GoalFreshness::kStale ? task_status_t::GOAL_STALE
                      : freshness_ == GoalFreshness::kLost  ? task_status_t::GOAL_LOST
                                                            : task_status_t::GOAL_NONE;
      if (tracker_.hasGoal()) bus::copyTo(st.goal_position, tracker_.goal());
    }
    bus_.publish(bus_.channels().task_status, st);
  }
}

void ControllerNode::reportEvent(const ControllerOutput& out) {
  // Every partner event is a FAULT while it lasts (raised at its start, cleared at its end), with its own reason.
  const int ev = out.mode == ControlMode::Reproduce ? out.policy.event : kEventNone;
  if (ev == partner_event_) return;
  if (partner_event_ != kEventNone) monitor_.clear(fault_t::REASON_PARTNER_STOPPED + partner_event_ - 1);
  if (ev != kEventNone)
    monitor_.raise(fault_t::REASON_PARTNER_STOPPED + ev - 1, partnerEventName(ev),
                   std::string(partnerEventName(ev)) + " in " + stageName(out.policy.stage) + ": score " +
                       std::to_string(out.policy.anomaly_score) + " sigma (threshold " +
                       std::to_string(out.policy.anomaly_threshold) + ")");
  partner_event_ = ev;
}

void ControllerNode::reportPeak(const ControllerOutput& out) {
  // Not latching: raised when a momentary saturation begins, cleared when it ends or becomes sustained (then the
  // safe stop's torque_saturation reports it).
  const bool peak = out.saturation.kind == SaturationKind::Momentary;
  if (peak == peak_active_) return;
  peak_active_ = peak;
  if (!peak) {
    monitor_.clear(fault_t::REASON_TORQUE_PEAK);
    return;
  }
  char detail[160];
  std::snprintf(detail, sizeof detail,
                "momentary torque saturation at joint %d (static load %.2f of the limit): ridden out, no stop",
                out.saturation.joint + 1, out.saturation.static_ratio);
  monitor_.raise(fault_t::REASON_TORQUE_PEAK, "torque_peak", detail);
}

void ControllerNode::reportReason(const ControllerOutput& out) {
  // Answering a holding plant from rest is normal operation (start-up, the end of a watchdog hold), not a fault: the
  // plant reports its own hold (command_timeout).
  const StopReason reason = out.reason == StopReason::PlantHolding ? StopReason::None : out.reason;
  if (reason == last_reason_) return;
  if (last_reason_ != StopReason::None && last_reason_ != StopReason::TorqueSaturation &&
      last_reason_ != StopReason::JointLimit)
    monitor_.clear(faultCode(last_reason_));
  if (reason == StopReason::StaleWrench && !wrench_.has()) {
    // Start-up: the observer has not answered the first states yet. The output is zero, as for a stale estimate,
    // but nothing has failed, so no FAULT (it would be a false alarm at the start of every run). An estimate that
    // was fresh and then went stale is a fault.
    if (!announced_wrench_wait_) std::cerr << "cocarry-controller: waiting for the first WRENCH_ESTIMATE" << std::endl;
    announced_wrench_wait_ = true;
  } else if (reason != StopReason::None) {
    std::string detail = std::string("controller output zero: ") + toString(reason);
    if (out.reason_joint >= 0) detail += " at joint " + std::to_string(out.reason_joint + 1);
    if (reason == StopReason::TorqueSaturation && out.saturation.kind == SaturationKind::Sustained) {
      // Why it is sustained: the static load (>= the static ratio) or the time it yielded (>= the sustain time).
      char why[128];
      std::snprintf(why, sizeof why, " (sustained: static load %.2f of the limit, saturated %.3f s, yielding %.3f s)",
                    out.saturation.static_ratio, out.saturation.saturated_s, out.saturation.yielding_s);
      detail += why;
    }
    monitor_.raise(faultCode(reason), toString(reason), detail);
  }
  if (last_reason_ == StopReason::TorqueSaturation || last_reason_ == StopReason::JointLimit)
    monitor_.clear(faultCode(last_reason_));
  last_reason_ = reason;
}

void ControllerNode::onTime(int64_t now_us) {
  if (pending_ && now_us - pending_since_us_ > static_cast<int64_t>(pending_timeout_s_ * 1e6)) {
    ++wrench_sync_timeouts_;
    answer(pending_state_, now_us);  // the observer is late or gone: the staleness checks take it from here
  }
  const bool stale = state_.has() && now_us - state_.receiptUs() > opt_.stale_state_fault_s * 1e6;
  if (stale)
    monitor_.raise(fault_t::REASON_STALE_STATE, "stale_state",
                   "no valid STATE for " + std::to_string(opt_.stale_state_fault_s) + " s (plant lost?)");
  else if (state_.has() && monitor_.active(fault_t::REASON_STALE_STATE) && last_reason_ != StopReason::StaleState)
    monitor_.clear(fault_t::REASON_STALE_STATE);
  monitor_.tick();
}

int64_t ControllerNode::deadlineUs() const {
  int64_t due = monitor_.nextHealthUs();
  if (pending_) due = std::min(due, pending_since_us_ + static_cast<int64_t>(pending_timeout_s_ * 1e6) + 1);
  if (state_.has() && !monitor_.active(fault_t::REASON_STALE_STATE))
    due = std::min(due, state_.receiptUs() + static_cast<int64_t>(opt_.stale_state_fault_s * 1e6) + 1);
  return due;
}

}  // namespace cocarry

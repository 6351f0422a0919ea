#include "cocarry/control/reproduction.hpp"

#include <algorithm>
#include "cocarry/control/goal_tracker.hpp"
#include "cocarry/util/minimum_jerk.hpp"

#include <cmath>

namespace cocarry {

const char* partnerEventName(int event) {
  switch (event) {
    case kEventNone:
      return "none";
    case kEventStopped:
      return "partner_stopped";
    case kEventReleased:
      return "partner_released";
    case kEventImpulse:
      return "partner_impulse";
    case kEventPushing:
      return "partner_pushing";
    case kEventCapacity:
      return "capacity_exceeded";
    default:
      return "?";
  }
}

PhaseEstimator::PhaseEstimator(double force_ref, double rate_max, double tau, double dt, double ti)
    : force_ref_(force_ref), rate_max_(rate_max), alpha_(1.0 - std::exp(-dt / tau)), dt_(dt), ti_(ti) {
  if (!(force_ref > 0) || !(rate_max >= 1) || !(tau > 0) || !(dt > 0) || !(ti >= 0) ||
      !std::isfinite(force_ref + rate_max + tau + ti))
    throw InputError("phase estimator: force_ref > 0, rate_max >= 1, tau > 0, dt > 0 and ti >= 0 required");
}

double PhaseEstimator::update(double f_along) {
  if (!std::isfinite(f_along)) f_along = 0;
  if (ti_ > 0) base_ = std::clamp(base_ + dt_ * f_along / (force_ref_ * ti_), 0.0, rate_max_);
  const double target = std::clamp(base_ + f_along / force_ref_, 0.0, rate_max_);
  rate_ += alpha_ * (target - rate_);
  return rate_;
}

PartnerMonitor::PartnerMonitor(const ReproductionParams& p, double dt)
    : p_(p),
      dt_(dt),
      score_(p.hysteresis),
      capacity_([&] {
        learning::HysteresisParams h = p.hysteresis;
        h.clear_ratio = p.capacity_clear_ratio / p.capacity_ratio;
        return h;
      }()),
      falling_(p.hysteresis),
      swinging_(p.hysteresis),
      f_window_(std::clamp<size_t>(static_cast<size_t>(std::lround(p.impulse_rise_window_s / dt)), 1, 256)) {}

int PartnerMonitor::update(const MonitorInput& in) {
  const bool cap = capacity_.update(in.torque_ratio / p_.capacity_ratio);
  const bool anomalous = score_.update(in.ratio);
  // The encoder's rules, through the same hysteresis as the score (raised after on_ticks, cleared after off_ticks).
  const bool falling = falling_.update(in.far_end_falling ? 1.0 : 0.0);
  const bool swinging = swinging_.update(in.far_end_swinging ? 1.0 : 0.0);
  // A swing or raised score that began or went on while the partner led is the lead's until both are quiet.
  lead_ = in.partner_leading || (lead_ && (swinging || anomalous));
  // ... and a swing back to where the last one began stays that disturbance's end while the swing is raised.
  returning_ = in.swing_returning || (returning_ && swinging);
  // The horizontal force's rise while the score went over, from its smallest value in the rise window before it did
  // (ReproductionParams::impulse_rise_window_s): how sudden it was.
  if (in.ratio >= 1.0) {
    if (over_ticks_ == 0) {
      rise_from_f_ = f_count_ > 0 ? f_ring_[(f_head_ + f_ring_.size() - 1) % f_ring_.size()] : 0.0;
      rise_ticks0_ = 1;
      for (size_t k = 1; k <= f_count_; ++k) {
        const double f = f_ring_[(f_head_ + f_ring_.size() - k) % f_ring_.size()];
        if (f < rise_from_f_) {
          rise_from_f_ = f;
          rise_ticks0_ = static_cast<int>(k);
        }
      }
    }
    ++over_ticks_;
  } else {
    over_ticks_ = 0;
  }
  f_ring_[f_head_] = in.horizontal_force;
  f_head_ = (f_head_ + 1) % f_ring_.size();
  f_count_ = std::min(f_count_ + 1, f_window_);
  const double rise_rate =
      over_ticks_ > 0 ? (in.horizontal_force - rise_from_f_) / ((rise_ticks0_ + over_ticks_ - 1) * dt_) : 0.0;
  // The encoder's witness of a stumble: the swing accelerates as only a force step at the far end makes it.
  const bool stumble = in.swing_accel >= p_.impulse_swing_accel;
  stop_t_ = in.stopped ? stop_t_ + dt_ : 0.0;
  stop_clear_ = in.stopped ? 0 : stop_clear_ + 1;  // ticks since the stop rule last held
  const int before = event_;
  if (cap) {
    event_ = kEventCapacity;
  } else if (event_ == kEventCapacity) {
    // A release the capacity rule preempted (the swing's peaks) goes on while the object hangs (encoder) or the
    // score is raised: a lift's stage had ended in the one tick between them (5 kg).
    event_ = release_latched_ && (anomalous || !in.far_end_level) ? kEventReleased : kEventNone;
  }
  if (event_ != kEventCapacity) {
    if (falling) {
      event_ = kEventReleased;  // the far end falls: let go, whatever the force says (it depends on the payload)
      by_encoder_ = false;
    } else if (event_ == kEventReleased && (anomalous || !in.far_end_level)) {
      // Released until the partner has the far end back up and the score has cleared.
    } else if (anomalous) {
      if (event_ == kEventNone && lead_ && !stumble && in.horizontal_force < p_.impulse_force_n) {
        // The partner leading (one classification per disturbance: the rise-rate rule below named the robot's own
        // response to the lead an impulse, and its lasting force a push).
      } else if (event_ == kEventNone || event_ == kEventStopped || (event_ == kEventPushing && by_encoder_)) {
        // Classified when raised: the part of the residual that dominates says what the partner did. A release
        // moves the vertical load either way at first: with a pivot grasp the box swings down and unloads the
        // grasp before it loads it, so the support residual's size, not its sign, marks it.
        const bool swung = event_ == kEventPushing && by_encoder_;
        by_encoder_ = false;
        push_swung_ = swung;
        if (std::abs(in.support_residual) >= in.horizontal_residual) {
          // With the encoder a release is seen where it happens, at the far end: while the partner's end stays at
          // its level the support residual is the robot's own height or pace against the learned lift (after a
          // re-grasp of a 5 kg box the robot was 5 cm low and the score re-raised partner_released every 0.5 s
          // for 3 s, once as the carry began, whose level it spoilt: the task stalled). Then no event.
          if (!(in.far_end_level_known && in.far_end_level)) event_ = kEventReleased;
        } else if (event_ == kEventStopped)
          event_ = kEventStopped;  // holding back against a stopped robot: still the stop
        else if (in.horizontal_force >= p_.impulse_force_n || stumble)
          event_ = kEventImpulse;
        else if (!swung && rise_rate >= p_.impulse_rate_n_s)
          event_ = kEventImpulse;  // sudden at the flange, the object not swinging (along it, or no encoder)
        else if (!swung && in.force_along_carry >= p_.push_lead_cos)
          lead_ = true;  // pulled on along the carry: the partner leads (no event)
        else
          event_ = kEventPushing;
      } else if (event_ == kEventImpulse && event_t_ + dt_ > p_.impulse_max_s) {
        // An impulse that lasts is a push, or the partner leading on along the carry.
        event_ = in.force_along_carry >= p_.push_lead_cos ? kEventNone : kEventPushing;
        if (event_ == kEventNone) lead_ = true;
      } else if (event_ == kEventPushing && stumble) {
        event_ = kEventImpulse;
      } else if (event_ == kEventPushing && !by_encoder_ && !push_swung_ && in.force_along_carry >= p_.push_lead_cos) {
        // The push has turned along the carry: the partner leads on. Not a push the encoder saw swing the object:
        // the robot's own reaction (it stops) turns the flange force along the carry as the partner walks on (a
        // 30 N push across the box was cleared 20 ms after it was named, and the robot carried on through it);
        // with the encoder the lead is the swing's rule (MonitorInput::partner_leading).
        event_ = kEventNone;
        lead_ = true;
      }
    } else if (swinging) {
      // A stop stays a stop while the object swings (it turns about the standing partner's hand as the robot
      // decelerates: at 1 kg that swing had renamed the stop a push in some runs, whose reaction cleared and let the
      // robot walk 11.5 cm on while the partner stood), unless the swing is a stumble's.
      if (event_ == kEventNone && (lead_ || returning_) && !stumble) {
        // The partner leading: their end swings ahead (or back as they stop leading); or the far end swinging back
        // to where the last disturbance turned it from (a push's end: named a second push before session 20).
      } else if (event_ == kEventNone || (event_ == kEventStopped && stumble)) {
        // The object turns fast about the grasp: the far end is pushed (or pulled) aside, suddenly (a stumble) or
        // not (a push, until its swing accelerates at impulse_swing_accel).
        event_ = stumble ? kEventImpulse : kEventPushing;
        by_encoder_ = push_swung_ = event_ == kEventPushing;
      } else if (event_ == kEventPushing && by_encoder_ && stumble) {
        event_ = kEventImpulse;
        by_encoder_ = false;
      }
    } else if (event_ == kEventStopped) {
      // The stop ends when the partner walks on: the stop rule has failed for the clearing time (and the score,
      // raised by the partner holding back, has cleared).
      if (stop_clear_ >= p_.hysteresis.off_ticks) event_ = kEventNone;
    } else if (event_ != kEventNone) {
      event_ = kEventNone;
    }
    if (event_ == kEventNone && stop_t_ >= p_.stop_detect_s) {
      event_ = kEventStopped;
      stop_clear_ = 0;
    }
  }
  if (event_ == kEventReleased) release_latched_ = true;
  if (event_ != kEventReleased && event_ != kEventCapacity) release_latched_ = false;
  if (event_ != before && !(before == kEventImpulse && event_ == kEventPushing))
    event_t_ = 0;
  else
    event_t_ += dt_;
  return event_;
}

void ReproductionParams::validate() const {
  if (!(tolerance_z > 0) || !(tolerance_xy > 0)) throw InputError("reproduction tolerances must be positive");
  if (!(settle_speed >= 0) || !std::isfinite(settle_speed))
    throw InputError("reproduction settle_speed must be >= 0 [m/s]");
  if (!(impulse_rise_window_s > 0 && impulse_rise_window_s <= 0.25))
    throw InputError("reproduction impulse_rise_window_s must be in (0, 0.25] [s]");
  if (!(outside_horizontal_margin >= 0) || !std::isfinite(outside_horizontal_margin))
    throw InputError("reproduction outside_horizontal_margin must be >= 0 (0: off) [-]");
  if (!(timeout_factor > 0) || !std::isfinite(timeout_factor))
    throw InputError("reproduction timeout_factor must be positive");
  if (!(carry_input_noise >= 0) || !std::isfinite(carry_input_noise))
    throw InputError("reproduction carry_input_noise must be >= 0 [m]");
  const auto pos = [](double v, const char* what) {
    if (!(v > 0) || !std::isfinite(v)) throw InputError(std::string("reproduction ") + what + " must be positive");
  };
  pos(follow_force_ref, "follow_force_ref");
  if (!(follow_lag_ref >= 0) || !std::isfinite(follow_lag_ref))
    throw InputError("reproduction follow_lag_ref must be >= 0 [m]");
  if (!(follow_lag_td >= 0) || !std::isfinite(follow_lag_td))
    throw InputError("reproduction follow_lag_td must be >= 0 [s]");
  if (!(follow_lag_rate_window_s >= kControlDt && follow_lag_rate_window_s <= 0.25))
    throw InputError("reproduction follow_lag_rate_window_s must be in [0.001, 0.25] [s]");
  pos(follow_tau, "follow_tau");
  if (!(follow_ti >= 0) || !std::isfinite(follow_ti)) throw InputError("reproduction follow_ti must be >= 0 [s]");
  if (!(follow_rate_max >= 1) || !std::isfinite(follow_rate_max))
    throw InputError("reproduction follow_rate_max must be >= 1");
  pos(stop_rate, "stop_rate");
  pos(stop_detect_s, "stop_detect_s");
  pos(stop_speed, "stop_speed");
  pos(stop_force_n, "stop_force_n");
  pos(impulse_force_n, "impulse_force_n");
  pos(impulse_max_s, "impulse_max_s");
  pos(impulse_rate_n_s, "impulse_rate_n_s");
  if (!(push_lead_cos >= -1.0) || !std::isfinite(push_lead_cos))
    throw InputError("reproduction push_lead_cos must be a number >= -1 (above 1: off)");
  pos(impulse_swing_accel, "impulse_swing_accel");
  pos(capacity_ratio, "capacity_ratio");
  pos(capacity_clear_ratio, "capacity_clear_ratio");
  if (capacity_clear_ratio >= capacity_ratio)
    throw InputError("reproduction capacity_clear_ratio must be below capacity_ratio");
  pos(hold_stiffness, "hold_stiffness");
  if (!(stop_drop_ratio > 0 && stop_drop_ratio <= 1))
    throw InputError("reproduction: stop_drop_ratio in (0, 1] required");
  if (!(hold_damping >= 0) || !std::isfinite(hold_damping))
    throw InputError("reproduction: hold_damping >= 0 required");
  if (!(support_damping >= 0) || !std::isfinite(support_damping))
    throw InputError("reproduction support_damping must be >= 0 [N s/m]");
  pos(return_stiffness, "return_stiffness");
  pos(force_bound, "force_bound");
  pos(descent_speed, "descent_speed");
  pos(resume_s, "resume_s");
  if (!(restart_settle_s >= 0) || !std::isfinite(restart_settle_s))
    throw InputError("reproduction restart_settle_s must be >= 0 [s]");
  pos(stop_ramp_s, "stop_ramp_s");
  if (!(safe_height >= 0) || !std::isfinite(safe_height)) throw InputError("reproduction safe_height must be >= 0");
  if (!(object_length >= 0) || !std::isfinite(object_length))
    throw InputError("reproduction object_length must be >= 0 [m] (0: no pivot encoder rules)");
  pos(encoder_tau, "encoder_tau");
  pos(encoder_window_s, "encoder_window_s");
  if (!(stop_far_ratio > 0 && stop_far_ratio < 1)) throw InputError("reproduction stop_far_ratio must be in (0, 1)");
  pos(stop_expect_speed, "stop_expect_speed");
  pos(stop_slow_window_s, "stop_slow_window_s");
  pos(stop_slow_travel_m, "stop_slow_travel_m");
  pos(stop_slow_expect_speed, "stop_slow_expect_speed");
  pos(stop_walk_on_m, "stop_walk_on_m");
  pos(stop_walk_on_s, "stop_walk_on_s");
  if (!(lower_lead_m >= 0) || !std::isfinite(lower_lead_m))
    throw InputError("reproduction lower_lead_m must be >= 0 [m]");
  pos(lower_lead_ramp_m, "lower_lead_ramp_m");
  if (!(lower_level_phase >= 0 && lower_level_phase < 1))
    throw InputError("reproduction lower_level_phase must be in [0, 1)");
  pos(stop_decel, "stop_decel");
  pos(push_swing_speed, "push_swing_speed");
  if (!(carry_end_gain >= 0) || !std::isfinite(carry_end_gain))
    throw InputError("reproduction carry_end_gain must be >= 0 [1/s] (0: off)");
  if (!(push_lead_force_n > 0)) throw InputError("reproduction push_lead_force_n must be positive [N] (infinite: off)");
  if (!(push_lead_return_m >= 0) || !std::isfinite(push_lead_return_m))
    throw InputError("reproduction push_lead_return_m must be >= 0 [m]");
  pos(release_fall_speed, "release_fall_speed");
  pos(release_level_m, "release_level_m");
  pos(level_settle_speed, "level_settle_speed");
  pos(level_settle_s, "level_settle_s");
  hysteresis.validate();
  scorer.validate();
  if (!(tp_rebuild_m >= 0) || !std::isfinite(tp_rebuild_m)) throw InputError("reproduction tp_rebuild_m must be >= 0");
  if (!(tp_carry_timeout_s > 0) || !std::isfinite(tp_carry_timeout_s))
    throw InputError("reproduction tp_carry_timeout_s must be positive");
  if (!(tp_approach_gain >= 0) || !std::isfinite(tp_approach_gain) || !(tp_approach_speed >= 0) ||
      !std::isfinite(tp_approach_speed) || !(tp_approach_from >= 0 && tp_approach_from < 1))
    throw InputError("reproduction tp_approach_gain, tp_approach_speed must be >= 0, tp_approach_from in [0, 1)");
}

namespace {
void requireShape(const learning::GmmModel& m, size_t inputs, size_t outputs, bool stiffness, const char* stage) {
  m.validate();
  if (m.inputs.size() != inputs || m.outputs.size() != outputs)
    throw learning::ModelError(std::string(stage) + " model: expected " + std::to_string(inputs) + " inputs and " +
                               std::to_string(outputs) + " outputs");
  if (stiffness && m.stiffness.size() != m.numComponents())
    throw learning::ModelError(std::string(stage) + " model: no stiffness vector");
  if (!(m.duration_s > 0)) throw learning::ModelError(std::string(stage) + " model: duration_s must be positive");
}
}  // namespace

ReproductionPolicy::ReproductionPolicy(const StageModels& models, const ReproductionParams& p)
    : models_(models), p_(p), in1_(1), out1_(1), in2_(2), out2_(2), cov2_(2, 2) {
  p_.validate();
  lead_win_ = static_cast<size_t>(std::lround(p_.follow_lag_rate_window_s / kControlDt));
  if (models_.lift) {
    requireShape(*models_.lift, 1, 1, true, "lift");
    lift_force_.emplace(*models_.lift);
  }
  if (models_.carry) {
    requireShape(*models_.carry, 2, 2, false, "carry");
    learning::WeightOptions wo;
    wo.input_noise_std = p_.carry_input_noise;
    carry_gmr_.emplace(*models_.carry, models_.carry->inputs, models_.carry->outputs, wo);
  }
  if (models_.carry_tp) {
    models_.carry_tp->validate();
    if (models_.carry_tp->dim() != 4 || models_.carry_tp->numFrames() != 2 || models_.carry_tp->inputs.size() != 2 ||
        models_.carry_tp->outputs.size() != 2)
      throw learning::ModelError("carry TP-GMM: expected x, y, dx, dy in 2 frames (start, goal), 2 inputs, 2 outputs");
    learning::WeightOptions wo;
    wo.input_noise_std = p_.carry_input_noise;
    tp_gmr_.emplace(*models_.carry_tp, wo);
  }
  if (models_.lower) {
    requireShape(*models_.lower, 1, 1, true, "lower");
    lower_force_.emplace(*models_.lower);
  }
  if (p_.follow) phase_.emplace(p_.follow_force_ref, p_.follow_rate_max, p_.follow_tau, kControlDt, p_.follow_ti);
  if (p_.monitor && models_.complete()) {
    scorer_.emplace(*models_.lift, *models_.carry, *models_.lower, p_.scorer);
    monitor_.emplace(p_, kControlDt);
    // Two windows: the far end's velocity now and one window before (its deceleration).
    const size_t n = 2 * static_cast<size_t>(std::max(1.0, std::round(p_.encoder_window_s / kControlDt))) + 1;
    far_ring_.assign(n, Eigen::Vector3d::Zero());
    grasp_ring_.assign(n, Eigen::Vector3d::Zero());
    const size_t ns = 2 * static_cast<size_t>(std::max(1.0, std::round(p_.stop_slow_window_s / kControlDt))) + 1;
    slow_far_.assign(ns, Eigen::Vector3d::Zero());
    slow_grasp_.assign(ns, Eigen::Vector3d::Zero());
  }
}

void ReproductionPolicy::enter(int stage, const PolicyInput& in) {
  stage_ = stage;
  stage_start_t_ = in.t;
  z_shift_ = 0;
  const learning::GmmModel* m = stage == kReproLift ? &*models_.lift : stage == kReproLower ? &*models_.lower : nullptr;
  if (m && p_.vertical_stage_frame) z_shift_ = in.x.z() - m->start.z();
  z_entry_ = in.x.z();
  z_scale_ = 1.0;
  // Lowering onto the goal's placing height (a TP carry to a goal seen at run time): the demonstrated lowering is
  // stretched onto the drop from here to the goal's height, stage height = entry + (z - entry) * scale with scale =
  // demonstrated drop / drop to the goal, so it starts where the model starts (no force step) and its end (the
  // model's target, the stage's end condition) is the goal's height (docs/goals.md).
  if (stage == kReproLower && tp_active_ && has_goal_ && p_.vertical_stage_frame) {
    const double demo_drop = m->start.z() - m->target.z(), drop = in.x.z() - goal_.z();
    if (demo_drop > p_.tolerance_z && drop > p_.tolerance_z) z_scale_ = demo_drop / drop;
  }
  xy_shift_.setZero();
  if (stage == kReproCarry && usesTpCarry()) {
    tp_start_ = in.x.head<2>();
    rebuildTpCarry();
    tp_active_ = true;
  } else if (stage == kReproCarry) {
    tp_active_ = false;
    if (p_.carry_stage_frame) xy_shift_ = in.x.head<2>() - models_.carry->start.head<2>();
  }
  carry_rel0_set_ = false;
  far_lead_ = 0;
  lead_head_ = lead_count_ = 0;
}

double ReproductionPolicy::tpCarryTimeout() const {
  if (!models_.carry) return p_.tp_carry_timeout_s;
  // The single-frame carry's time-out, for the carry's length now: a goal farther than the demonstrations' mean
  // displacement (or one that moved: the re-anchored start lengthens the path) takes proportionally longer at the
  // demonstrated speeds; the time-out is there for a stuck carry, not for a long one.
  const double demo_len = (models_.carry->target.head<2>() - models_.carry->start.head<2>()).norm();
  const double len = (goal_.head<2>() - tp_start_).norm();
  const double scale = demo_len > p_.tolerance_xy ? std::max(1.0, len / demo_len) : 1.0;
  return p_.timeout_factor * models_.carry->duration_s * scale;
}

void ReproductionPolicy::approachFloor(const Eigen::Vector2d& x, Eigen::Vector2d& v) const {
  if (p_.tp_approach_gain <= 0 || p_.tp_approach_speed <= 0) return;
  const Eigen::Vector2d path = goal_.head<2>() - tp_start_, e = goal_.head<2>() - x;
  const double d = e.norm();
  if (d < 1e-9 || path.squaredNorm() < 1e-12) return;
  const double progress = (x - tp_start_).dot(path) / path.squaredNorm();
  const double s = std::clamp((progress - p_.tp_approach_from) / (1.0 - p_.tp_approach_from), 0.0, 1.0);
  const double w = s * s * (3.0 - 2.0 * s);  // smoothstep: no step where the floor begins
  const Eigen::Vector2d u = e / d;
  const double floor = w * std::min(p_.tp_approach_gain * d, p_.tp_approach_speed), along = v.dot(u);
  if (along < floor) v += (floor - along) * u;
}

void ReproductionPolicy::setGoal(const Eigen::Vector3d& goal, double heading, bool heading_known) {
  if (!goal.allFinite() || !std::isfinite(heading)) throw InputError("reproduction: non-finite goal");
  goal_ = goal;
  heading_ = heading;
  heading_known_ = heading_known;
  has_goal_ = true;
}

void ReproductionPolicy::rebuildTpCarry() {
  const Eigen::Vector2d g = goal_.head<2>();
  const Eigen::Vector2d d = g - tp_start_;
  // The goal frame's heading: the final heading if the detector gives it, else the direction of approach (what
  // the demonstrations' goal frames were given; learning/tpgmm.hpp).
  const double h = heading_known_ ? heading_ : std::atan2(d.y(), d.x());
  tp_gmr_->setFrames(tp_start_, 0.0, g, h);
  tp_built_for_ = g;
}

void ReproductionPolicy::start(const PolicyInput& in) {
  z0_ = in.x.z();
  held_level_set_ = carry_level_set_ = level_set_ = false;
  level_settled_ticks_ = 0;
  if (phase_) phase_->reset();
  enter(lift_force_ ? kReproLift : carry_gmr_ ? kReproCarry : lower_force_ ? kReproLower : kReproDone, in);
  enter(lift_force_                     ? kReproLift
        : (carry_gmr_ || usesTpCarry()) ? kReproCarry
        : lower_force_                  ? kReproLower
                                        : kReproDone,
        in);
}

PolicyOutput ReproductionPolicy::update(const PolicyInput& in) {
  PolicyOutput out;
  gmr_v_.setZero();
  // A stage's time-out does not run while the partner holds the task up (stopped, released, pushing): the task
  // resumes where it was.
  // Following the partner, the carry's time-out counts the learned motion's time, not the wall's: slowed by the
  // partner to pace r < 1, its clock runs at r (a partner at 1.3 of the demonstrations' duration would otherwise
  // see the carry end by the time-out before its target). A faster partner's carry keeps the wall-clock bound.
  if (event() != kEventNone || waiting_)
    stage_start_t_ += kControlDt;
  else if (stage_ == kReproCarry && phase_ && !tp_active_)
    stage_start_t_ += (1.0 - std::clamp(phase_->rate(), 0.0, 1.0)) * kControlDt;
  const double t = in.t - stage_start_t_;
  const bool z_rest = p_.settle_speed == 0 || std::abs(in.xdot.z()) <= p_.settle_speed;
  const bool xy_rest = p_.settle_speed == 0 || in.xdot.head<2>().norm() <= p_.settle_speed;
  // Advance through stages whose end condition holds (at most one switch per tick), never while the partner holds
  // the task up: a lift whose grasp bounced up to its target height during a release (5 kg: +6 cm while joint 4
  // saturated and recovered) began the carry with the object hanging.
  switch (event() != kEventNone ? kReproNone : stage_) {
    case kReproLift: {
      const auto& m = *models_.lift;
      if ((stageZ(in.x.z()) >= m.target.z() - p_.tolerance_z && z_rest) || t >= p_.timeout_factor * m.duration_s)
        enter((carry_gmr_ || usesTpCarry()) ? kReproCarry : lower_force_ ? kReproLower : kReproDone, in);
      break;
    }
    case kReproCarry: {
      if (tp_active_) {
        // TP carry: reached at the goal (or past it along start -> goal), at rest; time-out as the single-frame's.
        const Eigen::Vector2d d = goal_.head<2>() - tp_start_;
        const Eigen::Vector2d xy = in.x.head<2>();
        const double progress = d.squaredNorm() > 0 ? (xy - tp_start_).dot(d) / d.squaredNorm() : 1.0;
        const double t_max = tpCarryTimeout();
        if ((((xy - goal_.head<2>()).norm() <= p_.tolerance_xy || progress >= 1.0) && xy_rest) || t >= t_max)
          enter(lower_force_ ? kReproLower : kReproDone, in);
        break;
      }
      const auto& m = *models_.carry;
      // Reached: within the tolerance of the target, or within it along the demonstrated start -> target direction
      // (past it included: GMR beyond the data keeps the last components' small velocity, the target would be passed
      // by otherwise). Along, not only in norm: a partner who leads the carry on a path of their own, or pulls the
      // compliant robot aside, holds it off the demonstrated end across it, and the end envelope, which stops it at
      // the target along the path, then left the carry short of both rules until its time-out (a lead at pace 0.6,
      // 3 kg: at phase 0.99 from 26 s, ended by the time-out at 32.1 s).
      const Eigen::Vector2d d = m.target.head<2>() - m.start.head<2>();
      const Eigen::Vector2d xy = in.x.head<2>() - xy_shift_;
      const double progress = d.squaredNorm() > 0 ? (xy - m.start.head<2>()).dot(d) / d.squaredNorm() : 1.0;
      const double left_along = (1.0 - progress) * d.norm();
      // Following through the pivot (follow_lag_ref): not before the partner has come up, their end within
      // tolerance_xy of where it was against the robot's as the carry began. A partner slower than the robot is in
      // their carry's slow end as the robot reaches its target; the lowering then began under a partner still
      // carrying (pace 1.5, real time: partner_stopped named in the lowering).
      const bool partner_up = !(carry_rel0_set_ && phase_) || far_lead_ >= -p_.tolerance_xy;
      if ((((xy - m.target.head<2>()).norm() <= p_.tolerance_xy || left_along <= p_.tolerance_xy) && xy_rest &&
           partner_up) ||
          t >= p_.timeout_factor * m.duration_s)
        enter(lower_force_ ? kReproLower : kReproDone, in);
      break;
    }
    case kReproLower: {
      const auto& m = *models_.lower;
      // Stretched onto a longer drop (a goal below the start height), the lowering takes proportionally longer: its
      // time-out too (unstretched, a 24 cm drop onto a goal 8 cm below was cut off 3.4 cm above it, measured).
      const double t_max = p_.timeout_factor * m.duration_s * std::max(1.0, 1.0 / z_scale_);
      if ((stageZ(in.x.z()) <= m.target.z() + p_.tolerance_z && z_rest) || t >= t_max) enter(kReproDone, in);
      break;
    }
    default:
      break;
  }
  out.stage = stage_;
  out.stage_time = in.t - stage_start_t_;
  switch (stage_) {
    case kReproLift:
    case kReproLower: {
      const bool lift = stage_ == kReproLift;
      auto& model = lift ? *lift_force_ : *lower_force_;
      const auto& m = lift ? *models_.lift : *models_.lower;
      in1_[0] = stageZ(in.x.z());
      const learning::QueryInfo qi = model.force(in1_, out1_);
      out.compliant = {false, false, true};
      out.force_offset.z() = out1_[0];
      out.fallback = qi.fallback;
      out.stage_max = p_.timeout_factor * m.duration_s * (lift ? 1.0 : std::max(1.0, 1.0 / z_scale_));
      out.target = m.target;
      out.target.z() = z_entry_ + (m.target.z() - stageZ(z_entry_)) / z_scale_;
      break;
    }
    case kReproCarry: {
      if (tp_active_) {
        if ((goal_.head<2>() - tp_built_for_).norm() > p_.tp_rebuild_m) {
          tp_start_ = reanchorStart(tp_start_, tp_built_for_, goal_.head<2>(), in.x.head<2>());
          rebuildTpCarry();
        }
        Eigen::Vector2d v;
        const learning::QueryInfo qi = tp_gmr_->queryMean(in.x.head<2>(), v);
        approachFloor(in.x.head<2>(), v);
        out.xdot_ff.head<2>() = v;
        gmr_v_ = v;
        out.compliant = {p_.carry_compliant, p_.carry_compliant, false};
        out.fallback = qi.fallback;
        out.stage_max = tpCarryTimeout();
        out.target = Eigen::Vector3d(goal_.x(), goal_.y(), in.x.z());
        break;
      }
      const auto& m = *models_.carry;
      in2_ = in.x.head<2>() - xy_shift_;
      const learning::QueryInfo qi = carry_gmr_->queryMean(in2_, out2_);
      out.xdot_ff.head<2>() = out2_;
      gmr_v_ = out2_;
      out.compliant = {p_.carry_compliant, p_.carry_compliant, false};
      out.fallback = qi.fallback;
      out.stage_max = p_.timeout_factor * m.duration_s;
      out.target = m.target + Eigen::Vector3d(xy_shift_.x(), xy_shift_.y(), 0);
      const Eigen::Vector2d d = m.target.head<2>() - m.start.head<2>();
      out.phase = d.squaredNorm() > 0 ? (in2_ - m.start.head<2>()).dot(d) / d.squaredNorm() : 1.0;
      if (phase_) {
        // Along the learned direction (GMR's, or the path's where GMR gives almost none, as at rest).
        const Eigen::Vector2d dir = out2_.norm() > 1e-3 ? Eigen::Vector2d(out2_.normalized())
                                    : d.norm() > 0      ? Eigen::Vector2d(d.normalized())
                                                        : Eigen::Vector2d::Zero();
        // The far end's lead along the carry (follow_lag_ref), as a force: a partner walking slower than the robot
        // turns the object about the pivot grasp, which passes no force across it.
        double f_lead = 0;
        const Eigen::Vector2d a_h = in.object_axis.head<2>();
        if (p_.follow_lag_ref > 0 && p_.object_length > 0 && in.object_axis_valid && a_h.norm() > 0.5 && d.norm() > 0) {
          const Eigen::Vector2d rel = p_.object_length * a_h, u = d.normalized();
          if (!carry_rel0_set_) carry_rel0_ = rel;
          carry_rel0_set_ = true;
          // Not while a disturbance turns the object (an event, a swing not yet back where it began, a lead through
          // the swing: the swing rules' latches): the lead is held at its value before it and counts on from there
          // after. A push across the object towards the carry's side held the far end 10 cm ahead for 3 s, and the
          // pace went to its bound as soon as the push's event cleared.
          if (event() != kEventNone || swing_set_ || lead_held_)
            carry_rel0_ = rel - far_lead_ * u;
          else
            far_lead_ = (rel - carry_rel0_).dot(u);
          // The lead's rate over the window (follow_lag_td): the window's first value is the ring's oldest.
          double lead_rate = 0;
          if (lead_count_ >= lead_win_)
            lead_rate = (far_lead_ - lead_ring_[(lead_head_ + lead_ring_.size() - lead_win_) % lead_ring_.size()]) /
                        (lead_win_ * kControlDt);
          lead_ring_[lead_head_] = far_lead_;
          lead_head_ = (lead_head_ + 1) % lead_ring_.size();
          lead_count_ = std::min(lead_count_ + 1, lead_ring_.size());
          f_lead = p_.follow_force_ref * (far_lead_ + p_.follow_lag_td * lead_rate) / p_.follow_lag_ref;
        }
        out.phase_rate = phase_->update(in.force.head<2>().dot(dir) + f_lead);
        out.xdot_ff.head<2>() *= out.phase_rate;
      }
      if (p_.carry_end_gain > 0 && d.norm() > 0) {
        // The end envelope (ReproductionParams::carry_end_gain): no creeping on past the target.
        const Eigen::Vector2d u = d.normalized();
        const double along = out.xdot_ff.head<2>().dot(u);
        const double cap = p_.carry_end_gain * std::max(0.0, (m.target.head<2>() - in2_).dot(u));
        if (along > cap) out.xdot_ff.head<2>() *= cap / along;
      }
      break;
    }
    default:
      out.done = true;
      break;
  }
  if (stage_ == kReproLift || stage_ == kReproLower) {
    const auto& m = stage_ == kReproLift ? *models_.lift : *models_.lower;
    const double dz = m.target.z() - m.start.z();
    out.phase = std::abs(dz) > 0 ? (stageZ(in.x.z()) - m.start.z()) / dz : 1.0;
  }
  if (monitor_ && stage_ >= kReproLift && stage_ <= kReproLower) react(in, out);
  return out;
}

void ReproductionPolicy::farEnd(const PolicyInput& in, double carry_phase, int mid_vertical, MonitorInput& mi) {
  const bool mid_carry = carry_phase > 0.02 && carry_phase < 0.95;
  // The axis low-passed (encoder noise), the far end p_far = x + L a, and the velocities of the far end and of it
  // relative to the grasp as differences over the window (allocation-free ring).
  const double alpha = 1.0 - std::exp(-kControlDt / p_.encoder_tau);
  if (!axis_init_) axis_f_ = in.object_axis;
  axis_init_ = true;
  axis_f_ += alpha * (in.object_axis - axis_f_);
  const Eigen::Vector3d a = axis_f_.norm() > 1e-9 ? Eigen::Vector3d(axis_f_.normalized()) : in.object_axis;
  const Eigen::Vector3d rel = p_.object_length * a;
  const size_t n = far_ring_.size(), half = (n - 1) / 2;
  const size_t oldest = ring_count_ >= n ? ring_head_ : 0, middle = (ring_head_ + half) % n;
  const Eigen::Vector3d far_old = far_ring_[middle], rel_old = grasp_ring_[middle], far_older = far_ring_[oldest],
                        rel_older = grasp_ring_[oldest];
  const double w = ring_count_ >= n ? half * kControlDt : 0.0;
  far_ring_[ring_head_] = in.x + rel;
  grasp_ring_[ring_head_] = rel;
  ring_head_ = (ring_head_ + 1) % n;
  if (ring_count_ < n) ++ring_count_;
  // The slow stop rule's windows: far end and grasp, now, one window and two windows ago.
  const size_t ns = slow_far_.size(), hs = (ns - 1) / 2;
  const size_t s_oldest = slow_count_ >= ns ? slow_head_ : 0, s_middle = (slow_head_ + hs) % ns;
  const bool slow_ready = slow_count_ >= ns;
  const Eigen::Vector3d sf_mid = slow_far_[s_middle], sf_old = slow_far_[s_oldest], sg_mid = slow_grasp_[s_middle];
  slow_far_[slow_head_] = in.x + rel;
  slow_grasp_[slow_head_] = in.x;
  slow_head_ = (slow_head_ + 1) % ns;
  if (slow_count_ < ns) ++slow_count_;
  // The far end's level relative to the grasp, taken as each stage begins (the partner holds their end level with
  // the robot's as they lift, carry and lower together), but not while a release lasts: a stage that ends with the
  // object hanging (a release during the lift, its time-out paused) keeps the level the partner must restore.
  const bool released = monitor_ && monitor_->event() == kEventReleased;
  if (stage_ != level_stage_ && !released) level_set_ = false;
  const bool at_rest = w > 0 && std::abs((rel - rel_old).z()) <= p_.level_settle_speed * w;
  level_settled_ticks_ = at_rest ? level_settled_ticks_ + 1 : 0;
  if (!level_set_ && !released && stage_ >= kReproLift && stage_ <= kReproLower &&
      level_settled_ticks_ * kControlDt >= p_.level_settle_s - 1e-9) {
    level_ref_ = rel.z();
    level_set_ = true;
    level_stage_ = stage_;
  }
  mi.far_end_level = !level_set_ || std::abs(rel.z() - level_ref_) <= p_.release_level_m;
  mi.far_end_level_known = level_set_;
  // The level the partner held before the lowering (the carry's, else the lift's; a task that begins with the
  // lowering: its own): the lowering's tilt is against it, not against the lowering's own start, where a partner
  // who lowered first (a fast lead) is already below.
  if (level_set_ && (level_stage_ != kReproLower || !held_level_set_) && !carry_level_set_) {
    held_level_ = level_ref_;
    held_level_set_ = true;
  }
  // In the carry the level is taken once it is under way (lower_level_phase), not as it begins: a stop or a re-grasp
  // late in the lift leaves the partner's end below for a second after the carry began, and with that for its
  // level the robot waited in the lowering for a partner to come down who was waiting for it (a stop 3 s into the
  // lift, 1 kg: the lowering never began).
  if (stage_ == kReproCarry && !carry_level_set_ && !released && carry_phase >= p_.lower_level_phase) {
    held_level_ = rel.z();
    held_level_set_ = carry_level_set_ = true;
  }
  tilt_ = rel.z() - held_level_;
  tilt_valid_ = held_level_set_;
  if (!(w > 0)) return;
  const Eigen::Vector3d v_far = (in.x + rel - far_old) / w, v_rel = (rel - rel_old) / w;
  const Eigen::Vector3d v_far_before = (far_old - far_older) / w, v_rel_before = (rel_old - rel_older) / w;
  mi.swing_accel = (v_rel - v_rel_before).head<2>().norm() / w;
  mi.far_end_falling = v_rel.z() <= -p_.release_fall_speed;
  // Stopped: the learned motion expects progress, the grasp moves across the object and the far end stands (the
  // object turns about the far end; a far end pushed aside moves fast, the other way or not). Along the object the
  // rigid object pushes the far end on with the grasp, against the partner's hand: that part is in the force (the pace
  // law, the score).
  const Eigen::Vector2d a_h = a.head<2>();
  bool stopped = false;
  const bool standing = monitor_ && monitor_->event() == kEventStopped;
  const bool carry_rules = carry_phase > 0.02 && a_h.norm() > 0.5;
  const Eigen::Vector2d across_dir =
      a_h.norm() > 1e-9 ? Eigen::Vector2d(Eigen::Vector2d(-a_h.y(), a_h.x()) / a_h.norm()) : Eigen::Vector2d::Zero();
  if (standing && carry_rules) {
    // The robot stops and stands for the stopped partner: the stop lasts until the partner walks on, their end
    // moving stop_walk_on_m from where it stood, or faster than the grasp and at half of stop_expect_speed for
    // stop_walk_on_s, in any direction (along the object too, which the rules below cannot see). Those rules fail
    // once the grasp no longer moves across the object, and their one-tick far-end speed (from the encoder: its
    // noise, ~0.3 mm at the far end, differenced over 25 ms) disarmed them in some runs as the robot stood, though
    // the far end moved under 1 cm/s: the stop cleared and the robot went on (3 cm in a 4 s stop at 3 kg; 11.5 cm
    // at 1 kg). Faster than the grasp: the robot's own stop pushes the far end on against the partner's hand for
    // ~0.1 s, slower than the grasp.
    const double far_h = v_far.head<2>().norm(), grasp_h = (v_far - v_rel).head<2>().norm();
    walk_ticks_ = far_h >= 0.5 * p_.stop_expect_speed && far_h >= grasp_h ? walk_ticks_ + 1 : 0;
    if (walk_ticks_ * kControlDt >= p_.stop_walk_on_s) stop_armed_ = false;
    stopped = standingFor(in.x + rel);
    slow_armed_ = slow_stop_ = false;
  } else if (carry_rules) {
    walk_ticks_ = 0;
    // A lead's end (push_lead_force_n) swings the far end back while the partner walks on: the far end slows across
    // the object as a stopped partner's does, which armed both rules below (a stop named as a 15 N lead ended). Not
    // while the lead lasts and its return swing is in the slow rule's windows, unless the far end stands.
    const bool lead_walking = (lead_held_ || lead_quiet_ticks_ < static_cast<long>(slow_far_.size())) &&
                              gmr_v_.norm() > 1e-3 &&
                              v_far.head<2>().dot(gmr_v_.normalized()) >= 0.5 * p_.stop_expect_speed;
    if (mid_carry && gmr_v_.norm() >= p_.stop_expect_speed) {
      const double across = (v_far - v_rel).head<2>().dot(across_dir);  // the grasp's speed across the object
      const double far_across = std::abs(v_far.head<2>().dot(across_dir));
      const double decel = (std::abs(v_far_before.head<2>().dot(across_dir)) - far_across) / w;
      if (decel >= p_.stop_decel && !lead_walking) stop_armed_ = true;
      if (far_across >= 0.5 * p_.stop_expect_speed && far_across >= p_.stop_far_ratio * std::abs(across))
        stop_armed_ = false;  // the far end moves across the object: walking (on)
      if (std::abs(across) >= p_.stop_expect_speed)
        stopped = stop_armed_ && far_across < p_.stop_far_ratio * std::abs(across);
    }
    // The slow rule (ReproductionParams::stop_slow_*): the same test on displacements over its two windows, where
    // the robot moves too slowly for the speeds above.
    if (slow_ready && carry_phase < 1.0) {
      const double ws = hs * kControlDt;
      const double g_across = std::abs((in.x - sg_mid).head<2>().dot(across_dir));
      const double f_across = std::abs((in.x + rel - sf_mid).head<2>().dot(across_dir));
      const double f_before = std::abs((sf_mid - sf_old).head<2>().dot(across_dir));
      if (f_before >= 0.5 * p_.stop_expect_speed * ws && f_before - f_across >= p_.stop_drop_ratio * f_before &&
          !lead_walking)
        slow_armed_ = true;
      if (f_across >= 0.5 * p_.stop_expect_speed * ws && f_across >= p_.stop_far_ratio * g_across)
        slow_armed_ = slow_stop_ = false;  // the far end moves across the object: walking (on)
      // Once it held, the stop lasts while the rule stays armed: the far end's noise (~0.1 mm over a window) flicks
      // the ratio test at these small displacements, and every flick restarted the monitor's stop_detect_s.
      if (slow_armed_ && gmr_v_.norm() >= p_.stop_slow_expect_speed && g_across >= p_.stop_slow_travel_m &&
          f_across < p_.stop_far_ratio * g_across)
        slow_stop_ = true;
      if (slow_stop_ && slow_armed_) {
        stopped = true;
        stop_armed_ = true;  // standing for the partner (above) goes by the stop's arming
      }
    }
  } else if (mid_vertical != 0) {
    // The lowering (mid_vertical -1) and the lift (+1): the same rule on the vertical motion. The grasp moves down
    // (up), the far end stands (the partner stopped lowering (lifting) their end: the object tilts about it) after
    // stopping abruptly; a partner lowering (lifting) with the robot moves their end with it.
    const double sgn = mid_vertical;
    const double along = sgn * (v_far.z() - v_rel.z());  // the grasp's vertical speed, along the stage's motion
    const double far_v = std::abs(v_far.z());
    const double before = std::abs(v_far_before.z());
    const double decel = (before - far_v) / w;
    if (decel >= p_.stop_decel ||
        (before >= 0.5 * p_.stop_expect_speed && before - far_v >= p_.stop_drop_ratio * before))
      stop_armed_ = true;
    if (far_v >= 0.5 * p_.stop_expect_speed && far_v >= p_.stop_far_ratio * std::abs(along))
      stop_armed_ = false;  // the far end moves again: lowering (lifting) on
    // Only with the far end level with the grasp or behind it (above it in the lowering, below it in the lift; the
    // object's axis from the encoder: level at 0): a partner who has moved their end ahead of the robot (a lead)
    // stands there, waiting for the robot to come, and holds nothing up.
    // Once the rule has held, it holds while the grasp slows (the ratio fails as the grasp's speed falls, not as
    // the far end moves) and the far end stays armed.
    if (along >= p_.stop_expect_speed && sgn * rel.z() <= 0)
      stopped = stop_armed_ && (vertical_held_ || far_v < p_.stop_far_ratio * along);
    else if ((monitor_ && monitor_->event() == kEventStopped) || vertical_held_)
      // The robot stands for the stopped partner: the stop lasts until they lower (lift) their end on. This rule
      // alone, failing as soon as the robot stood, let the robot lower on in a stop-go cycle (1 kg, default scenario:
      // 2.4 cm more in each of 2 cycles during a 3 s stop). Also before the stop is named: the compliant lowering
      // follows a partner who stops, and at 5 kg the grasp came to rest within 0.1 s of the rule first holding
      // (the far end held, the object tilting about it), before the monitor's stop_detect_s: the stop was never
      // named and the lowering's time-out ran while the robot stood with the partner (it ended "done" 5 cm above
      // its target).
      stopped = standingFor(in.x + rel);
    vertical_held_ = stopped;
  } else if (stage_ != kReproCarry && stage_ != kReproLower) {
    stop_armed_ = false;  // the lift outside its rule's window too: the carry begins disarmed, as before the rule
  }
  if (stage_ != kReproCarry) slow_armed_ = slow_stop_ = false;
  if (mid_vertical == 0) vertical_held_ = false;
  if (!stopped) stand_set_ = false;
  mi.stopped = stopped;
  mi.far_end_swinging = !stopped && v_rel.head<2>().norm() >= p_.push_swing_speed;
  if (stage_ == kReproLift) {
    // The lift's swing rules see only the swing across the object (ReproductionParams::lift_swing_events): a release
    // turns the object down about the grasp, in the vertical plane through its axis, so its far end's horizontal
    // motion is along the axis.
    mi.far_end_swinging = !stopped && std::abs(v_rel.head<2>().dot(across_dir)) >= p_.push_swing_speed;
    mi.swing_accel = std::abs((v_rel - v_rel_before).head<2>().dot(across_dir)) / w;
  }
  // The partner leading through the swing (ReproductionParams::push_lead_force_n): judged while the swing builds up
  // (the monitor raises a swing only after its hysteresis' on_ticks), held while the pull lasts or the far end stays
  // ahead of where the lead began. A partner pulling their end on along a carry 56 degrees off the object's axis
  // swings it ahead and pulls the flange along it; a push across it pulls nothing along it at first, and a stopped
  // partner's end swings back as the robot walks on.
  // The far end's arc turned from heading yaw0 in the direction sign (+1 counter-clockwise) [m]; the heading where
  // a swing seen now began (before the differencing window); the swing's speed across the object.
  const double swing_across = v_rel.head<2>().dot(across_dir);
  const double yaw_before = std::atan2(rel_older.y(), rel_older.x());
  const auto turned_from = [&](double yaw0, double sign) {
    return std::remainder(std::atan2(a_h.y(), a_h.x()) - yaw0, 2.0 * M_PI) * sign * p_.object_length;
  };
  if (stage_ == kReproCarry && carry_rules && gmr_v_.norm() > 1e-3) {
    const Eigen::Vector2d d = gmr_v_.normalized(), a_u = a_h.normalized();
    const double d_along = d.dot(a_u), d_across = d.dot(across_dir);
    const double pull = (d_along >= 0 ? 1.0 : -1.0) * in.force.head<2>().dot(a_u);  // along the object, carry's way
    if (!lead_held_) {
      if (mi.far_end_swinging && swing_across * d_across > 0 && std::abs(d_along) > 1e-3 &&
          pull >= p_.push_lead_force_n) {
        lead_held_ = true;
        lead_yaw0_ = yaw_before;
        lead_sign_ = swing_across > 0 ? 1.0 : -1.0;
      }
    } else if (!mi.far_end_swinging) {
      if (turned_from(lead_yaw0_, lead_sign_) <= p_.push_lead_return_m || pull < 0.5 * p_.push_lead_force_n)
        lead_held_ = false;
    }
  } else {
    lead_held_ = false;
  }
  mi.partner_leading = lead_held_;
  lead_quiet_ticks_ = lead_held_ ? 0 : lead_quiet_ticks_ + 1;
  // Where the last swing began (the object's heading before it, and which way it turned): a swing back towards there
  // while the far end is still turned is that disturbance ending (the partner stops pushing, their hand brings
  // their end back), not a new one. Past where it began, or once back and still, the next swing is new.
  const bool vertical_swings =
      ((stage_ == kReproLower && p_.lower_swing_events) || (stage_ == kReproLift && p_.lift_swing_events)) &&
      a_h.norm() > 0.5;
  if ((stage_ == kReproCarry && carry_rules) || vertical_swings) {
    if (!swing_set_ && mi.far_end_swinging) {
      swing_set_ = true;
      swing_yaw0_ = yaw_before;
      swing_sign_ = swing_across > 0 ? 1.0 : -1.0;
    }
    if (swing_set_) {
      const double turned = turned_from(swing_yaw0_, swing_sign_);
      mi.swing_returning = mi.far_end_swinging && swing_across * swing_sign_ < 0 && turned > p_.push_lead_return_m;
      if ((!mi.far_end_swinging && turned <= p_.push_lead_return_m) || turned < -p_.push_lead_return_m)
        swing_set_ = false;
    }
  } else {
    swing_set_ = false;
  }
}

int ReproductionPolicy::midVertical(double phase) const {
  if (!(phase > 0.02 && phase < 0.95)) return 0;
  if (stage_ == kReproLower) return -1;
  return stage_ == kReproLift && p_.lift_stop_rule ? 1 : 0;
}

bool ReproductionPolicy::standingFor(const Eigen::Vector3d& far) {
  if (!stand_set_) {
    stand_from_ = far;
    stand_set_ = true;
  }
  // Walked on: the far end has come stop_walk_on_m from where it stood when the robot stopped for it (its swing as
  // the robot stops moves it a few mm against the partner's hand; their walking, steadily away).
  if ((far - stand_from_).norm() >= p_.stop_walk_on_m) stop_armed_ = false;
  return stop_armed_;
}

void ReproductionPolicy::react(const PolicyInput& in, PolicyOutput& out) {
  learning::TaskSample ts;
  ts.stage = stage_;
  ts.x = in.x - Eigen::Vector3d(xy_shift_.x(), xy_shift_.y(), 0.0);
  ts.x.z() = stageZ(in.x.z());
  // The force the robot's partner role supplies, as the demonstrator's force was in the demonstrations: there the
  // demonstrator drove the compliant flange, f_demo = Psi_z z' - f_object (quasi-static); here the learned force
  // drives it the same way while z is compliant (lift, lower), and the position hold supplies it in the carry.
  ts.support = -in.force.z() + (stage_ == kReproCarry ? 0.0 : p_.support_damping * in.xdot.z());
  ts.horizontal = in.force.head<2>();
  const learning::AnomalyValue& v = scorer_->score(ts);
  out.anomaly_score = v.residual;
  out.anomaly_nll = v.nll;
  out.anomaly_threshold = scorer_->threshold(stage_);
  out.anomaly_nll_threshold = scorer_->nllThreshold(stage_);
  MonitorInput mi;
  if (out.anomaly_threshold > 0) mi.ratio = v.residual / out.anomaly_threshold;
  // The NLL counts in nats over its threshold: one nat above it is as far over as the residual at its threshold.
  if (p_.nll_events && out.anomaly_nll_threshold != 0)
    mi.ratio = std::max(mi.ratio, 1.0 + (v.nll - out.anomaly_nll_threshold));
  const bool scored_stage = (stage_ == kReproLift && p_.monitor_lift) || (stage_ == kReproCarry && p_.monitor_carry) ||
                            (stage_ == kReproLower && p_.monitor_lower);
  if (!scored_stage) mi.ratio = 0;
  mi.support_residual = scorer_->supportResidual();
  mi.horizontal_residual = scorer_->horizontalResidual();
  if (!scored_stage && (stage_ == kReproLift || stage_ == kReproLower) && p_.outside_horizontal_margin > 0 &&
      out.anomaly_threshold > 0) {
    // The horizontal part alone (ReproductionParams::outside_horizontal_margin), so what it raises is classified by
    // the horizontal force: a push, or a stumble by its size or rise.
    mi.ratio = mi.horizontal_residual / (p_.outside_horizontal_margin * out.anomaly_threshold);
    mi.support_residual = 0;
  }
  mi.horizontal_force = ts.horizontal.norm();
  if (stage_ == kReproCarry && gmr_v_.norm() > 0 && mi.horizontal_force > 0)
    mi.force_along_carry = ts.horizontal.dot(gmr_v_) / (mi.horizontal_force * gmr_v_.norm());
  mi.torque_ratio = in.torque_ratio;
  const bool encoder = in.object_axis_valid && p_.object_length > 0;
  tilt_valid_ = false;
  if (encoder) farEnd(in, stage_ == kReproCarry ? out.phase : -1.0, midVertical(out.phase), mi);
  // Outside the scored stages the encoder still shows a release (the far end falls: kinematics, not the learned
  // force) and, in the lift and the lowering, a stop; its swing rules (push, stumble) are the carry's and, with
  // lower_swing_events and lift_swing_events, the lowering's and the lift's.
  const bool swing_stage =
      (stage_ == kReproLower && p_.lower_swing_events) || (stage_ == kReproLift && p_.lift_swing_events);
  if (!scored_stage && !swing_stage) {
    mi.far_end_swinging = false;
    mi.swing_accel = 0;
  }
  if (!encoder && stage_ == kReproCarry && out.phase > 0.02 && out.phase < 0.95 && models_.carry) {
    const auto& m = *models_.carry;
    const Eigen::Vector2d d = m.target.head<2>() - m.start.head<2>();
    const Eigen::Vector2d dir = d.norm() > 0 ? Eigen::Vector2d(d.normalized()) : Eigen::Vector2d::Zero();
    mi.stopped = phase_ ? out.phase_rate < p_.stop_rate
                        : in.xdot.head<2>().norm() < p_.stop_speed && in.force.head<2>().dot(dir) <= -p_.stop_force_n;
  }
  // The controller's own restart after stale inputs, or a late wrench estimate catching up: nothing new is raised
  // while the transient settles.
  if (in.since_restart_s < p_.restart_settle_s && monitor_->event() == kEventNone) {
    mi.ratio = 0;
    mi.stopped = mi.far_end_swinging = false;
    mi.swing_accel = 0;
  }
  const int ev = monitor_->update(mi);
  out.event = ev;
  // A release and the capacity rule it runs into (the swing's peaks on a yielding arm, the overload's descent) are
  // one reaction: the hold stays where the release began (lowered only by the descent), or each hand-over would
  // re-seat it wherever the arm had yielded to (a 5 kg release ratcheted down 7.6 cm over four swings).
  const auto releaseOrCapacity = [](int e) { return e == kEventReleased || e == kEventCapacity; };
  if (ev != last_event_ && !(releaseOrCapacity(ev) && releaseOrCapacity(last_event_))) {
    hold_ = in.x;  // where the reaction begins
    // A stop ramps down from the feed-forward's scale when it began (mid resume ramp after an earlier event).
    stop_from_ = last_event_ == kEventNone ? (resume_ < 1.0 ? minimumJerk(resume_) : 1.0) : 0.0;
  }
  last_event_ = ev;
  const double safe_z = z0_ + p_.safe_height;
  // Descend only without margin: judged by the load at rest (the whole payload in this configuration), not by the
  // measured torque, which a released box's swing drives to the limit at every pass whatever the margin (the
  // measured ratio until the controller has the static one, on the event's first tick).
  const double load_ratio = in.static_torque_ratio >= 0 ? in.static_torque_ratio : in.torque_ratio;
  const auto descend = [&] {
    if (load_ratio < p_.capacity_clear_ratio) return;
    if (hold_.z() > safe_z) hold_.z() = std::max(safe_z, hold_.z() - p_.descent_speed * kControlDt);
  };
  out.wants_static_load = ev == kEventReleased || ev == kEventCapacity;
  // Resume ramp: 0 while an event lasts, then back to 1 over resume_s (minimum jerk, so no velocity step).
  resume_ = ev != kEventNone ? 0.0 : std::min(1.0, resume_ + kControlDt / p_.resume_s);
  // Lift and lowering move the compliant height with the learned force, not a feed-forward velocity: there a stop
  // and a resume blend that force with the hold's (the measured force cancelled, a spring to hold_), so the
  // admittance's input has no step either.
  const bool force_driven = (stage_ == kReproLift || stage_ == kReproLower) && out.compliant[2];
  const double brake_z = force_driven ? -p_.hold_damping * in.xdot.z() : 0.0;
  const auto blendHold = [&](double s) {
    if (!force_driven) return;
    const double hold_f = -in.force.z() + p_.hold_stiffness * (hold_.z() - in.x.z()) + brake_z;
    out.force_offset.z() = s * out.force_offset.z() + (1.0 - s) * hold_f;
  };
  if (ev == kEventNone && resume_ < 1.0) {
    out.xdot_ff *= minimumJerk(resume_);
    blendHold(minimumJerk(resume_));
  }
  switch (ev) {
    case kEventStopped: {
      // The partner stands still: so does the task, within stop_ramp_s (no velocity step).
      const double s = stop_from_ * (1.0 - minimumJerk(std::min(1.0, monitor_->eventTime() / p_.stop_ramp_s)));
      out.xdot_ff.head<2>() *= s;
      blendHold(s);
      break;
    }
    case kEventReleased:
      // The whole load on the robot: hold where the release began (a virtual spring in the admittance, so the
      // reference keeps its velocity: no step), or, without torque margin, descend under control to the safe height.
      // The brake (hold_damping) only while the arm has margin: it damps the measured flange velocity, and at a
      // swing's peaks the arm yields at up to 0.3 m/s against its motors, which the brake turned into up to 480 N of
      // push up the moment the peak passed (a 5 kg release in the lift: the grasp shaken +-2 cm at the swing's
      // rate, dropping 3.0 cm; 2.4 cm without). With margin it stops the lift's climb (1 kg: 1.7 cm on without).
      descend();
      out.compliant = {true, true, true};
      out.xdot_ff.setZero();
      out.force_offset = -in.force + p_.hold_stiffness * (hold_ - in.x);
      if (in.torque_ratio < p_.capacity_clear_ratio) out.force_offset.z() += brake_z;
      break;
    case kEventImpulse:
    case kEventPushing: {
      // Yield to at most force_bound of the push and spring back to where it began: not carried off by it.
      const Eigen::Vector2d f = in.force.head<2>();
      const Eigen::Vector2d fb = f.norm() > p_.force_bound ? Eigen::Vector2d(f * (p_.force_bound / f.norm())) : f;
      out.compliant[0] = out.compliant[1] = true;
      out.xdot_ff.head<2>().setZero();
      out.force_offset.head<2>() = -f + fb + p_.return_stiffness * (hold_.head<2>() - in.x.head<2>());
      break;
    }
    case kEventCapacity:
      // The arm is at its torque limit: without margin at rest the slowest controlled descent, horizontal motion
      // held; a dynamic peak within the margin (a swing's pass) is yielded to (the controller's anti-windup) and the
      // hold kept.
      descend();
      out.compliant = {true, true, true};
      out.xdot_ff.setZero();
      out.force_offset = -in.force + p_.hold_stiffness * (hold_ - in.x);  // at the limit: no brake (above)
      break;
    default:
      break;
  }
  // Following the partner's lowering (no event: their pace, not an anomaly): once the robot's end is lower_lead_m
  // below the partner's, the learned force blends into a hold over lower_lead_ramp_m, and back as they come down.
  double lead = 1.0;
  if (ev == kEventNone && stage_ == kReproLower && force_driven && tilt_valid_ && p_.lower_lead_m > 0)
    lead = 1.0 - std::clamp((tilt_ - p_.lower_lead_m) / p_.lower_lead_ramp_m, 0.0, 1.0);
  if (lead < 1.0) {
    if (!waiting_) wait_z_ = in.x.z();
    waiting_ = true;
    const double hold_f = -in.force.z() + p_.hold_stiffness * (wait_z_ - in.x.z()) + brake_z;
    out.force_offset.z() = lead * out.force_offset.z() + (1.0 - lead) * hold_f;
  } else {
    waiting_ = false;
  }
}

}  // namespace cocarry

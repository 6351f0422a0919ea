#include "cocarry/control/whole_body_controller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "cocarry/util/parse.hpp"

namespace cocarry {

const char* toString(StopReason r) {
  switch (r) {
    case StopReason::None:
      return "none";
    case StopReason::StaleState:
      return "stale_state";
    case StopReason::StaleWrench:
      return "stale_wrench";
    case StopReason::TorqueSaturation:
      return "torque_saturation";
    case StopReason::JointLimit:
      return "joint_limit";
    case StopReason::NonFinite:
      return "nonfinite_input";
    case StopReason::NoPolicy:
      return "no_policy";
    case StopReason::PlantHolding:
      return "plant_holding";
  }
  return "unknown";
}

const char* toString(ControlMode m) {
  return modeName(m);
}

namespace {
void requirePositive(double v, const char* name) {
  if (!(v > 0) || !std::isfinite(v))
    throw InputError(std::string("controller ") + name + " must be positive, got " + std::to_string(v));
}
void requireNonNegative(double v, const char* name) {
  if (!(v >= 0) || !std::isfinite(v))
    throw InputError(std::string("controller ") + name + " must be >= 0, got " + std::to_string(v));
}
}  // namespace

void ControllerParams::validate() const {
  requirePositive(dt, "dt");
  admittance.validate();
  if (admittance.dt != dt)
    throw InputError("admittance.dt (" + std::to_string(admittance.dt) + " s) must equal the loop period dt (" +
                     std::to_string(dt) + " s)");
  requireNonNegative(k_x, "k_x");
  requireNonNegative(k_o, "k_o");
  for (int i = 0; i < kNumInputs; ++i) requirePositive(w[i], "w (pseudoinverse weight)");
  requireNonNegative(k_n, "k_n");
  requirePositive(velocity_fraction, "velocity_fraction");
  if (velocity_fraction > 1) throw InputError("controller velocity_fraction must be <= 1");
  requireNonNegative(joint_limit_margin, "joint_limit_margin");
  requirePositive(joint_limit_gain, "joint_limit_gain");
  requireNonNegative(joint_limit_avoid_speed, "joint_limit_avoid_speed");
  requirePositive(joint_limit_avoid_zone, "joint_limit_avoid_zone");
  requireNonNegative(joint_limit_tolerance, "joint_limit_tolerance");
  requirePositive(max_arm_accel, "max_arm_accel");
  requirePositive(max_wheel_accel, "max_wheel_accel");
  requirePositive(stop_accel_factor, "stop_accel_factor");
  requirePositive(max_ee_speed, "max_ee_speed");
  requirePositive(max_tracking_error, "max_tracking_error");
  requirePositive(saturated_tracking_error, "saturated_tracking_error");
  requirePositive(saturated_joint_margin, "saturated_joint_margin");
  requirePositive(stale_state_s, "stale_state_s");
  requirePositive(stale_wrench_s, "stale_wrench_s");
  requireNonNegative(monitor_settle_wrench_lag_s, "monitor_settle_wrench_lag_s");
  requireNonNegative(monitor_settle_tick_gap_s, "monitor_settle_tick_gap_s");
  requirePositive(saturation_ratio, "saturation_ratio");
  saturation.validate();
  requirePositive(payload_filter_s, "payload_filter_s");
  requirePositive(descent_speed, "descent_speed");
  requirePositive(descent_settle_speed, "descent_settle_speed");
  requirePositive(descent_clear_ratio, "descent_clear_ratio");
  if (descent_clear_ratio >= saturation_ratio)
    throw InputError("controller descent_clear_ratio must be below saturation_ratio");
  requireNonNegative(descent_max_payload, "descent_max_payload");
  requirePositive(capability.alpha, "capability alpha");
  requirePositive(pinv.epsilon, "pinv epsilon");
  requireNonNegative(pinv.lambda_max, "pinv lambda_max");
}

WholeBodyController::WholeBodyController(const WmmKinematics& kin, const ControllerParams& p)
    : kin_(kin),
      p_(p),
      capability_(kin.arm(), p.capability),
      admittance_(p.admittance),
      saturation_(p.saturation, p.dt),
      payload_filter_(p.payload_filter_s, p.dt) {
  p_.validate();
  const RobotModel& m = kin_.model();
  for (int i = 0; i < kNumWheels; ++i) vmax_[i] = m.wheels.velocity_limit * p_.velocity_fraction;
  for (int i = 0; i < kNumArmJoints; ++i) vmax_[kNumWheels + i] = m.joints[i].velocity_limit * p_.velocity_fraction;
}

void WholeBodyController::setMode(ControlMode m) {
  if (mode_ == ControlMode::SafeStop && m != ControlMode::SafeStop) return;  // leave only through resetSafeStop
  if (m == ControlMode::SafeStop && mode_ != ControlMode::SafeStop) latched_reason_ = StopReason::None;
  if (m != mode_) {
    need_seed_ = true;
    policy_started_ = false;
    policy_t_ = 0;
  }
  mode_ = m;
}

bool WholeBodyController::requestMode(ControlMode m) {
  if (mode_ == ControlMode::SafeStop && m != ControlMode::SafeStop) {
    if (m != ControlMode::Idle) return false;
    resetSafeStop(ControlMode::Idle);
    return true;
  }
  setMode(m);
  return true;
}

void WholeBodyController::resetSafeStop(ControlMode m) {
  mode_ = m;
  policy_started_ = false;
  policy_t_ = 0;
  latched_reason_ = StopReason::None;
  latched_joint_ = -1;
  need_seed_ = true;
}

void WholeBodyController::setTrackTarget(const Eigen::Vector3d& x, double speed) {
  track_target_ = x;
  track_speed_ = speed;
}

void WholeBodyController::seed(const RobotStateData& s) {
  kin_.compute(s.pose, s.qArm(), ws_);
  x_ref_ = ws_.flange_world.translation();
  r_ref_ = ws_.flange_world.linear();
  admittance_.reset();
  need_seed_ = false;
}

Vector11d WholeBodyController::rateLimited(const Vector11d& target, double accel_factor) const {
  // The change is scaled as a whole, so the command keeps the structure of the solution (no wheel fighting).
  double scale = 1.0;
  for (int i = 0; i < kNumInputs; ++i) {
    const double a = accel_factor * (i < kNumWheels ? p_.max_wheel_accel : p_.max_arm_accel) * p_.dt;
    const double dv = std::abs(target[i] - v_prev_[i]);
    if (dv > a) scale = std::min(scale, a / dv);
  }
  return v_prev_ + scale * (target - v_prev_);
}

void WholeBodyController::zero(StopReason r, int joint) {
  // Stop at stop_accel_factor times the normal rate limit: a velocity step would be an unbounded deceleration of the
  // platform and the object (inertial torques at the joints: in simulation a step stop saturated joint 2).
  out_.v = rateLimited(Vector11d::Zero(), p_.stop_accel_factor);
  v_prev_ = out_.v;
  out_.reason = r;
  out_.reason_joint = joint;
}

void WholeBodyController::inputBounds(const RobotStateData& s, Vector11d& lo, Vector11d& hi) const {
  lo = -vmax_;
  hi = vmax_;
  const RobotModel& m = kin_.model();
  for (int i = 0; i < kNumArmJoints; ++i) {
    const ArmJoint& j = m.joints[i];
    if (j.continuous) continue;
    const double q = s.q[kNumWheels + i];
    const double up = p_.joint_limit_gain * (j.upper - p_.joint_limit_margin - q);
    const double dn = p_.joint_limit_gain * (j.lower + p_.joint_limit_margin - q);
    hi[kNumWheels + i] = std::min(hi[kNumWheels + i], std::max(0.0, up));
    lo[kNumWheels + i] = std::max(lo[kNumWheels + i], std::min(0.0, dn));
  }
}

double WholeBodyController::maxScale(const Vector11d& base, const Vector11d& dir, const Vector11d& lo,
                                     const Vector11d& hi) {
  double s = 1.0;
  for (int i = 0; i < kNumInputs; ++i) {
    if (dir[i] > 1e-12)
      s = std::min(s, (hi[i] - base[i]) / dir[i]);
    else if (dir[i] < -1e-12)
      s = std::min(s, (lo[i] - base[i]) / dir[i]);
  }
  return std::clamp(s, 0.0, 1.0);
}

const ControllerOutput& WholeBodyController::tick(const ControllerInput& in) {
  out_.mode = mode_;
  out_.reason = StopReason::None;
  out_.reason_joint = -1;
  if (!safeToMove(in)) return out_;
  Eigen::Vector3d xdot_d;
  if (!referenceVelocity(in, xdot_d)) return out_;
  const Vector6d xr = taskVelocity(xdot_d);
  const Vector11d vn = nullSpaceVelocity(in.state);
  const Vector11d v = solveWithLimits(in.state, xr, vn);
  // Command rate limit: no step in commanded velocity (also when resuming).
  v_prev_ = rateLimited(v, 1.0);
  out_.v = v_prev_;
  return out_;
}

bool WholeBodyController::safeToMove(const ControllerInput& in) {
  const RobotStateData& s = in.state;
  if (!s.q.allFinite() || !s.qd.allFinite() || !s.tau_measured.allFinite() || !std::isfinite(s.pose.x) ||
      !std::isfinite(s.pose.y) || !std::isfinite(s.pose.yaw)) {
    zero(StopReason::NonFinite);
    return false;
  }
  kin_.compute(s.pose, s.qArm(), ws_);
  out_.x = ws_.flange_world.translation();
  out_.xdot = ws_.jacobian.topRows<3>() * s.qd;

  if (in.wrench_valid && in.wrench.allFinite()) {
    last_payload_kg_ = std::clamp(-in.wrench.z() / kGravity, 0.0, p_.descent_max_payload);
    payload_filter_.update(last_payload_kg_);
  }
  judgeSaturation(in);
  if (latchSafeStop(s)) {
    if (latched_reason_ == StopReason::TorqueSaturation && p_.saturation_descent) {
      descent_done_ = false;
      descent_payload_kg_ = last_payload_kg_;
      if (!descend(in)) zero(latched_reason_, latched_joint_);
    }
    return false;
  }
  if (mode_ == ControlMode::SafeStop) {
    if (!(latched_reason_ == StopReason::TorqueSaturation && p_.saturation_descent && descend(in)))
      zero(latched_reason_, latched_joint_);
    return false;
  }
  if (mode_ == ControlMode::Idle) {
    zero(StopReason::None);
    need_seed_ = true;
    return false;
  }
  // A holding plant stands still under its own position hold, whatever we last commanded: the command that ends the
  // hold must start from rest, so the rate limiter is set to zero (not ramped: the robot is not moving at our last
  // command) and the references are re-seeded once the plant moves again. Ticked normally, each holding state would
  // ramp the command up by one rate-limit step while the flange stands still and the reference runs ahead, so the
  // backlog of holding states queued during a stall would wind the command up into a jump when the plant takes it.
  if (s.holding) {
    v_prev_.setZero();
    out_.v.setZero();
    out_.reason = StopReason::PlantHolding;
    stale_ = true;
    return false;
  }
  return inputsFresh(in);
}

bool WholeBodyController::descend(const ControllerInput& in) {
  const RobotStateData& s = in.state;
  double worst = 0;
  std::array<bool, kNumArmJoints> at_limit{};  // at its torque limit: the fall goes on
  for (int i = 0; i < kNumArmJoints; ++i) {
    if (!(s.tau_limit[i] > 0)) continue;
    const double r = std::abs(s.tau_measured[i]) / s.tau_limit[i];
    worst = std::max(worst, r);
    at_limit[i] = s.saturated[i] || r >= p_.saturation_ratio;
  }
  if (worst >= p_.saturation_ratio) descent_done_ = false;  // saturated again while holding: descend again
  if (worst < p_.descent_clear_ratio) descent_done_ = true;
  if (descent_done_) return false;
  // Cost c(q) = sum_i (tau_i(q) / limit_i)^4: the fourth power weighs the saturated joints most; the gradient by
  // central differences (7 x 2 gravity passes, only while the stop lasts).
  GravityOptions go;
  go.include_tool = true;
  go.payload_kg = descent_payload_kg_;
  const auto cost = [&](const Vector7d& q) {
    const Vector7d tau = kin_.arm().gravityTorques(q, go);
    double c = 0;
    for (int i = 0; i < kNumArmJoints; ++i) {
      const double lim = s.tau_limit[i] > 0 ? s.tau_limit[i] : kin_.model().joints[i].effort_limit;
      const double r = tau[i] / lim;
      c += r * r * r * r;
    }
    return c;
  };
  const Vector7d q0 = s.qArm();
  Vector7d grad;
  constexpr double kEps = 1e-5;  // [rad]: central differences, error O(eps^2) of a smooth cost
  for (int i = 0; i < kNumArmJoints; ++i) {
    Vector7d qp = q0, qm = q0;
    qp[i] += kEps;
    qm[i] -= kEps;
    grad[i] = (cost(qp) - cost(qm)) / (2 * kEps);
  }
  // The saturated joints keep their part of the direction: a motor at its limit does not follow it, but whenever
  // it comes off the limit for a moment (tau2 flickers to 35-39 N m in the fold) it helps. Leaving them out was
  // measured worse (faults.saturation: sink 191 mm against 148 mm; RELIABILITY.md "Torque saturation").
  const bool any_at_limit = std::any_of(at_limit.begin(), at_limit.end(), [](bool b) { return b; });
  const Vector7d dir = -grad;
  // Fast while a joint is at its limit (the fall lasts until the fold has shortened the lever enough: the faster the
  // fold, the shorter the fall), then at descent_settle_speed down to the clear ratio.
  const double bound = any_at_limit ? p_.descent_speed : std::min(p_.descent_speed, p_.descent_settle_speed);
  Vector11d target = Vector11d::Zero();
  if (dir.norm() > 1e-12) {
    target.tail<kNumArmJoints>() = dir.normalized();
    // As fast as the joint bounds and the flange speed bound allow, along that direction.
    Vector11d lo, hi;
    inputBounds(s, lo, hi);
    for (int i = 0; i < kNumWheels; ++i) lo[i] = hi[i] = 0;
    double scale = 1e9;
    for (int i = kNumWheels; i < kNumInputs; ++i) {
      const double d = target[i];
      if (d > 1e-12) scale = std::min(scale, hi[i] / d);
      if (d < -1e-12) scale = std::min(scale, lo[i] / d);
    }
    const double ee = (ws_.jacobian.topRows<3>() * target).norm();
    if (ee > 1e-12) scale = std::min(scale, bound / ee);
    target *= std::max(0.0, scale);
  }
  out_.v = rateLimited(target, 1.0);
  // The last command was bounded with the last state's Jacobian: bound the ramped one with this one's (a scale-down
  // is a deceleration, within the rate limit). With descent_speed: a drop of the bound to the settle speed is
  // ramped by the rate limit, not stepped.
  const double ee_cmd = (ws_.jacobian.topRows<3>() * out_.v).norm();
  if (ee_cmd > p_.descent_speed) out_.v *= p_.descent_speed / ee_cmd;
  v_prev_ = out_.v;
  out_.reason = StopReason::TorqueSaturation;
  out_.reason_joint = latched_joint_;
  return true;
}

void WholeBodyController::judgeSaturation(const ControllerInput& in) {
  // Judged while moving only: in IDLE and SAFE_STOP nothing is commanded that a saturation could interrupt (the
  // descent has its own test on the torques), and the next motion starts a new episode.
  out_.saturation = SaturationVerdict{};
  at_torque_limit_.fill(false);
  if (mode_ == ControlMode::Idle || mode_ == ControlMode::SafeStop) {
    saturation_.reset();
    return;
  }
  const RobotStateData& s = in.state;
  SaturationInput si;
  bool any = false;
  for (int i = 0; i < kNumArmJoints; ++i) {
    si.saturated[i] = s.saturated[i] || std::abs(s.tau_measured[i]) >= p_.saturation_ratio * s.tau_limit[i];
    any = any || si.saturated[i];
    at_torque_limit_[i] = si.saturated[i];
  }
  si.tau = s.tau_measured;
  // The command the plant is tracking is the last one sent (this state answers it).
  si.lag = v_prev_.tail<kNumArmJoints>() - s.qd.tail<kNumArmJoints>();
  // Without a payload estimate yet (no valid wrench so far) the static load is unknown: taken as beyond every limit,
  // so a saturation then is sustained (the stop as before the distinction; a wrench estimate is what tells a peak).
  si.static_ratio = Vector7d::Constant(std::numeric_limits<double>::infinity());
  if (any && payload_filter_.seeded()) {
    // The load at rest in this configuration: the arm's and the tool's gravity and the low-passed payload (one
    // gravity pass, only while a joint is saturated).
    GravityOptions go;
    go.include_tool = true;
    go.payload_kg = payload_filter_.value();
    const Vector7d tau = kin_.arm().gravityTorques(ws_.arm, go);
    for (int i = 0; i < kNumArmJoints; ++i) {
      const double lim = s.tau_limit[i] > 0 ? s.tau_limit[i] : kin_.model().joints[i].effort_limit;
      si.static_ratio[i] = std::abs(tau[i]) / lim;
    }
  }
  out_.saturation = saturation_.update(si);
}

bool WholeBodyController::latchSafeStop(const RobotStateData& s) {
  // Latched conditions first: a sustained torque saturation and joint limits end in a safe stop.
  if (mode_ == ControlMode::Idle || mode_ == ControlMode::SafeStop) return false;
  StopReason r = StopReason::None;
  int joint = -1;
  if (p_.stop_on_saturation && out_.saturation.kind == SaturationKind::Sustained) {
    r = StopReason::TorqueSaturation;
    joint = out_.saturation.joint;
  }
  for (int i = 0; i < kNumArmJoints && r == StopReason::None; ++i) {
    const ArmJoint& j = kin_.model().joints[i];
    const double q = s.q[kNumWheels + i];
    if (!j.continuous && (q > j.upper + p_.joint_limit_tolerance || q < j.lower - p_.joint_limit_tolerance)) {
      r = StopReason::JointLimit;
      joint = i;
    }
  }
  if (r == StopReason::None) return false;
  mode_ = ControlMode::SafeStop;
  latched_reason_ = r;
  latched_joint_ = joint;
  if (!(r == StopReason::TorqueSaturation && p_.saturation_descent)) zero(r, joint);  // else the caller descends
  out_.mode = mode_;
  return true;
}

bool WholeBodyController::inputsFresh(const ControllerInput& in) {
  // Stale inputs: zero now, and re-seed from the measured state when they are fresh again.
  const RobotStateData& s = in.state;
  const bool wrench_needed = mode_ == ControlMode::Admittance || mode_ == ControlMode::Reproduce;
  const bool gap = last_tick_utime_ > 0 && (s.utime - last_tick_utime_) * 1e-6 > p_.dt + p_.monitor_settle_tick_gap_s;
  last_tick_utime_ = s.utime;
  if (in.state_age_s > p_.stale_state_s) {
    zero(StopReason::StaleState);
    stale_ = true;
    return false;
  }
  const double wrench_lag_s = (s.utime - in.wrench_utime) * 1e-6;
  if (wrench_needed && (!in.wrench_valid || !in.wrench.allFinite() || in.wrench_age_s > p_.stale_wrench_s ||
                        wrench_lag_s > p_.stale_wrench_s)) {
    zero(StopReason::StaleWrench);
    stale_ = true;
    return false;
  }
  if (stale_) {
    stale_ = false;
    need_seed_ = true;
    since_restart_s_ = 0;
  }
  if (wrench_needed && (wrench_lag_s > p_.monitor_settle_wrench_lag_s || gap)) since_restart_s_ = 0;
  return true;
}

bool WholeBodyController::referenceVelocity(const ControllerInput& in, Eigen::Vector3d& xdot_d) {
  if (need_seed_) {
    seed(in.state);
    // The policy starts once per entry into the mode (or per new policy); a re-seed after stale inputs only
    // re-latches the references, it does not restart the task.
    if (mode_ == ControlMode::Reproduce && policy_ && !policy_started_) {
      policy_->start(PolicyInput{policy_t_, out_.x, out_.xdot, in.wrench.head<3>()});
      policy_started_ = true;
    }
  }
  xdot_d.setZero();
  const Eigen::Vector3d f_meas = in.wrench.head<3>();
  switch (mode_) {
    case ControlMode::Admittance: {
      xdot_d = admittance_.step(f_meas);
      break;
    }
    case ControlMode::Track: {
      const Eigen::Vector3d d = track_target_ - x_ref_;
      const double step = track_speed_ * p_.dt;
      if (d.norm() > std::max(step, p_.track_tolerance))
        xdot_d = d.normalized() * track_speed_;
      else
        x_ref_ = track_target_;
      break;
    }
    case ControlMode::Reconfigure:
      break;
    case ControlMode::Reproduce: {
      if (!policy_) {
        zero(StopReason::NoPolicy);
        need_seed_ = true;  // start the policy from the measured state once it arrives
        return false;
      }
      double torque_ratio = 0;
      for (int i = 0; i < kNumArmJoints; ++i)
        if (in.state.tau_limit[i] > 0)
          torque_ratio = std::max(torque_ratio, std::abs(in.state.tau_measured[i]) / in.state.tau_limit[i]);
      PolicyInput pin{policy_t_, out_.x, out_.xdot, f_meas, torque_ratio};
      pin.since_restart_s = since_restart_s_;
      if (out_.policy.wants_static_load && payload_filter_.seeded()) {
        GravityOptions go;
        go.include_tool = true;
        go.payload_kg = payload_filter_.value();
        const Vector7d tau = kin_.arm().gravityTorques(ws_.arm, go);
        pin.static_torque_ratio = 0;
        for (int i = 0; i < kNumArmJoints; ++i) {
          const double lim = in.state.tau_limit[i] > 0 ? in.state.tau_limit[i] : kin_.model().joints[i].effort_limit;
          pin.static_torque_ratio = std::max(pin.static_torque_ratio, std::abs(tau[i]) / lim);
        }
      }
      if (in.state.pivot_encoder_valid && in.state.pivot_encoder.allFinite()) {
        // The encoder reads the axis in the tool frame: turned into the task frame by the tool's rotation.
        const double az = in.state.pivot_encoder.x(), el = in.state.pivot_encoder.y();
        const Eigen::Matrix3d flange_to_tool =
            (kin_.model().last_link_to_flange.inverse() * kin_.model().last_link_to_tool).linear();
        pin.object_axis = ws_.flange_world.linear() * flange_to_tool *
                          Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
        pin.object_axis_valid = true;
      }
      out_.policy = policy_->update(pin);
      policy_t_ += p_.dt;
      since_restart_s_ += p_.dt;
      Eigen::Vector3d f = Eigen::Vector3d::Zero();
      for (int a = 0; a < 3; ++a)
        if (out_.policy.compliant[a]) f[a] = f_meas[a] + out_.policy.force_offset[a];
      const Eigen::Vector3d v_adm = admittance_.step(f);
      for (int a = 0; a < 3; ++a) {
        if (!out_.policy.compliant[a]) admittance_.resetAxis(a);
        xdot_d[a] = (out_.policy.compliant[a] ? v_adm[a] : 0.0) + out_.policy.xdot_ff[a];
      }
      break;
    }
    default:
      break;
  }
  return true;
}

Vector6d WholeBodyController::taskVelocity(Eigen::Vector3d xdot_d) {
  // Reference speed limit, then integrate the reference; it never leads the flange by more than the bound.
  if (xdot_d.norm() > p_.max_ee_speed) xdot_d *= p_.max_ee_speed / xdot_d.norm();
  x_ref_ += xdot_d * p_.dt;
  const Eigen::Vector3d lead = x_ref_ - out_.x;
  const double max_lead =
      out_.saturation.kind == SaturationKind::None ? p_.max_tracking_error : p_.saturated_tracking_error;
  if (lead.norm() > max_lead) x_ref_ = out_.x + lead * (max_lead / lead.norm());
  out_.x_ref = x_ref_;

  // Eq. (3) for position, P on the orientation error.
  Vector6d xr;
  xr.head<3>() = xdot_d + p_.k_x * (x_ref_ - out_.x);
  const Eigen::AngleAxisd err(r_ref_ * ws_.flange_world.linear().transpose());
  xr.tail<3>() = p_.k_o * err.angle() * err.axis();
  return xr;
}

Vector11d WholeBodyController::nullSpaceVelocity(const RobotStateData& s) {
  // Gradient ascent of sigma, arm joints only: the wheels get no null-space command.
  Vector11d vn = Vector11d::Zero();
  if (p_.nullspace && p_.k_n > 0) {
    // ws_ holds the forward pass of this state (safeToMove, or seed after it): the gradient needs no FK of its own.
    vn.tail<kNumArmJoints>() = p_.k_n * capability_.gradient(ws_.arm, &out_.capability);
  } else {
    out_.capability = capability_.evaluate(ws_.arm);
  }
  if (p_.nullspace && p_.joint_limit_avoid_speed > 0) {
    const RobotModel& m = kin_.model();
    for (int i = 0; i < kNumArmJoints; ++i) {
      const ArmJoint& j = m.joints[i];
      if (j.continuous) continue;
      const double q = s.q[kNumWheels + i];
      const double du = (j.upper - p_.joint_limit_margin) - q, dl = q - (j.lower + p_.joint_limit_margin);
      const auto push = [&](double d) {
        return p_.joint_limit_avoid_speed * std::clamp(1.0 - d / p_.joint_limit_avoid_zone, 0.0, 1.0);
      };
      vn[kNumWheels + i] += push(dl) - push(du);
    }
  }
  return vn;
}

namespace {
bool inside(const Vector11d& v, const Vector11d& lo, const Vector11d& hi) {
  return !(v.array() > hi.array() + 1e-12).any() && !(v.array() < lo.array() - 1e-12).any();
}
/// The input furthest outside its bounds in v among those not in `skip`, or -1.
int worstOutside(const Vector11d& v, const Vector11d& lo, const Vector11d& hi,
                 const std::array<bool, kNumInputs>& skip) {
  int worst = -1;
  double worst_excess = 1e-12;
  for (int i = 0; i < kNumInputs; ++i) {
    if (skip[i]) continue;
    const double excess = std::max(v[i] - hi[i], lo[i] - v[i]);
    if (excess > worst_excess) {
      worst_excess = excess;
      worst = i;
    }
  }
  return worst;
}
/// (I - J# J) v_N over the inputs not in `out` (their columns zeroed in j, their v_N ignored), jp = J#.
Vector11d project(const Matrix6x11d& j, const Eigen::Matrix<double, 11, 6>& jp, const Vector11d& vn,
                  const std::array<bool, kNumInputs>& out) {
  Vector11d vn_free = vn;
  for (int i = 0; i < kNumInputs; ++i)
    if (out[i]) vn_free[i] = 0;
  return vn_free - jp * (j * vn_free);  // without forming the projector
}
}  // namespace

Vector11d WholeBodyController::solveWithLimits(const RobotStateData& s, const Vector6d& xr, const Vector11d& vn) {
  // Limits by saturation in the null space: solve; if an input leaves its bounds, pin it at the bound, take its
  // column out of J and solve again for the rest (so the task is still met exactly when it can be). Only when that
  // fails is the task scaled, as a whole, which keeps its direction; the null-space part is scaled first.
  // ControllerParams::null_space_exclude changes what the null-space motion may pin (see there).
  Vector11d lo, hi;
  inputBounds(s, lo, hi);
  for (int i = 0; i < kNumArmJoints; ++i) {
    if (!at_torque_limit_[i]) continue;
    const int k = kNumWheels + i;
    const double tau = s.tau_measured[i];
    if (tau > 0)
      hi[k] = std::min(hi[k], std::max(lo[k], s.qd[k] + p_.saturated_joint_margin));
    else if (tau < 0)
      lo[k] = std::max(lo[k], std::min(hi[k], s.qd[k] - p_.saturated_joint_margin));
  }
  Matrix6x11d j = ws_.jacobian;
  Eigen::Matrix<double, 11, 6> jp;
  out_.sigma_min = weightedPinv<6, 11>(j, p_.w, p_.pinv, jp).sigma_min;
  const Vector11d v_task_free = jp * xr;
  std::array<bool, kNumInputs> is_pinned{};
  Vector11d v_null = project(j, jp, vn, is_pinned);
  // The sum inside the bounds meets the task exactly, whatever the task part alone would do: a null-space motion
  // away from a bound (joint-limit avoidance, or grad sigma) can be what keeps a joint inside it. Judging the task
  // part alone then scaled the task to zero at the bound, and the flange froze 3.7 cm above its placing height.
  if (inside(v_task_free + v_null, lo, hi)) {
    out_.task_scale = 1.0;
    out_.null_scale = 1.0;
    out_.pinned = 0;
    return v_task_free + v_null;
  }
  // Pin the input furthest out (of the task's solution alone with null_space_exclude, else of the sum) at its bound
  // and solve again without it, until none is out.
  Vector11d pinned = Vector11d::Zero();
  Vector11d v_task = v_task_free;
  for (int iter = 0; iter < kNumInputs; ++iter) {
    const Vector11d v_try = p_.null_space_exclude ? v_task : Vector11d(v_task + v_null);
    const int worst = worstOutside(v_try, lo, hi, is_pinned);
    if (worst < 0) break;
    is_pinned[worst] = true;
    pinned[worst] = std::clamp(v_try[worst], lo[worst], hi[worst]);
    j.col(worst).setZero();
    weightedPinv<6, 11>(j, p_.w, p_.pinv, jp);
    v_task = pinned + jp * (xr - ws_.jacobian * pinned);
    v_null = project(j, jp, vn, is_pinned);
  }
  out_.pinned = static_cast<int>(std::count(is_pinned.begin(), is_pinned.end(), true));
  // More inputs pinned than the task's redundancy leaves: the pinned solution no longer meets the task and bends it
  // (a blocked flange on a fast track was turned into a rotation nobody asked for). Then the unpinned solution,
  // scaled as a whole below, is the one that keeps the task's direction.
  if ((ws_.jacobian * v_task - xr).norm() >
      (ws_.jacobian * v_task_free - xr).norm() + 1e-9 * std::max(1.0, xr.norm())) {
    v_task = v_task_free;
    v_null.setZero();
  }
  if (inside(v_task + v_null, lo, hi)) {
    out_.task_scale = 1.0;
    out_.null_scale = 1.0;
    return v_task + v_null;
  }
  if (!inside(v_task, lo, hi)) {
    const double ts = maxScale(Vector11d::Zero(), v_task, lo, hi);
    out_.task_scale = ts;
    out_.null_scale = 0.0;
    return ts * v_task;
  }
  out_.task_scale = 1.0;
  if (p_.null_space_exclude) {
    // The null-space motion among the inputs the task left free: each it would take out is left out of it.
    std::array<bool, kNumInputs> out_of_null = is_pinned;
    const double leak = (ws_.jacobian * v_null).norm();  // the damped pinv's, near a singularity
    for (int iter = 0; iter < kNumInputs; ++iter) {
      const int worst = worstOutside(v_task + v_null, lo, hi, out_of_null);
      if (worst < 0) break;
      out_of_null[worst] = true;
      j.col(worst).setZero();
      weightedPinv<6, 11>(j, p_.w, p_.pinv, jp);
      const Vector11d v = project(j, jp, vn, out_of_null);
      // Too few inputs left to move without moving the flange: the last motion that did not, scaled below.
      if ((ws_.jacobian * v).norm() > leak + 1e-9 * std::max(1.0, v.norm())) break;
      v_null = v;
    }
  }
  const double ns = maxScale(v_task, v_null, lo, hi);
  out_.null_scale = ns;
  return v_task + ns * v_null;
}

}  // namespace cocarry

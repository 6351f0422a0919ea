#include "cocarry/control/goal_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "cocarry/util/error.hpp"

namespace cocarry {

void GoalTrackerOptions::validate() const {
  const auto need = [](bool ok, const char* what) {
    if (!ok) throw InputError(std::string("goal tracker: ") + what);
  };
  need(std::isfinite(stale_s) && stale_s > 0, "stale_s must be > 0");
  need(std::isfinite(lost_s) && lost_s >= stale_s, "lost_s must be >= stale_s");
  need(std::isfinite(tau_s) && tau_s > 0, "tau_s must be > 0");
  need(std::isfinite(max_base_travel_m) && max_base_travel_m > 0, "max_base_travel_m must be > 0");
  need(std::isfinite(max_height_offset_m) && max_height_offset_m >= 0, "max_height_offset_m must be >= 0");
  need(std::isfinite(max_payload_kg) && max_payload_kg >= 0, "max_payload_kg must be >= 0");
  need(std::isfinite(max_torque_ratio) && max_torque_ratio > 0, "max_torque_ratio must be > 0");
  need(payload_share > 0 && payload_share <= 1, "payload_share must be in (0, 1]");
  for (const auto& c : obstacles) need(c.centre.allFinite() && std::isfinite(c.radius) && c.radius > 0, "obstacle");
}

CircleObstacle parseObstacle(const std::string& text) {
  std::stringstream ss(text);
  double v[3];
  char sep = 0;
  if (!(ss >> v[0] >> sep) || sep != ',' || !(ss >> v[1] >> sep) || sep != ',' || !(ss >> v[2]) || !ss.eof() ||
      !std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]) || !(v[2] > 0))
    throw InputError("obstacle '" + text + "': expected x,y,r in metres with r > 0");
  return CircleObstacle{Eigen::Vector2d(v[0], v[1]), v[2]};
}

const char* goalFreshnessName(GoalFreshness f) {
  switch (f) {
    case GoalFreshness::kNone:
      return "none";
    case GoalFreshness::kFresh:
      return "fresh";
    case GoalFreshness::kStale:
      return "stale";
    case GoalFreshness::kLost:
      return "lost";
  }
  return "?";
}

HoldTorque holdTorqueAtHeight(const ArmKinematics& arm, const Vector7d& q0, double load_kg, double dz, double damping) {
  if (!(load_kg >= 0) || !std::isfinite(dz) || !q0.allFinite())
    throw InputError("holdTorqueAtHeight: load_kg must be >= 0, dz and q finite");
  constexpr double kMaxStep = 0.02;  // [m]: the first-order step's error is second order in it
  const int steps = std::max(1, static_cast<int>(std::ceil(std::abs(dz) / kMaxStep)));
  Vector7d q = q0;
  const double z0 = arm.flangePose(q0).translation().z();
  for (int k = 1; k <= steps; ++k) {
    for (int it = 0; it < 3; ++it) {  // Newton on the height, the horizontal position held
      Eigen::Isometry3d f;
      Matrix6x7d j;
      arm.flangePoseAndJacobian(q, f, j);
      const Eigen::Vector3d err(0.0, 0.0, z0 + dz * k / steps - f.translation().z());
      const Eigen::Matrix<double, 3, 7> jv = j.topRows<3>();
      const Eigen::Matrix3d a = jv * jv.transpose() + damping * damping * Eigen::Matrix3d::Identity();
      q += jv.transpose() * a.ldlt().solve(err);
    }
  }
  GravityOptions g;
  g.include_tool = true;
  g.payload_kg = load_kg;
  const Vector7d tau = arm.gravityTorques(q, g);
  const Vector7d lim = arm.model().effortLimits();
  HoldTorque h;
  for (int i = 0; i < kNumArmJoints; ++i) {
    const double r = lim[i] > 0 ? std::abs(tau[i]) / lim[i] : 0.0;
    if (r > h.ratio) h = HoldTorque{r, i};
  }
  return h;
}

std::string goalRefusal(const Eigen::Vector3d& start, const Eigen::Vector3d& goal, const GoalLoad& load,
                        const GoalTrackerOptions& o, GoalRefusalKind* kind) {
  const auto refuse = [&](GoalRefusalKind k, std::string why) {
    if (kind) *kind = k;
    return why;
  };
  if (kind) *kind = GoalRefusalKind::kNone;
  std::ostringstream why;
  why.precision(3);
  if (!goal.allFinite()) return refuse(GoalRefusalKind::kNotFinite, "goal not finite");
  const Eigen::Vector2d s = start.head<2>(), g = goal.head<2>();
  const double travel = (g - s).norm();
  if (travel > o.max_base_travel_m) {
    why << "goal beyond the base's travel: " << travel << " m from the start > " << o.max_base_travel_m << " m";
    return refuse(GoalRefusalKind::kTravel, why.str());
  }
  const double dz = goal.z() - start.z();
  if (std::abs(dz) > o.max_height_offset_m) {
    why << "placing height beyond the arm's range: " << dz << " m from the start height, limit +-"
        << o.max_height_offset_m << " m";
    return refuse(GoalRefusalKind::kHeight, why.str());
  }
  if (load.payload_kg > o.max_payload_kg) {
    why << "payload " << load.payload_kg << " kg beyond the system's limit " << o.max_payload_kg << " kg";
    return refuse(GoalRefusalKind::kPayload, why.str());
  }
  if (load.hold) {
    const HoldTorque h = load.hold(dz);
    if (h.ratio > o.max_torque_ratio) {
      why << "payload beyond the arm's capability at the placing height: holding it needs " << 100 * h.ratio
          << " % of joint " << h.joint + 1 << "'s torque limit > " << 100 * o.max_torque_ratio << " %";
      return refuse(GoalRefusalKind::kPayload, why.str());
    }
  }
  for (size_t i = 0; i < o.obstacles.size(); ++i) {
    const CircleObstacle& c = o.obstacles[i];
    if ((g - c.centre).norm() <= c.radius) {
      why << "goal inside obstacle " << i << " (centre " << c.centre.x() << ", " << c.centre.y() << " m, radius "
          << c.radius << " m)";
      return refuse(GoalRefusalKind::kObstacle, why.str());
    }
    // Distance from the centre to the straight carry segment s -> g.
    const Eigen::Vector2d d = g - s;
    const double t = d.squaredNorm() > 0 ? std::clamp((c.centre - s).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
    if ((s + t * d - c.centre).norm() <= c.radius) {
      why << "goal behind obstacle " << i << " (centre " << c.centre.x() << ", " << c.centre.y() << " m, radius "
          << c.radius << " m): the carry would cross it";
      return refuse(GoalRefusalKind::kObstacle, why.str());
    }
  }
  return {};
}

Eigen::Vector2d reanchorStart(const Eigen::Vector2d& start, const Eigen::Vector2d& old_goal,
                              const Eigen::Vector2d& new_goal, const Eigen::Vector2d& x, double max_progress) {
  const Eigen::Vector2d d = old_goal - start;
  const double phi = std::max(0.0, d.squaredNorm() > 0 ? (x - start).dot(d) / d.squaredNorm() : 0.0);
  // Late in the carry the goal frame dominates the product and s' would amplify the goal's motion by
  // phi / (1 - phi): the start frame then stays where it is.
  if (phi >= std::min(max_progress, 0.95)) return start;
  return (x - phi * new_goal) / (1.0 - phi);
}

GoalTracker::GoalTracker(const GoalTrackerOptions& o) : o_(o) {
  o_.validate();
}

void GoalTracker::observe(const GoalObservation& g, int64_t now_us) {
  if (!g.valid || !g.position.allFinite()) return;
  target_ = g.position;
  heading_ = g.heading;
  heading_known_ = g.heading_known;
  if (!has_) {  // the first goal is taken as it is: nothing moves yet
    x_ = target_;
    v_.setZero();
    has_ = true;
  }
  last_valid_us_ = now_us;
}

GoalFreshness GoalTracker::update(int64_t now_us) {
  if (last_update_us_ >= 0 && has_) {
    // Critically damped: x'' = w^2 (target - x) - 2 w x', w = 1 / tau; semi-implicit Euler (stable for dt < tau).
    const double dt = std::max(0.0, static_cast<double>(now_us - last_update_us_) * 1e-6);
    const double w = 1.0 / o_.tau_s;
    const int steps = std::max(1, static_cast<int>(std::ceil(dt / (0.1 * o_.tau_s))));
    const double h = dt / steps;
    for (int i = 0; i < steps; ++i) {
      v_ += h * (w * w * (target_ - x_) - 2.0 * w * v_);
      x_ += h * v_;
    }
  }
  last_update_us_ = now_us;
  if (!has_) return GoalFreshness::kNone;
  const double silence = silenceS(now_us);
  return silence >= o_.lost_s    ? GoalFreshness::kLost
         : silence >= o_.stale_s ? GoalFreshness::kStale
                                 : GoalFreshness::kFresh;
}

double GoalTracker::silenceS(int64_t now_us) const {
  return has_ ? static_cast<double>(now_us - last_valid_us_) * 1e-6 : 0.0;
}

GoalHoldPolicy::GoalHoldPolicy(std::shared_ptr<TaskPolicy> inner, int hold_stage, double ramp_s)
    : inner_(std::move(inner)), hold_stage_(hold_stage), ramp_s_(ramp_s) {
  if (!inner_) throw InputError("GoalHoldPolicy needs a policy");
  if (!(ramp_s > 0) || !std::isfinite(ramp_s)) throw InputError("goal hold ramp_s must be positive");
}

void GoalHoldPolicy::start(const PolicyInput& in) {
  begun_ = false;
  last_t_ = in.t;
  if (gate_) begin(in);
}

void GoalHoldPolicy::begin(const PolicyInput& in) {
  factor_ = 1.0;
  tau_ = last_t_ = in.t;
  last_stage_ = -1;
  begun_ = true;
  inner_->start(in);
}

PolicyOutput GoalHoldPolicy::update(const PolicyInput& in) {
  if (!begun_) {
    if (!gate_) {
      last_t_ = in.t;
      PolicyOutput idle;  // stage kStageIdle, no feed-forward, no compliant axis: the flange holds
      return idle;
    }
    begin(in);
  }
  const double dt = std::max(0.0, in.t - last_t_);
  last_t_ = in.t;
  const double target = hold_ && last_stage_ == hold_stage_ ? 0.0 : 1.0;
  const double step = dt / ramp_s_;
  factor_ = target < factor_ ? std::max(target, factor_ - step) : std::min(target, factor_ + step);
  tau_ += factor_ * dt;
  PolicyInput inner_in = in;
  inner_in.t = tau_;
  PolicyOutput out = inner_->update(inner_in);
  last_stage_ = out.stage;
  if (out.stage == hold_stage_) out.xdot_ff *= factor_;
  return out;
}

}  // namespace cocarry

#include "control/reproduction.hpp"

#include "control/goal_tracker.hpp"

#include <cmath>

namespace cocarry {

void ReproductionParams::validate() const {
  if (!(tolerance_z > 0) || !(tolerance_xy > 0)) throw InputError("reproduction tolerances must be positive");
  if (!(settle_speed >= 0) || !std::isfinite(settle_speed))
    throw InputError("reproduction settle_speed must be >= 0 [m/s]");
  if (!(timeout_factor > 0) || !std::isfinite(timeout_factor))
    throw InputError("reproduction timeout_factor must be positive");
  if (!(carry_input_noise >= 0) || !std::isfinite(carry_input_noise))
    throw InputError("reproduction carry_input_noise must be >= 0 [m]");
  if (!(tp_rebuild_m >= 0) || !std::isfinite(tp_rebuild_m)) throw InputError("reproduction tp_rebuild_m must be >= 0");
  if (!(tp_carry_timeout_s > 0) || !std::isfinite(tp_carry_timeout_s))
    throw InputError("reproduction tp_carry_timeout_s must be positive");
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
  }
  if (models_.lower) {
    requireShape(*models_.lower, 1, 1, true, "lower");
    lower_force_.emplace(*models_.lower);
  }
}

void ReproductionPolicy::enter(int stage, const PolicyInput& in) {
  stage_ = stage;
  stage_start_t_ = in.t;
  z_shift_ = 0;
  const learning::GmmModel* m = stage == kReproLift ? &*models_.lift : stage == kReproLower ? &*models_.lower : nullptr;
  if (m && p_.vertical_stage_frame) z_shift_ = in.x.z() - m->start.z();
  xy_shift_.setZero();
  if (stage == kReproCarry && usesTpCarry()) {
    tp_start_ = in.x.head<2>();
    rebuildTpCarry();
  } else if (stage == kReproCarry) {
    tp_gmr_.reset();
    if (p_.carry_stage_frame) xy_shift_ = in.x.head<2>() - models_.carry->start.head<2>();
  }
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
  const learning::GmmModel prod = learning::tpGmmProduct(
      *models_.carry_tp, {learning::planarPoseFrame(tp_start_, 0.0), learning::planarPoseFrame(g, h)});
  learning::WeightOptions wo;
  wo.input_noise_std = p_.carry_input_noise;
  tp_gmr_.emplace(prod, prod.inputs, prod.outputs, wo);
  tp_built_for_ = g;
}

void ReproductionPolicy::start(const PolicyInput& in) {
  enter(lift_force_                     ? kReproLift
        : (carry_gmr_ || usesTpCarry()) ? kReproCarry
        : lower_force_                  ? kReproLower
                                        : kReproDone,
        in);
}

PolicyOutput ReproductionPolicy::update(const PolicyInput& in) {
  PolicyOutput out;
  const double t = in.t - stage_start_t_;
  const bool z_rest = p_.settle_speed == 0 || std::abs(in.xdot.z()) <= p_.settle_speed;
  const bool xy_rest = p_.settle_speed == 0 || in.xdot.head<2>().norm() <= p_.settle_speed;
  // Advance through stages whose end condition holds (at most one switch per tick).
  switch (stage_) {
    case kReproLift: {
      const auto& m = *models_.lift;
      if ((in.x.z() - z_shift_ >= m.target.z() - p_.tolerance_z && z_rest) || t >= p_.timeout_factor * m.duration_s)
        enter((carry_gmr_ || usesTpCarry()) ? kReproCarry : lower_force_ ? kReproLower : kReproDone, in);
      break;
    }
    case kReproCarry: {
      if (tp_gmr_) {
        // TP carry: reached at the goal (or past it along start -> goal), at rest; time-out as the single-frame's.
        const Eigen::Vector2d d = goal_.head<2>() - tp_start_;
        const Eigen::Vector2d xy = in.x.head<2>();
        const double progress = d.squaredNorm() > 0 ? (xy - tp_start_).dot(d) / d.squaredNorm() : 1.0;
        const double t_max = models_.carry ? p_.timeout_factor * models_.carry->duration_s : p_.tp_carry_timeout_s;
        if ((((xy - goal_.head<2>()).norm() <= p_.tolerance_xy || progress >= 1.0) && xy_rest) || t >= t_max)
          enter(lower_force_ ? kReproLower : kReproDone, in);
        break;
      }
      const auto& m = *models_.carry;
      // Reached: within the tolerance of the target, or past it along the demonstrated start -> target direction
      // (GMR beyond the data keeps the last components' small velocity; the target would be passed by otherwise).
      const Eigen::Vector2d d = m.target.head<2>() - m.start.head<2>();
      const Eigen::Vector2d xy = in.x.head<2>() - xy_shift_;
      const double progress = d.squaredNorm() > 0 ? (xy - m.start.head<2>()).dot(d) / d.squaredNorm() : 1.0;
      if ((((xy - m.target.head<2>()).norm() <= p_.tolerance_xy || progress >= 1.0) && xy_rest) ||
          t >= p_.timeout_factor * m.duration_s)
        enter(lower_force_ ? kReproLower : kReproDone, in);
      break;
    }
    case kReproLower: {
      const auto& m = *models_.lower;
      if ((in.x.z() - z_shift_ <= m.target.z() + p_.tolerance_z && z_rest) || t >= p_.timeout_factor * m.duration_s)
        enter(kReproDone, in);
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
      in1_[0] = in.x.z() - z_shift_;
      const learning::QueryInfo qi = model.force(in1_, out1_);
      out.compliant = {false, false, true};
      out.force_offset.z() = out1_[0];
      out.fallback = qi.fallback;
      out.stage_max = p_.timeout_factor * m.duration_s;
      out.target = m.target + Eigen::Vector3d(0, 0, z_shift_);
      break;
    }
    case kReproCarry: {
      if (tp_gmr_) {
        if ((goal_.head<2>() - tp_built_for_).norm() > p_.tp_rebuild_m) {
          tp_start_ = reanchorStart(tp_start_, tp_built_for_, goal_.head<2>(), in.x.head<2>());
          rebuildTpCarry();
        }
        in2_ = in.x.head<2>();
        const learning::QueryInfo qi = tp_gmr_->queryMean(in2_, out2_);
        out.xdot_ff.head<2>() = out2_;
        out.compliant = {p_.carry_compliant, p_.carry_compliant, false};
        out.fallback = qi.fallback;
        out.stage_max = models_.carry ? p_.timeout_factor * models_.carry->duration_s : p_.tp_carry_timeout_s;
        out.target = Eigen::Vector3d(goal_.x(), goal_.y(), in.x.z());
        break;
      }
      const auto& m = *models_.carry;
      in2_ = in.x.head<2>() - xy_shift_;
      const learning::QueryInfo qi = carry_gmr_->queryMean(in2_, out2_);
      out.xdot_ff.head<2>() = out2_;
      out.compliant = {p_.carry_compliant, p_.carry_compliant, false};
      out.fallback = qi.fallback;
      out.stage_max = p_.timeout_factor * m.duration_s;
      out.target = m.target + Eigen::Vector3d(xy_shift_.x(), xy_shift_.y(), 0);
      break;
    }
    default:
      out.done = true;
      break;
  }
  return out;
}

}  // namespace cocarry

#pragma once
// Reproduction of the demonstrated co-carrying task from learned models (the paper's section III-C):
//  - lifting and lowering: admittance in the vertical axis only, driven by the measured force plus the learned
//    demonstrator force f_s(z) (learning::ImpedanceModel: the biased form of eq. (9) by default, the model's
//    impedance_form); horizontal position held. z is taken in
//    the stage's frame (option vertical_stage_frame): the height relative to where this stage began, plus the
//    demonstrations' mean start height, so a lowering that begins a few mm off the demonstrated carry height
//    (the lift stops within tolerance_z of its target) meets the demonstrated force profile, not its steep edge;
//  - carrying: GMR from horizontal position to horizontal velocity, as the paper (option: the horizontal axes also
//    compliant to the user's pull), vertical position held;
//  - stage switching when the flange reaches the stage's target (mean end point of the demonstrations; for carrying
//    also when it has passed the target along the demonstrated direction) and has come to rest there (as the
//    demonstrations' segments end where their motion settles), or when
//    the stage has run as long as the longest demonstration of it (times `timeout_factor`).
#include <optional>

#include "control/whole_body_controller.hpp"
#include "learning/gmr.hpp"
#include "learning/stiffness.hpp"
#include "learning/tpgmm.hpp"

namespace cocarry {

/// The reproduction's stages: util/vocabulary.hpp's (named by stageName).
constexpr Stage kReproNone = kStageIdle, kReproLift = kStageLift, kReproCarry = kStageCarry, kReproLower = kStageLower,
                kReproDone = kStageDone;
/// Kept for callers not yet moved to stageName (util/vocabulary.hpp), which it is.
inline const char* reproStageName(int stage) {
  return stageName(stage);
}

struct ReproductionParams {
  double tolerance_z = 0.003;   // lift/lower target reached when within this [m]
  double tolerance_xy = 0.02;   // carry target reached when within this, or when past it [m]
  double settle_speed = 0.005;  // ... and the stage's motion (|z'|, |(x', y')|) slower than this [m/s]; 0: no wait
  double timeout_factor = 1.0;  // stage time-out = factor * longest demonstration of the stage
  bool carry_compliant = true;  // GMR plus horizontal admittance to the user's pull (position->velocity GMR alone
                                // gives ~0 velocity at the demonstrations' resting start: the carry barely begins)
  /// Carry GMR query-input noise [m] (learning::WeightOptions::input_noise_std): a few demonstrations of one path
  /// give components ~1 mm thin across it, and plain GMR then turns a centimetre of sideways offset into a multiple
  /// of the demonstrated speed. Of the order of the demonstrations' spread across the path.
  double carry_input_noise = 0.02;
  /// Lift/lower impedance queried at z - z_stage_start + model.start.z (and reached at model.target.z in that
  /// frame). The lift stops within tolerance_z of its target, so the carry and the lowering run a few mm off the
  /// demonstrated height, where the demonstrated lowering force is steep (newtons per mm): in the stage's frame the
  /// lowering meets the demonstrated force profile, not its edge.
  bool vertical_stage_frame = true;
  /// Carry GMR queried at (x, y) - (x, y)_stage_start + model.start (and its target shifted alike). The
  /// demonstrators' lift drags the compliant flange along the path before the carry begins; the reproduction's
  /// lift, horizontally held, does not, so queried at the absolute position the position->velocity GMR would start
  /// behind the demonstrated start and creep.
  bool carry_stage_frame = true;
  /// TP carry: the product is rebuilt when the goal has moved more than this since the last build [m].
  double tp_rebuild_m = 1e-3;
  /// TP carry time-out when there is no single-frame carry model to take the duration from [s].
  double tp_carry_timeout_s = 30.0;
  void validate() const;
};

/// The learned models of the three stages (any may be missing; the policy then refuses to start that stage).
struct StageModels {
  std::optional<learning::GmmModel> lift, carry, lower;
  /// Optional task-parameterised carry (frames: start, goal; docs/goals.md). Used instead of `carry` while a goal
  /// is set (ReproductionPolicy::setGoal); `carry` (if any) then only gives the stage time-out.
  std::optional<learning::TpGmmModel> carry_tp;
  bool complete() const { return lift && (carry || carry_tp) && lower; }
};

class ReproductionPolicy : public TaskPolicy {
 public:
  /// Throws learning::ModelError if a model lacks what its stage needs (stiffness, index sets).
  ReproductionPolicy(const StageModels& models, const ReproductionParams& p);
  void start(const PolicyInput& in) override;
  PolicyOutput update(const PolicyInput& in) override;
  int stage() const { return stage_; }
  /// The carry's goal (placing point, task frame [m]; final heading [rad] if known, else the direction of approach
  /// from the carry's start). With a TP carry model the carry heads there: the goal frame follows every call (the
  /// caller smooths a moving goal: control/goal_tracker.hpp), the product of the frames' Gaussians is rebuilt when
  /// the goal has moved more than tp_rebuild_m (an allocation, at most once per call).
  void setGoal(const Eigen::Vector3d& goal, double heading, bool heading_known);
  void clearGoal() { has_goal_ = false; }
  bool usesTpCarry() const { return models_.carry_tp.has_value() && has_goal_; }

 private:
  void rebuildTpCarry();
  void enter(int stage, const PolicyInput& in);
  StageModels models_;
  ReproductionParams p_;
  std::optional<learning::ImpedanceModel> lift_force_, lower_force_;
  std::optional<learning::Gmr> carry_gmr_;
  int stage_ = kReproNone;
  double stage_start_t_ = 0;
  double z_shift_ = 0;                                  // lift/lower: stage-frame height = z - z_shift_ [m]
  Eigen::Vector2d xy_shift_ = Eigen::Vector2d::Zero();  // carry: stage-frame position = (x, y) - xy_shift_ [m]
  Eigen::VectorXd in1_, out1_, in2_, out2_;
  Eigen::MatrixXd cov2_;
  // TP carry: the goal, the carry's start (stage entry), the goal the current product was built for.
  bool has_goal_ = false, heading_known_ = false;
  Eigen::Vector3d goal_ = Eigen::Vector3d::Zero();
  double heading_ = 0.0;
  Eigen::Vector2d tp_start_ = Eigen::Vector2d::Zero(), tp_built_for_ = Eigen::Vector2d::Constant(1e300);
  std::optional<learning::Gmr> tp_gmr_;
};

}  // namespace cocarry

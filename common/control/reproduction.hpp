#pragma once
// Reproduction of the demonstrated co-carrying task from learned models (the paper's section III-C):
//  - lifting and lowering: admittance in the vertical axis only, driven by the measured force plus the learned
//    demonstrator force f_s(z) = sum_k w_k(z) K_k (mu_k^z - z), eq. (9); horizontal position held. z is taken in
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
  bool carry_compliant = true;  // GMR plus horizontal admittance to the user's pull (GMR alone starts from rest at ~0:
                                // measured 2 cm of 50)
  /// Carry GMR query-input noise [m] (learning::WeightOptions::input_noise_std): a few demonstrations of one path
  /// give components ~1 mm thin across it, and plain GMR turned the flange's 1 cm sideways offset into twice the
  /// demonstrated speed (measured: 0.141 vs 0.071 m/s mid-carry). Of the order of the demonstrations' spread.
  double carry_input_noise = 0.02;
  /// Lift/lower impedance queried at z - z_stage_start + model.start.z (and reached at model.target.z in that
  /// frame). The demonstrated lowering force falls by 4.6 N in its first mm, and the reproduction's carry ran 5.6 mm
  /// below the demonstrations' (the lift stops within tolerance_z): lowering force MAE 15.8 % -> 10.0 % at 1 kg.
  bool vertical_stage_frame = true;
  /// Carry GMR queried at (x, y) - (x, y)_stage_start + model.start (and its target shifted alike). At 5 kg the
  /// demonstrators' lift dragged the compliant flange 15 mm along the path before the carry began, the reproduction's
  /// (horizontally held) lift did not, and position->velocity GMR crept from behind the demonstrated start.
  bool carry_stage_frame = true;
  void validate() const;
};

/// The learned models of the three stages (any may be missing; the policy then refuses to start that stage).
struct StageModels {
  std::optional<learning::GmmModel> lift, carry, lower;
  bool complete() const { return lift && carry && lower; }
};

class ReproductionPolicy : public TaskPolicy {
 public:
  /// Throws learning::ModelError if a model lacks what its stage needs (stiffness, index sets).
  ReproductionPolicy(const StageModels& models, const ReproductionParams& p);
  void start(const PolicyInput& in) override;
  PolicyOutput update(const PolicyInput& in) override;
  int stage() const { return stage_; }

 private:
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
};

}  // namespace cocarry

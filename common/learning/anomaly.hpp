#pragma once
// Anomaly scores of a reproduction from the learned stage models (docs/partner.md):
//  - nll: negative log-likelihood of the point (position, output) under the stage GMM's marginal over
//    inputs + outputs, NLL = -log sum_k pi_k N([x; y] | mu_k, Sigma_k) [nats], per dimension of the point
//    (so stages of different dimension compare);
//  - residual: Mahalanobis distance of the measured output from GMR's conditional mean given the position,
//    d = sqrt((y - mu_y|x)^T (Sigma_y|x + diag(floor^2))^-1 (y - mu_y|x)) [sigma]; chi-distributed with |y|
//    degrees of freedom if the model holds. `floor` (per output, in output units) is the accuracy of the
//    measurement itself (a force observer's noise): it keeps a model that is sharper than the sensor from
//    calling sensor noise an anomaly.
// Extra residual dims (e.g. horizontal force, predicted zero with a calibrated spread) are appended to d.
// A HysteresisDetector turns the normalised score (score / threshold) into an event that persists.
#include <Eigen/Dense>
#include <optional>
#include <vector>

#include "cocarry/learning/gmm.hpp"
#include "cocarry/learning/gmr.hpp"

namespace cocarry::learning {

struct AnomalyValue {
  double nll = 0;             ///< per dimension of the scored point [nats]
  double residual = 0;        ///< Mahalanobis distance of the output from GMR's prediction, extra dims included [sigma]
  Eigen::VectorXd predicted;  ///< GMR conditional mean of the output [output units]
};

/// Scores (input, output) points against one stage model. Allocation-free queries after construction (not
/// thread-safe, like Gmr).
class StageScorer {
 public:
  /// `inputs`, `outputs`: disjoint model dims. `output_floor`: per output, added in quadrature to GMR's
  /// conditional standard deviation (size |outputs| or empty: none). Throws ModelError.
  /// `outputs` may be empty: then only the NLL of the inputs' marginal is scored (residual = the extra dims).
  StageScorer(const GmmModel& model, const std::vector<int>& inputs, const std::vector<int>& outputs,
              const Eigen::VectorXd& output_floor = {}, const WeightOptions& options = {});
  /// x: |inputs|, y: |outputs|. `extra`: normalised extra residuals (already in sigma), appended to d.
  const AnomalyValue& score(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& y,
                            const Eigen::Ref<const Eigen::VectorXd>& extra = Eigen::VectorXd());

 private:
  std::optional<Gmr> gmr_;
  std::vector<Eigen::VectorXd> mu_;                 // marginal means over inputs + outputs
  std::vector<Eigen::MatrixXd> chol_;               // their lower Cholesky factors
  std::vector<double> log_norm_;                    // log pi_k - 0.5 (D log 2pi + log det)
  Eigen::VectorXd floor2_;                          // output floor^2
  Eigen::VectorXd point_, diff_, terms_, r_, sol_;  // workspaces: score() allocates nothing
  Eigen::MatrixXd cov_;
  Eigen::LDLT<Eigen::MatrixXd> ldlt_;
  AnomalyValue value_;
};

/// What the task's anomaly score is made of at one tick (docs/partner.md), in the stage's frame:
struct TaskSample {
  int stage = kStageIdle;                                ///< kStageLift, kStageCarry or kStageLower
  Eigen::Vector3d x = Eigen::Vector3d::Zero();           ///< flange position in the stage's frame [m]
  double support = 0;                                    ///< vertical force the robot's partner role must supply [N]
  Eigen::Vector2d horizontal = Eigen::Vector2d::Zero();  ///< horizontal interaction force at the flange [N]
};

struct TaskAnomalyOptions {
  double support_floor = 2.0;  ///< measurement accuracy of the support force (observer noise) [N]
  double spread_floor = 2.0;   ///< horizontal spread never taken below this [N]
  void validate() const;
};

/// The score of the whole task from the three stage models:
///  - lift / lower: NLL of (z, support) under the stage GMM's (z, f_z) marginal; residual of the support from
///    GMR f_z | z (floored by support_floor), plus the horizontal force over the stage's force_spread;
///  - carry (its GMM has no force): NLL of (x, y) under its position marginal; residual of the support from the
///    lift model's prediction at the lift's end height (the carry holds what the lift lifted), plus the
///    horizontal force over the carry's force_spread.
/// `residual_parts` of the last score: [support residual, horizontal residual] (signed support residual: > 0 means
/// the robot must supply more than learned, as when the partner lets go).
class TaskAnomalyScorer {
 public:
  TaskAnomalyScorer(const GmmModel& lift, const GmmModel& carry, const GmmModel& lower,
                    const TaskAnomalyOptions& o = {});
  const AnomalyValue& score(const TaskSample& s);
  double supportResidual() const { return support_residual_; }        ///< signed [sigma]
  double horizontalResidual() const { return horizontal_residual_; }  ///< [sigma]
  double predictedSupport() const { return predicted_support_; }      ///< [N]
  /// The stage's calibrated thresholds (0 if not calibrated).
  double threshold(int stage) const;
  double nllThreshold(int stage) const;

 private:
  TaskAnomalyOptions o_;
  StageScorer lift_, carry_, lower_;
  Eigen::Vector3d spread_[3];
  double thr_[3], nll_thr_[3];
  double lift_end_z_;
  double support_residual_ = 0, horizontal_residual_ = 0, predicted_support_ = 0;
  Eigen::VectorXd x1_, y1_, x2_, y0_, extra_;
  AnomalyValue carry_value_;
};

/// Threshold from scores of normal runs (leave-one-out reproductions or held-out demonstrations): margin times
/// the largest, never below `floor`. Throws InputError for an empty or non-finite sample, margin < 1.
double calibrateThreshold(const std::vector<double>& normal_scores, double margin, double floor);

struct HysteresisParams {
  int on_ticks = 20;         ///< consecutive ticks with score >= threshold to raise (20 ms at 1 kHz)
  double clear_ratio = 0.7;  ///< score below clear_ratio * threshold counts towards clearing
  int off_ticks = 200;       ///< consecutive such ticks to clear (0.2 s at 1 kHz)
  void validate() const;     ///< throws InputError
};

/// Raise after on_ticks ticks over the threshold, clear after off_ticks ticks under clear_ratio of it: a single
/// noisy tick neither raises nor clears, and a score wandering around the threshold does not chatter.
class HysteresisDetector {
 public:
  explicit HysteresisDetector(const HysteresisParams& p = {});
  /// ratio = score / threshold. Returns whether the event is active after this tick.
  bool update(double ratio);
  bool active() const { return active_; }
  void reset();

 private:
  HysteresisParams p_;
  bool active_ = false;
  int over_ = 0, under_ = 0;
};

}  // namespace cocarry::learning

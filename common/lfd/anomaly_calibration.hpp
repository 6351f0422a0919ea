#pragma once
// Calibration of the anomaly thresholds on the demonstrations themselves (docs/partner.md): each demonstration
// in turn is held out, the stage models are trained on the others, and the held-out demonstration's samples are
// scored (learning::TaskAnomalyScorer, its demonstrator's force standing for the force the robot must supply).
// A stage's threshold is margin times the largest held-out score, never below threshold_floor; its NLL threshold
// is the largest held-out NLL plus nll_margin. The horizontal force of a sample is the object's force on the flange
// (wrench estimate minus the demonstrator's handle force: what the robot senses of its partner when it reproduces),
// or the demonstrator's force where a demonstration has no estimate; each stage's spread is its RMS per axis over
// all demonstrations. Results are written into the models (gmm_model_t fields).
#include <vector>

#include "cocarry/learning/anomaly.hpp"
#include "cocarry/lfd/training.hpp"

namespace cocarry::lfd {

struct AnomalyCalibrationOptions {
  double margin = 1.5;           ///< threshold = margin * largest held-out residual [-]
  double threshold_floor = 4.0;  ///< residual threshold never below this [sigma]
  double nll_margin = 2.0;       ///< NLL threshold = largest held-out NLL + this [nats per dimension]
  bool leave_one_out = true;     ///< false (or fewer than 3 demonstrations): score the training data in-sample
  learning::TaskAnomalyOptions scorer;
  void validate() const;
};

struct StageCalibration {
  int stage = 0;
  double max_residual = 0, max_nll = 0;  ///< over the held-out samples [sigma], [nats per dim]
  double threshold = 0, nll_threshold = 0;
  int folds = 0, samples = 0;
};

struct AnomalyCalibration {
  std::vector<StageCalibration> stages;  ///< lift, carry, lower
  bool leave_one_out = false;
};

/// Scored samples of one demonstration's stage in the models' stage frames (for calibration and tests).
std::vector<learning::TaskSample> stageSamples(const Demonstration& demo, const Segments& seg, int stage,
                                               const learning::GmmModel& model, double sample_rate_hz);

/// Calibrates and writes anomaly_threshold, anomaly_nll_threshold and force_spread into models.lift/carry/lower.
AnomalyCalibration calibrateAnomaly(const std::vector<Demonstration>& demos, const std::vector<Segments>& segments,
                                    const TrainOptions& train, const AnomalyCalibrationOptions& o, TrainResult& models);

}  // namespace cocarry::lfd

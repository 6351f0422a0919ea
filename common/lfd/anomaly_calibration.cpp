#include "cocarry/lfd/anomaly_calibration.hpp"

#include <algorithm>
#include <cmath>

namespace cocarry::lfd {
namespace {
const double* interval(const Segments& s, int stage) {
  return stage == kStageLift ? s.lift : stage == kStageCarry ? s.carry : s.lower;
}
learning::GmmModel& stageModel(TrainResult& r, int stage) {
  return stage == kStageLift ? r.lift : stage == kStageCarry ? r.carry : r.lower;
}
}  // namespace

void AnomalyCalibrationOptions::validate() const {
  if (!(margin >= 1) || !std::isfinite(margin)) throw InputError("anomaly calibration: margin must be >= 1");
  if (!(threshold_floor > 0) || !std::isfinite(threshold_floor))
    throw InputError("anomaly calibration: threshold_floor must be > 0 [sigma]");
  if (!(nll_margin >= 0) || !std::isfinite(nll_margin))
    throw InputError("anomaly calibration: nll_margin must be >= 0 [nats]");
  scorer.validate();
}

std::vector<learning::TaskSample> stageSamples(const Demonstration& demo, const Segments& seg, int stage,
                                               const learning::GmmModel& model, double sample_rate_hz) {
  const double* iv = interval(seg, stage);
  const double period = 1.0 / sample_rate_hz;
  std::vector<learning::TaskSample> out;
  bool first = true;
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  double next = iv[0];
  for (const DemoSample& s : demo.samples) {
    if (s.t < iv[0] - 1e-12) continue;
    if (s.t > iv[1] + 1e-12) break;
    if (s.t + 1e-9 < next) continue;
    while (next <= s.t + 1e-9) next += period;
    if (first) {
      // The reproduction's stage frame (ReproductionParams::vertical_stage_frame / carry_stage_frame).
      shift = s.x - model.start;
      if (stage == kStageCarry)
        shift.z() = 0;
      else
        shift.head<2>().setZero();
      first = false;
    }
    learning::TaskSample t;
    t.stage = stage;
    t.x = s.x - shift;
    t.support = s.f_demo.z();
    // What the robot's sensing sees of the partner at run time: the object's force on the flange. In a
    // demonstration the wrench estimate is the demonstrator's handle force plus the object's, so the object's is
    // f_ext - f_demo; without an estimate, the demonstrator's own force stands in (larger: it drives the robot).
    t.horizontal =
        demo.has_f_ext ? Eigen::Vector2d((s.f_ext - s.f_demo).head<2>()) : Eigen::Vector2d(s.f_demo.head<2>());
    out.push_back(t);
  }
  return out;
}

AnomalyCalibration calibrateAnomaly(const std::vector<Demonstration>& demos, const std::vector<Segments>& segments,
                                    const TrainOptions& train, const AnomalyCalibrationOptions& o,
                                    TrainResult& models) {
  o.validate();
  if (demos.empty() || demos.size() != segments.size())
    throw InputError("anomaly calibration: demonstrations and segments must be non-empty and of one size");
  // Horizontal spread: RMS per axis and stage, over all demonstrations, of the horizontal force stageSamples gives.
  for (int stage = kStageLift; stage <= kStageLower; ++stage) {
    Eigen::Vector3d sum2 = Eigen::Vector3d::Zero();
    size_t n = 0;
    for (size_t d = 0; d < demos.size(); ++d)
      for (const auto& s :
           stageSamples(demos[d], segments[d], stage, stageModel(models, stage), train.sample_rate_hz)) {
        sum2 += Eigen::Vector3d(s.horizontal.x(), s.horizontal.y(), s.support).cwiseAbs2();
        ++n;
      }
    if (n == 0) throw InputError(std::string("anomaly calibration: no samples in stage ") + stageName(stage));
    stageModel(models, stage).force_spread = (sum2 / static_cast<double>(n)).cwiseSqrt();
  }
  AnomalyCalibration cal;
  cal.leave_one_out = o.leave_one_out && demos.size() >= 3;
  for (int stage = kStageLift; stage <= kStageLower; ++stage) {
    StageCalibration sc;
    sc.stage = stage;
    sc.max_residual = 0;
    sc.max_nll = -1e300;
    cal.stages.push_back(sc);
  }
  const size_t folds = cal.leave_one_out ? demos.size() : 1;
  for (size_t f = 0; f < folds; ++f) {
    TrainResult fold_models;
    std::vector<size_t> held;
    if (cal.leave_one_out) {
      std::vector<Demonstration> train_demos;
      std::vector<Segments> train_segs;
      for (size_t d = 0; d < demos.size(); ++d)
        if (d != f) {
          train_demos.push_back(demos[d]);
          train_segs.push_back(segments[d]);
        }
      fold_models = trainStages(train_demos, train_segs, train);
      held = {f};
    } else {
      fold_models.lift = models.lift;
      fold_models.carry = models.carry;
      fold_models.lower = models.lower;
      for (size_t d = 0; d < demos.size(); ++d) held.push_back(d);
    }
    for (int stage = kStageLift; stage <= kStageLower; ++stage)
      stageModel(fold_models, stage).force_spread = stageModel(models, stage).force_spread;
    learning::TaskAnomalyScorer scorer(fold_models.lift, fold_models.carry, fold_models.lower, o.scorer);
    for (const size_t d : held)
      for (int stage = kStageLift; stage <= kStageLower; ++stage) {
        StageCalibration& sc = cal.stages[static_cast<size_t>(stage - 1)];
        for (const auto& s :
             stageSamples(demos[d], segments[d], stage, stageModel(fold_models, stage), train.sample_rate_hz)) {
          const learning::AnomalyValue& v = scorer.score(s);
          sc.max_residual = std::max(sc.max_residual, v.residual);
          sc.max_nll = std::max(sc.max_nll, v.nll);
          ++sc.samples;
        }
      }
    for (auto& sc : cal.stages) ++sc.folds;
  }
  for (auto& sc : cal.stages) {
    sc.threshold = learning::calibrateThreshold({sc.max_residual}, o.margin, o.threshold_floor);
    sc.nll_threshold = sc.max_nll + o.nll_margin;
    learning::GmmModel& m = stageModel(models, sc.stage);
    m.anomaly_threshold = sc.threshold;
    m.anomaly_nll_threshold = sc.nll_threshold;
  }
  return cal;
}

}  // namespace cocarry::lfd

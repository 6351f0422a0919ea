#include "cocarry/learning/anomaly.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace cocarry::learning {
namespace {
constexpr double kLog2Pi = 1.8378770664093454835606594728112;
}

StageScorer::StageScorer(const GmmModel& model, const std::vector<int>& inputs, const std::vector<int>& outputs,
                         const Eigen::VectorXd& output_floor, const WeightOptions& options) {
  if (!outputs.empty()) gmr_.emplace(model, inputs, outputs, options);
  std::vector<int> dims = inputs;
  dims.insert(dims.end(), outputs.begin(), outputs.end());
  const GmmModel marg = marginal(model, dims);
  const auto d = static_cast<Eigen::Index>(dims.size());
  for (int k = 0; k < marg.numComponents(); ++k) {
    const auto ks = static_cast<size_t>(k);
    const Eigen::LLT<Eigen::MatrixXd> llt(marg.covariances[ks]);
    if (llt.info() != Eigen::Success)
      throw ModelError("anomaly scorer: covariance of component " + std::to_string(k) + " not positive definite");
    mu_.push_back(marg.means[ks]);
    chol_.emplace_back(llt.matrixL());
    const double log_det = 2.0 * chol_.back().diagonal().array().log().sum();
    const double lp = marg.priors(k) > 0 ? std::log(marg.priors(k)) : -std::numeric_limits<double>::infinity();
    log_norm_.push_back(lp - 0.5 * (static_cast<double>(d) * kLog2Pi + log_det));
  }
  const auto no = static_cast<Eigen::Index>(outputs.size());
  floor2_ = Eigen::VectorXd::Zero(no);
  if (output_floor.size() != 0) {
    if (output_floor.size() != no || !output_floor.allFinite() || (output_floor.array() < 0).any())
      throw ModelError("anomaly scorer: output floor must have one finite value >= 0 per output");
    floor2_ = output_floor.array().square();
  }
  point_.resize(d);
  diff_.resize(d);
  terms_.resize(marg.numComponents());
  cov_.resize(no, no);
  r_.resize(no);
  sol_.resize(no);
  ldlt_ = Eigen::LDLT<Eigen::MatrixXd>(no);
  value_.predicted.resize(no);
}

const AnomalyValue& StageScorer::score(const Eigen::Ref<const Eigen::VectorXd>& x,
                                       const Eigen::Ref<const Eigen::VectorXd>& y,
                                       const Eigen::Ref<const Eigen::VectorXd>& extra) {
  const Eigen::Index ni = x.size(), no = y.size();
  point_.head(ni) = x;
  point_.tail(no) = y;
  // Log-likelihood by log-sum-exp over the components.
  double mx = -std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < mu_.size(); ++k) {
    diff_ = point_ - mu_[k];
    chol_[k].triangularView<Eigen::Lower>().solveInPlace(diff_);
    terms_(static_cast<Eigen::Index>(k)) = log_norm_[k] - 0.5 * diff_.squaredNorm();
    mx = std::max(mx, terms_(static_cast<Eigen::Index>(k)));
  }
  const double ll = mx + std::log((terms_.array() - mx).exp().sum());
  value_.nll = -ll / static_cast<double>(point_.size());
  double d2 = 0;
  if (gmr_) {
    gmr_->query(x, value_.predicted, cov_);
    cov_.diagonal() += floor2_;
    r_ = y - value_.predicted;
    ldlt_.compute(cov_);
    sol_ = ldlt_.solve(r_);
    d2 = r_.dot(sol_);
  }
  value_.residual = std::sqrt(std::max(0.0, d2) + extra.squaredNorm());
  return value_;
}

void TaskAnomalyOptions::validate() const {
  if (!(support_floor > 0) || !std::isfinite(support_floor)) throw InputError("anomaly support_floor must be > 0 [N]");
  if (!(spread_floor > 0) || !std::isfinite(spread_floor)) throw InputError("anomaly spread_floor must be > 0 [N]");
}

namespace {
Eigen::VectorXd one(double v) {
  return Eigen::VectorXd::Constant(1, v);
}
}  // namespace

TaskAnomalyScorer::TaskAnomalyScorer(const GmmModel& lift, const GmmModel& carry, const GmmModel& lower,
                                     const TaskAnomalyOptions& o)
    : o_((o.validate(), o)),
      lift_(lift, {0}, {2}, one(o.support_floor)),
      carry_(carry, {0, 1}, {}),
      lower_(lower, {0}, {2}, one(o.support_floor)),
      lift_end_z_(lift.target.z()),
      x1_(1),
      y1_(1),
      x2_(2),
      y0_(0),
      extra_(1) {
  const GmmModel* m[3] = {&lift, &carry, &lower};
  for (int i = 0; i < 3; ++i) {
    spread_[i] = m[i]->force_spread.cwiseMax(o.spread_floor);
    thr_[i] = m[i]->anomaly_threshold;
    nll_thr_[i] = m[i]->anomaly_nll_threshold;
  }
}

double TaskAnomalyScorer::threshold(int stage) const {
  return stage >= kStageLift && stage <= kStageLower ? thr_[stage - 1] : 0.0;
}
double TaskAnomalyScorer::nllThreshold(int stage) const {
  return stage >= kStageLift && stage <= kStageLower ? nll_thr_[stage - 1] : 0.0;
}

const AnomalyValue& TaskAnomalyScorer::score(const TaskSample& s) {
  if (s.stage < kStageLift || s.stage > kStageLower) throw InputError("anomaly score: not a task stage");
  const int i = s.stage - 1;
  horizontal_residual_ = std::hypot(s.horizontal.x() / spread_[i].x(), s.horizontal.y() / spread_[i].y());
  extra_[0] = horizontal_residual_;
  y1_[0] = s.support;
  if (s.stage == kStageCarry) {
    x1_[0] = lift_end_z_;
    const AnomalyValue& lv = lift_.score(x1_, y1_);
    predicted_support_ = lv.predicted[0];
    // The lift scorer's residual includes the support only (no extra): recover the signed support residual.
    const double sd = std::abs(y1_[0] - predicted_support_) > 0 ? lv.residual : 0.0;
    support_residual_ = y1_[0] >= predicted_support_ ? sd : -sd;
    x2_ = s.x.head<2>();
    carry_value_ = carry_.score(x2_, y0_, extra_);
    carry_value_.residual = std::hypot(support_residual_, horizontal_residual_);
    carry_value_.predicted = one(predicted_support_);
    return carry_value_;
  }
  StageScorer& sc = s.stage == kStageLift ? lift_ : lower_;
  x1_[0] = s.x.z();
  const AnomalyValue& v = sc.score(x1_, y1_, extra_);
  predicted_support_ = v.predicted[0];
  const double sd = std::sqrt(std::max(0.0, v.residual * v.residual - horizontal_residual_ * horizontal_residual_));
  support_residual_ = y1_[0] >= predicted_support_ ? sd : -sd;
  return v;
}

double calibrateThreshold(const std::vector<double>& normal_scores, double margin, double floor) {
  if (normal_scores.empty()) throw InputError("anomaly threshold: no normal scores to calibrate on");
  if (!(margin >= 1) || !std::isfinite(margin)) throw InputError("anomaly threshold: margin must be >= 1");
  if (!(floor >= 0) || !std::isfinite(floor)) throw InputError("anomaly threshold: floor must be >= 0");
  double mx = -std::numeric_limits<double>::infinity();
  for (const double s : normal_scores) {
    if (!std::isfinite(s)) throw InputError("anomaly threshold: non-finite normal score");
    mx = std::max(mx, s);
  }
  return std::max(floor, margin * mx);
}

void HysteresisParams::validate() const {
  if (on_ticks < 1 || off_ticks < 1) throw InputError("anomaly hysteresis: on_ticks and off_ticks must be >= 1");
  if (!(clear_ratio > 0 && clear_ratio <= 1)) throw InputError("anomaly hysteresis: clear_ratio must be in (0, 1]");
}

HysteresisDetector::HysteresisDetector(const HysteresisParams& p) : p_(p) {
  p_.validate();
}

bool HysteresisDetector::update(double ratio) {
  if (!std::isfinite(ratio)) ratio = std::numeric_limits<double>::infinity();  // unknown counts as anomalous
  if (!active_) {
    over_ = ratio >= 1.0 ? over_ + 1 : 0;
    if (over_ >= p_.on_ticks) {
      active_ = true;
      under_ = 0;
    }
  } else {
    under_ = ratio < p_.clear_ratio ? under_ + 1 : 0;
    if (under_ >= p_.off_ticks) {
      active_ = false;
      over_ = 0;
    }
  }
  return active_;
}

void HysteresisDetector::reset() {
  active_ = false;
  over_ = under_ = 0;
}

}  // namespace cocarry::learning

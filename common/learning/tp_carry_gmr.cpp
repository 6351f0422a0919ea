#include "cocarry/learning/tp_carry_gmr.hpp"

#include <cmath>
#include <limits>
#include <string>

namespace cocarry::learning {
namespace {

constexpr double kLog2Pi = 1.8378770664093453;

Eigen::Matrix4d rotation(double theta) {
  const double c = std::cos(theta), s = std::sin(theta);
  Eigen::Matrix4d a = Eigen::Matrix4d::Zero();
  a.topLeftCorner<2, 2>() << c, -s, s, c;
  a.bottomRightCorner<2, 2>() = a.topLeftCorner<2, 2>();
  return a;
}

}  // namespace

TpCarryGmr::TpCarryGmr(const TpGmmModel& model, const WeightOptions& options) {
  model.validate();
  if (model.dim() != 4 || model.numFrames() != 2 || model.inputs != std::vector<int>{0, 1} ||
      model.outputs != std::vector<int>{2, 3})
    throw ModelError("TP carry GMR: expected x, y, dx, dy in 2 frames (start, goal), inputs x, y, outputs dx, dy");
  if (!(options.fallback_sigma > 0) || !std::isfinite(options.fallback_sigma))
    throw ModelError("TP carry GMR: fallback_sigma must be positive and finite");
  if (!(options.input_noise_std >= 0) || !std::isfinite(options.input_noise_std))
    throw ModelError("TP carry GMR: input_noise_std must be >= 0 and finite");
  const int k = model.numComponents();
  if (k > 64) throw ModelError("TP carry GMR: at most 64 components, got " + std::to_string(k));
  start_.resize(static_cast<size_t>(k));
  goal_.resize(static_cast<size_t>(k));
  comp_.resize(static_cast<size_t>(k));
  for (int i = 0; i < k; ++i) {
    const auto is = static_cast<size_t>(i);
    for (int j = 0; j < 2; ++j) {
      Local& l = j == 0 ? start_[is] : goal_[is];
      const Eigen::Matrix4d cov = model.covariances[is][static_cast<size_t>(j)];
      const Eigen::LLT<Eigen::Matrix4d> llt(cov);
      if (llt.info() != Eigen::Success)
        throw ModelError("TP carry GMR: component " + std::to_string(i) + " frame " + std::to_string(j) +
                         " covariance not positive definite");
      l.precision = llt.solve(Eigen::Matrix4d::Identity());
      l.mean = model.means[is][static_cast<size_t>(j)];
    }
    comp_[is].log_prior = model.priors(i) > 0.0 ? std::log(model.priors(i)) : -std::numeric_limits<double>::infinity();
  }
  noise_var_ = options.input_noise_std * options.input_noise_std;
  fallback_log_ = -0.5 * options.fallback_sigma * options.fallback_sigma;
}

void TpCarryGmr::setFrames(const Eigen::Vector2d& start, double start_heading, const Eigen::Vector2d& goal,
                           double goal_heading) {
  if (!start.allFinite() || !goal.allFinite() || !std::isfinite(start_heading) || !std::isfinite(goal_heading))
    throw ModelError("TP carry GMR: non-finite frame");
  const Eigen::Matrix4d a0 = rotation(start_heading), a1 = rotation(goal_heading);
  Eigen::Vector4d b0 = Eigen::Vector4d::Zero(), b1 = Eigen::Vector4d::Zero();
  b0.head<2>() = start;
  b1.head<2>() = goal;
  for (size_t i = 0; i < comp_.size(); ++i) {
    const Eigen::Matrix4d l0 = a0 * start_[i].precision * a0.transpose();
    const Eigen::Matrix4d l1 = a1 * goal_[i].precision * a1.transpose();
    const Eigen::Vector4d eta = l0 * (a0 * start_[i].mean + b0) + l1 * (a1 * goal_[i].mean + b1);
    const Eigen::LLT<Eigen::Matrix4d> llt(l0 + l1);
    if (llt.info() != Eigen::Success) throw ModelError("TP carry GMR: product precision not positive definite");
    Eigen::Matrix4d sigma = llt.solve(Eigen::Matrix4d::Identity());
    sigma = 0.5 * (sigma + sigma.transpose());
    const Eigen::Vector4d mu = sigma * eta;
    Component& c = comp_[i];
    Eigen::Matrix2d s_ii = sigma.topLeftCorner<2, 2>();
    s_ii.diagonal().array() += noise_var_;
    const Eigen::LLT<Eigen::Matrix2d> lii(s_ii);
    if (lii.info() != Eigen::Success) throw ModelError("TP carry GMR: input covariance not positive definite");
    c.chol = lii.matrixL();
    // a = Sigma_OI Sigma_II^-1  <=>  Sigma_II a^T = Sigma_IO.
    c.a = lii.solve(sigma.topRightCorner<2, 2>()).transpose();
    c.mu_in = mu.head<2>();
    c.b = mu.tail<2>() - c.a * c.mu_in;
    const double log_det = 2.0 * (std::log(c.chol(0, 0)) + std::log(c.chol(1, 1)));
    c.log_norm = c.log_prior - 0.5 * (2.0 * kLog2Pi + log_det);
  }
}

QueryInfo TpCarryGmr::queryMean(const Eigen::Vector2d& x, Eigen::Vector2d& v) const {
  // As MixtureWeights::compute (learning/gmr.cpp): log-domain weights, the fallback on the nearest component when
  // every component is beyond fallback_sigma.
  QueryInfo info;
  double best = -std::numeric_limits<double>::infinity(), max_adj = best,
         min_m2 = std::numeric_limits<double>::infinity();
  constexpr int kMax = 64;  // weights on the stack (the constructor refuses more components)
  double lw[kMax];
  const int k = static_cast<int>(comp_.size());
  for (int i = 0; i < k && i < kMax; ++i) {
    const Component& c = comp_[static_cast<size_t>(i)];
    const double y0 = (x(0) - c.mu_in(0)) / c.chol(0, 0);
    const double y1 = (x(1) - c.mu_in(1) - c.chol(1, 0) * y0) / c.chol(1, 1);
    const double m2 = y0 * y0 + y1 * y1;
    lw[i] = c.log_norm - 0.5 * m2;
    best = std::max(best, lw[i]);
    max_adj = std::max(max_adj, c.log_prior - 0.5 * m2);
    if (m2 < min_m2) {
      min_m2 = m2;
      info.nearest = i;
    }
  }
  info.min_mahalanobis = std::sqrt(min_m2);
  v.setZero();
  if (!(max_adj >= fallback_log_) || !std::isfinite(best)) {
    info.fallback = true;
    const Component& c = comp_[static_cast<size_t>(info.nearest)];
    v = c.a * x + c.b;
    return info;
  }
  double sum = 0.0;
  for (int i = 0; i < k && i < kMax; ++i) {
    lw[i] = std::exp(lw[i] - best);
    sum += lw[i];
  }
  for (int i = 0; i < k && i < kMax; ++i) {
    const Component& c = comp_[static_cast<size_t>(i)];
    v += (lw[i] / sum) * (c.a * x + c.b);
  }
  return info;
}

}  // namespace cocarry::learning

#include "cocarry/learning/gmr.hpp"

#include <cmath>
#include <limits>
#include <set>
#include <string>

namespace cocarry::learning {
namespace {

constexpr double kLog2Pi = 1.8378770664093454835606594728112;

void checkSet(const std::vector<int>& set, int d, const char* what) {
  if (set.empty()) throw ModelError(std::string("GMR: empty ") + what + " set");
  std::set<int> seen;
  for (const int i : set) {
    if (i < 0 || i >= d)
      throw ModelError(std::string("GMR: ") + what + " index " + std::to_string(i) + " out of range [0, " +
                       std::to_string(d) + ")");
    if (!seen.insert(i).second) throw ModelError(std::string("GMR: duplicate ") + what + " index " + std::to_string(i));
  }
}

Eigen::MatrixXd sub(const Eigen::MatrixXd& m, const std::vector<int>& rows, const std::vector<int>& cols) {
  Eigen::MatrixXd out(rows.size(), cols.size());
  for (size_t r = 0; r < rows.size(); ++r)
    for (size_t c = 0; c < cols.size(); ++c)
      out(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = m(rows[r], cols[c]);
  return out;
}

Eigen::VectorXd sub(const Eigen::VectorXd& v, const std::vector<int>& idx) {
  Eigen::VectorXd out(idx.size());
  for (size_t i = 0; i < idx.size(); ++i) out(static_cast<Eigen::Index>(i)) = v(idx[i]);
  return out;
}

/// Sigma^II of one component, plus the query-input noise variance on its diagonal.
Eigen::MatrixXd inputCovariance(const Eigen::MatrixXd& cov, const std::vector<int>& inputs,
                                const WeightOptions& options) {
  Eigen::MatrixXd s = sub(cov, inputs, inputs);
  s.diagonal().array() += options.input_noise_std * options.input_noise_std;
  return s;
}

void checkOptions(const WeightOptions& options) {
  if (!(options.fallback_sigma > 0) || !std::isfinite(options.fallback_sigma))
    throw ModelError("GMR: fallback_sigma must be positive and finite");
  if (!(options.input_noise_std >= 0) || !std::isfinite(options.input_noise_std))
    throw ModelError("GMR: input_noise_std must be >= 0 and finite");
}

}  // namespace

MixtureWeights::MixtureWeights(const GmmModel& model, const std::vector<int>& inputs, const WeightOptions& options) {
  model.validate();
  checkOptions(options);
  checkSet(inputs, model.dim(), "input");
  const int k = model.numComponents();
  const auto ni = static_cast<Eigen::Index>(inputs.size());
  means_.resize(ni, k);
  chol_.resize(static_cast<size_t>(k));
  log_norm_.resize(k);
  log_prior_.resize(k);
  for (int c = 0; c < k; ++c) {
    const auto cs = static_cast<size_t>(c);
    means_.col(c) = sub(model.means[cs], inputs);
    const Eigen::LLT<Eigen::MatrixXd> llt(inputCovariance(model.covariances[cs], inputs, options));
    if (llt.info() != Eigen::Success)
      throw ModelError("GMR: input covariance of component " + std::to_string(c) + " not positive definite");
    chol_[cs] = llt.matrixL();
    const double log_det = 2.0 * chol_[cs].diagonal().array().log().sum();
    log_prior_(c) = model.priors(c) > 0.0 ? std::log(model.priors(c)) : -std::numeric_limits<double>::infinity();
    log_norm_(c) = log_prior_(c) - 0.5 * (static_cast<double>(ni) * kLog2Pi + log_det);
  }
  fallback_log_ = -0.5 * options.fallback_sigma * options.fallback_sigma;
  diff_.resize(ni);
  maha2_.resize(k);
}

QueryInfo MixtureWeights::compute(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> w) {
  const Eigen::Index ni = means_.rows();
  const Eigen::Index k = means_.cols();
  QueryInfo info;
  double best_logw = -std::numeric_limits<double>::infinity();
  double max_adjusted = -std::numeric_limits<double>::infinity();
  double min_maha2 = std::numeric_limits<double>::infinity();
  for (Eigen::Index c = 0; c < k; ++c) {
    const Eigen::MatrixXd& l = chol_[static_cast<size_t>(c)];
    // Forward substitution L y = x - mu; accumulate |y|^2.
    double m2 = 0.0;
    for (Eigen::Index i = 0; i < ni; ++i) {
      double s = x(i) - means_(i, c);
      for (Eigen::Index j = 0; j < i; ++j) s -= l(i, j) * diff_(j);
      const double y = s / l(i, i);
      diff_(i) = y;
      m2 += y * y;
    }
    maha2_(c) = m2;
    const double lw = log_norm_(c) - 0.5 * m2;
    w(c) = lw;
    best_logw = std::max(best_logw, lw);
    max_adjusted = std::max(max_adjusted, log_prior_(c) - 0.5 * m2);
    if (m2 < min_maha2) {
      min_maha2 = m2;
      info.nearest = static_cast<int>(c);
    }
  }
  info.min_mahalanobis = std::sqrt(min_maha2);
  if (!(max_adjusted >= fallback_log_) || !std::isfinite(best_logw)) {
    info.fallback = true;
    w.setZero();
    w(info.nearest) = 1.0;
    return info;
  }
  double sum = 0.0;
  for (Eigen::Index c = 0; c < k; ++c) {
    const double e = std::exp(w(c) - best_logw);
    w(c) = e;
    sum += e;
  }
  const double inv = 1.0 / sum;
  for (Eigen::Index c = 0; c < k; ++c) w(c) *= inv;
  return info;
}

Gmr::Gmr(const GmmModel& model, const std::vector<int>& inputs, const std::vector<int>& outputs,
         const WeightOptions& options)
    : weights_(model, inputs, options) {
  checkSet(outputs, model.dim(), "output");
  for (const int o : outputs)
    for (const int i : inputs)
      if (o == i) throw ModelError("GMR: dimension " + std::to_string(o) + " is both input and output");
  const int k = model.numComponents();
  const auto no = static_cast<Eigen::Index>(outputs.size());
  a_.resize(static_cast<size_t>(k));
  c_.resize(static_cast<size_t>(k));
  b_.resize(no, k);
  for (int c = 0; c < k; ++c) {
    const auto cs = static_cast<size_t>(c);
    const Eigen::MatrixXd& cov = model.covariances[cs];
    const Eigen::LLT<Eigen::MatrixXd> llt(inputCovariance(cov, inputs, options));
    const Eigen::MatrixXd s_io = sub(cov, inputs, outputs);
    // A = Sigma_OI Sigma_II^-1  <=>  Sigma_II A^T = Sigma_IO (Sigma_II symmetric).
    a_[cs] = llt.solve(s_io).transpose();
    b_.col(c) = sub(model.means[cs], outputs) - a_[cs] * sub(model.means[cs], inputs);
    Eigen::MatrixXd cc = sub(cov, outputs, outputs) - a_[cs] * s_io;
    c_[cs] = 0.5 * (cc + cc.transpose());
  }
  w_.resize(k);
  m_.resize(no, k);
}

QueryInfo Gmr::queryMean(const Eigen::Ref<const Eigen::VectorXd>& in, Eigen::Ref<Eigen::VectorXd> out_mean) {
  const QueryInfo info = weights_.compute(in, w_);
  const Eigen::Index no = b_.rows();
  const Eigen::Index ni = in.size();
  const Eigen::Index k = b_.cols();
  out_mean.setZero();
  for (Eigen::Index c = 0; c < k; ++c) {
    const Eigen::MatrixXd& a = a_[static_cast<size_t>(c)];
    const double wc = w_(c);
    for (Eigen::Index o = 0; o < no; ++o) {
      double v = b_(o, c);
      for (Eigen::Index i = 0; i < ni; ++i) v += a(o, i) * in(i);
      m_(o, c) = v;
      out_mean(o) += wc * v;
    }
  }
  return info;
}

QueryInfo Gmr::query(const Eigen::Ref<const Eigen::VectorXd>& in, Eigen::Ref<Eigen::VectorXd> out_mean,
                     Eigen::Ref<Eigen::MatrixXd> out_cov) {
  const QueryInfo info = queryMean(in, out_mean);
  const Eigen::Index no = b_.rows();
  const Eigen::Index k = b_.cols();
  out_cov.setZero();
  for (Eigen::Index c = 0; c < k; ++c) {
    const double wc = w_(c);
    if (wc == 0.0) continue;
    const Eigen::MatrixXd& cc = c_[static_cast<size_t>(c)];
    for (Eigen::Index q = 0; q < no; ++q) {
      const double dq = m_(q, c) - out_mean(q);
      for (Eigen::Index p = 0; p < no; ++p) out_cov(p, q) += wc * (cc(p, q) + (m_(p, c) - out_mean(p)) * dq);
    }
  }
  return info;
}

}  // namespace cocarry::learning

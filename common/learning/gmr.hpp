#pragma once
// Gaussian mixture regression (GMR) and the input-space mixture weights h_k(x) it is built on.
//
// Both classes are constructed once from a model (all factorisations done there) and then queried
// without any heap allocation (preallocated workspace). Queries are therefore NOT thread-safe: use one
// object per thread. Inputs/outputs are in the model's original units.
#include <Eigen/Dense>
#include <vector>

#include "cocarry/learning/gmm.hpp"

namespace cocarry::learning {

struct WeightOptions {
  /// Fallback threshold [standard deviations]: if every component is farther than this (Mahalanobis
  /// distance in the input marginal, prior-adjusted: log pi_k - 0.5 d_k^2 < log(1) - 0.5 * fallback_sigma^2,
  /// i.e. all unnormalised log-weights without the determinant term fall below -fallback_sigma^2 / 2),
  /// the query is "far from every component" and the weights are one-hot on the component nearest in
  /// Mahalanobis distance.
  double fallback_sigma = 20.0;
  /// Query-input noise [input units, standard deviation per input]: the input covariances become
  /// Sigma_k^II + input_noise_std^2 I in the weights and in the regression (the conditional of a GMM whose
  /// query is known only to this accuracy; Tikhonov regularisation of A_k = Sigma_OI Sigma_II^-1).
  /// Demonstrations that are almost one-dimensional curves give components so thin across the path that
  /// A_k turns a centimetre of sideways offset into a large output; this bounds that gain. 0: plain GMR.
  double input_noise_std = 0.0;
};

/// Information about one weight computation / GMR query.
struct QueryInfo {
  bool fallback = false;         ///< true if the far-query fallback (nearest component) was used
  int nearest = -1;              ///< component nearest in Mahalanobis distance
  double min_mahalanobis = 0.0;  ///< its Mahalanobis distance [sigma]
};

/// Mixture weights over an input subset: h_k(x) = pi_k N(x | mu_k^I, Sigma_k^II) / sum_j (...),
/// computed in the log domain from Cholesky factors precomputed at construction.
class MixtureWeights {
 public:
  /// `inputs`: model dimension indices used (non-empty, unique, in range). Throws ModelError otherwise.
  MixtureWeights(const GmmModel& model, const std::vector<int>& inputs, const WeightOptions& options = {});

  /// Writes the K weights for input x (size |inputs|, original units) into w (size K). No allocation.
  QueryInfo compute(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> w);

  int numInputs() const { return static_cast<int>(means_.rows()); }
  int numComponents() const { return static_cast<int>(means_.cols()); }
  const Eigen::MatrixXd& inputMeans() const { return means_; }  ///< |I| x K

 private:
  Eigen::MatrixXd means_;              // |I| x K
  std::vector<Eigen::MatrixXd> chol_;  // lower Cholesky factors of Sigma_k^II
  Eigen::VectorXd log_norm_;           // log pi_k - 0.5 (|I| log 2pi + log det Sigma_k^II)
  Eigen::VectorXd log_prior_;
  double fallback_log_;    // -0.5 fallback_sigma^2
  Eigen::VectorXd diff_;   // workspace |I|
  Eigen::VectorXd maha2_;  // workspace K
};

/// GMR: conditional p(x_O | x_I) of a GMM as a mixture; returns its mean and covariance.
/// Per component: A_k = Sigma_OI Sigma_II^-1 (via Cholesky solves), b_k = mu_O - A_k mu_I,
/// C_k = Sigma_OO - A_k Sigma_IO. Mean = sum_k h_k (A_k x + b_k);
/// Cov = sum_k h_k (C_k + (m_k - mean)(m_k - mean)^T) (law of total covariance, centred form).
class Gmr {
 public:
  /// inputs, outputs: disjoint, non-empty model dimension index sets. Throws ModelError otherwise.
  Gmr(const GmmModel& model, const std::vector<int>& inputs, const std::vector<int>& outputs,
      const WeightOptions& options = {});

  /// Conditional mean (size |O|) and covariance (|O| x |O|) at input `in` (size |I|). No allocation.
  QueryInfo query(const Eigen::Ref<const Eigen::VectorXd>& in, Eigen::Ref<Eigen::VectorXd> out_mean,
                  Eigen::Ref<Eigen::MatrixXd> out_cov);
  /// Conditional mean only (faster). No allocation.
  QueryInfo queryMean(const Eigen::Ref<const Eigen::VectorXd>& in, Eigen::Ref<Eigen::VectorXd> out_mean);

  int numInputs() const { return weights_.numInputs(); }
  int numOutputs() const { return static_cast<int>(b_.rows()); }
  /// Weights h_k of the last query.
  const Eigen::VectorXd& lastWeights() const { return w_; }

 private:
  MixtureWeights weights_;
  std::vector<Eigen::MatrixXd> a_;  // |O| x |I| regression matrices
  Eigen::MatrixXd b_;               // |O| x K offsets
  std::vector<Eigen::MatrixXd> c_;  // |O| x |O| conditional covariances
  Eigen::VectorXd w_;               // workspace K
  Eigen::MatrixXd m_;               // workspace |O| x K, per-component conditional means
};

}  // namespace cocarry::learning

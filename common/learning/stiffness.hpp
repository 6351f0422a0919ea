#pragma once
// Impedance (stiffness) learning for lifting/lowering, eqs. (8)-(10), in two forms:
//   biased (the default):  f_s(x) = sum_k w_k(x) (mu_k^f + K_k (mu_k^x - x))   (mu_k^f: component k's mean force)
//   the paper's eq. (9):   f_s(x) = sum_k w_k(x) K_k (mu_k^x - x),
// w_k(x) = GMM responsibilities from the position dims only, one scalar stiffness K_k per component
// applied along each of the p force dims (p = number of position dims).
#include <Eigen/Dense>
#include <vector>

#include "cocarry/learning/gmm.hpp"
#include "cocarry/learning/gmr.hpp"

namespace cocarry::learning {

struct StiffnessOptions {
  /// Fit the biased form f = sum_k w_k (mu_k^f + K_k (mu_k^x - x)): K is fitted to f - sum_k w_k mu_k^f, where
  /// mu_k^f are the components' means over `force_dims` (required then). The paper's form (false) cannot produce a
  /// force of one sign over the data: each attractor term changes sign at its mean, so for a demonstration whose
  /// force is weight support least squares leaves f ~ 0 (tests/lfd/test_training.cpp asserts both).
  bool biased = false;
  std::vector<int> force_dims;
  bool non_negative = true;  ///< constrain K >= 0 (Lawson-Hanson NNLS), else unconstrained least squares
  /// Singular values below rank_tol * sigma_max are treated as zero (unconstrained solve, rank report).
  double rank_tol = 1e-12;
};

struct StiffnessResult {
  Eigen::VectorXd stiffness;      ///< K_k per component [force unit / position unit, e.g. N/m]
  double condition_number = 0.0;  ///< sigma_max / sigma_min of Phi (inf if rank deficient)
  int rank = 0;                   ///< numerical rank of Phi
  double residual_rms = 0.0;      ///< RMS of Phi K - f over all rows [force unit]
  int num_clamped = 0;            ///< components held at 0 by the non-negativity constraint
};

/// Phi (N*p x K): row (n, j) = [w_n1 (mu_1^j - x_nj), ..., w_nK (mu_K^j - x_nj)], rows ordered sample
/// major (n*p + j). positions: N x p (original units); weights w_nk from the position marginal.
Eigen::MatrixXd stiffnessDesignMatrix(const GmmModel& model, const std::vector<int>& position_dims,
                                      const Eigen::MatrixXd& positions);

/// Estimates K by least squares Phi K = f (QR reduction, then complete orthogonal decomposition or
/// NNLS on the small triangular system; never the normal equations). positions, forces: N x p, with
/// p = |position_dims| (the force dims are given as separate columns in the same order).
StiffnessResult estimateStiffness(const GmmModel& model, const std::vector<int>& position_dims,
                                  const Eigen::MatrixXd& positions, const Eigen::MatrixXd& forces,
                                  const StiffnessOptions& options = {});

/// Non-negative least squares min ||A x - b||, x >= 0 (Lawson-Hanson active set).
Eigen::VectorXd nnls(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, int max_iterations = -1);

/// Force field of a learnt impedance model; weights precomputed, evaluation allocation-free.
class ImpedanceModel {
 public:
  /// Uses model.inputs as position dims and model.stiffness (size K) unless given explicitly.
  /// model.impedance_form selects the biased form (force means over model.outputs).
  explicit ImpedanceModel(const GmmModel& model, const WeightOptions& options = {});
  ImpedanceModel(const GmmModel& model, const std::vector<int>& position_dims, const Eigen::VectorXd& stiffness,
                 const WeightOptions& options = {});

  /// f_est(x) = sum_k w_k(x) (mu_k^f + K_k (mu_k^x - x)), mu_k^f = 0 for the paper's form; x and f of size p
  /// (position units -> force units).
  QueryInfo force(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> f);
  /// Batch version: positions N x p -> forces N x p.
  Eigen::MatrixXd forces(const Eigen::MatrixXd& positions);

 private:
  MixtureWeights weights_;
  Eigen::VectorXd stiffness_;
  Eigen::VectorXd w_;
  Eigen::MatrixXd force_means_;  // p x K (biased form), empty for the paper's form
};

}  // namespace cocarry::learning

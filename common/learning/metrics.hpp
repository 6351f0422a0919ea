#pragma once
// Reproduction error metrics as reported in the paper.
#include <Eigen/Dense>

namespace cocarry::learning {

struct ErrorMetrics {
  double mae = 0.0;          ///< mean absolute error [units of the signal]
  double max_abs_ref = 0.0;  ///< max |reference| [units of the signal]
  double mae_percent = 0.0;  ///< 100 * mae / max_abs_ref [%] (0 if the reference is all zero)
};

/// Mean absolute error over all elements of reference - estimate (same shape, non-empty).
double meanAbsoluteError(const Eigen::Ref<const Eigen::MatrixXd>& reference,
                         const Eigen::Ref<const Eigen::MatrixXd>& estimate);
/// MAE as a percentage of max |reference| (0 if the reference is identically zero).
double maePercentOfMax(const Eigen::Ref<const Eigen::MatrixXd>& reference,
                       const Eigen::Ref<const Eigen::MatrixXd>& estimate);
/// Both, plus max |reference|. Throws std::invalid_argument on shape mismatch or empty input.
ErrorMetrics errorMetrics(const Eigen::Ref<const Eigen::MatrixXd>& reference,
                          const Eigen::Ref<const Eigen::MatrixXd>& estimate);

}  // namespace cocarry::learning

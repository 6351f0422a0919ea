#include "cocarry/learning/metrics.hpp"

#include <stdexcept>

namespace cocarry::learning {

ErrorMetrics errorMetrics(const Eigen::Ref<const Eigen::MatrixXd>& reference,
                          const Eigen::Ref<const Eigen::MatrixXd>& estimate) {
  if (reference.rows() != estimate.rows() || reference.cols() != estimate.cols())
    throw std::invalid_argument("errorMetrics: reference and estimate differ in shape");
  if (reference.size() == 0) throw std::invalid_argument("errorMetrics: empty input");
  ErrorMetrics m;
  m.mae = (reference - estimate).cwiseAbs().mean();
  m.max_abs_ref = reference.cwiseAbs().maxCoeff();
  m.mae_percent = m.max_abs_ref > 0.0 ? 100.0 * m.mae / m.max_abs_ref : 0.0;
  return m;
}

double meanAbsoluteError(const Eigen::Ref<const Eigen::MatrixXd>& reference,
                         const Eigen::Ref<const Eigen::MatrixXd>& estimate) {
  return errorMetrics(reference, estimate).mae;
}

double maePercentOfMax(const Eigen::Ref<const Eigen::MatrixXd>& reference,
                       const Eigen::Ref<const Eigen::MatrixXd>& estimate) {
  return errorMetrics(reference, estimate).mae_percent;
}

}  // namespace cocarry::learning

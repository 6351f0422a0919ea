#include <gtest/gtest.h>

#include "cocarry/learning/metrics.hpp"

namespace cocarry::learning {
namespace {

TEST(Metrics, MaeAndPercentOfMax) {
  Eigen::MatrixXd ref(2, 2), est(2, 2);
  ref << 1.0, -4.0, 2.0, 0.0;
  est << 1.5, -3.0, 2.0, -0.5;
  const ErrorMetrics m = errorMetrics(ref, est);
  EXPECT_DOUBLE_EQ(m.mae, (0.5 + 1.0 + 0.0 + 0.5) / 4.0);
  EXPECT_DOUBLE_EQ(m.max_abs_ref, 4.0);
  EXPECT_DOUBLE_EQ(m.mae_percent, 100.0 * 0.5 / 4.0);
  EXPECT_DOUBLE_EQ(meanAbsoluteError(ref, est), 0.5);
  EXPECT_DOUBLE_EQ(maePercentOfMax(ref, est), 12.5);
  EXPECT_EQ(maePercentOfMax(Eigen::MatrixXd::Zero(2, 2), Eigen::MatrixXd::Ones(2, 2)), 0.0);
  EXPECT_THROW(errorMetrics(ref, Eigen::MatrixXd::Zero(3, 2)), std::invalid_argument);
}

}  // namespace
}  // namespace cocarry::learning

#include <gtest/gtest.h>

#include "test_util.hpp"

using namespace cocarry;

namespace {
// Flange pose in the task frame as a function of the 11 WMM coordinates, with the platform pose obtained by
// integrating the wheel angles from a given start pose (for small changes, exact to first order).
Eigen::Isometry3d flangeOf(const WmmKinematics& k, const PlatformPose& p, const Vector7d& q) {
  return k.flangeWorld(p, q);
}
}  // namespace

TEST(Mecanum, NullModeIsWheelFighting) {
  const Mecanum m(test::model().wheels);
  EXPECT_LT((m.forwardMatrix() * Eigen::Vector4d(1, 1, -1, -1)).norm(), 1e-15);
  Eigen::JacobiSVD<Matrix3x4d> svd(m.forwardMatrix());
  EXPECT_EQ(svd.rank(), 3);
  EXPECT_LT((m.forwardMatrix() * m.inverseMatrix() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  // robot-facts: r/4 = 0.01905, r/(4(a+b)) = 0.0381
  EXPECT_NEAR(m.forwardMatrix()(0, 0), 0.01905, 1e-12);
  EXPECT_NEAR(m.forwardMatrix()(2, 1), 0.0381, 1e-12);
}

TEST(WmmKinematics, JacobianMatchesCentralDifferencesAt100RandomConfigurations) {
  const WmmKinematics k(test::model());
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ux(-2, 2), uyaw(-M_PI, M_PI);
  const double h = 1e-6;
  for (int trial = 0; trial < 100; ++trial) {
    const PlatformPose p{ux(rng), ux(rng), uyaw(rng)};
    const Vector7d q = test::randomArm(rng);
    WmmState s;
    k.compute(p, q, s);
    for (int c = 0; c < kNumInputs; ++c) {
      Eigen::Isometry3d tp, tm;
      if (c < kNumWheels) {
        Eigen::Vector4d w = Eigen::Vector4d::Zero();
        w[c] = 1.0;
        tp = flangeOf(k, k.integratePlatform(p, w, h), q);
        tm = flangeOf(k, k.integratePlatform(p, -w, h), q);
      } else {
        Vector7d qp = q, qm = q;
        qp[c - 4] += h;
        qm[c - 4] -= h;
        tp = flangeOf(k, p, qp);
        tm = flangeOf(k, p, qm);
      }
      const Eigen::Vector3d dv = (tp.translation() - tm.translation()) / (2 * h);
      const Eigen::Matrix3d dr = (tp.linear() * tm.linear().transpose() - Eigen::Matrix3d::Identity()) / (2 * h);
      const Eigen::Vector3d dw(0.5 * (dr(2, 1) - dr(1, 2)), 0.5 * (dr(0, 2) - dr(2, 0)), 0.5 * (dr(1, 0) - dr(0, 1)));
      ASSERT_LT((s.jacobian.block<3, 1>(0, c) - dv).norm(), 1e-6) << "trial " << trial << " input " << c;
      ASSERT_LT((s.jacobian.block<3, 1>(3, c) - dw).norm(), 1e-6) << "trial " << trial << " input " << c;
    }
    // Structural null vector: wheel fighting moves nothing.
    Vector11d n = Vector11d::Zero();
    n.head<4>() << 1, 1, -1, -1;
    ASSERT_LT((s.jacobian * n).norm(), 1e-12);
  }
}

TEST(WmmKinematics, IntegratePlatformIsExactForAConstantTwist) {
  const WmmKinematics k(test::model());
  const Eigen::Vector4d w = k.mecanum().inverseMatrix() * Eigen::Vector3d(0.3, 0.1, 0.5);
  PlatformPose p;
  for (int i = 0; i < 1000; ++i) p = k.integratePlatform(p, w, 1e-3);
  const PlatformPose one = k.integratePlatform(PlatformPose{}, w, 1.0);
  EXPECT_NEAR(p.x, one.x, 1e-12);
  EXPECT_NEAR(p.y, one.y, 1e-12);
  EXPECT_NEAR(p.yaw, 0.5, 1e-12);
}

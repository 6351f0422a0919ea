#include <gtest/gtest.h>

#include <random>

#include "cocarry/sim/inertia.hpp"

using namespace cocarry;
using namespace cocarry::sim;

TEST(Inertia, PrincipalAxesReconstructTheTensorWithAProperRotation) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Matrix3d r = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    const Eigen::Vector3d d(0.001 + std::abs(u(rng)) * 0.01, 0.001 + std::abs(u(rng)) * 0.01,
                            0.001 + std::abs(u(rng)) * 0.01);
    const Eigen::Matrix3d i = r * d.asDiagonal() * r.transpose();
    const PrincipalInertia p = principalAxes(i, "trial");
    EXPECT_NEAR(p.axes.determinant(), 1.0, 1e-12);
    EXPECT_LT((p.axes * p.moments.asDiagonal() * p.axes.transpose() - i).cwiseAbs().maxCoeff(), 1e-15);
  }
}

TEST(Inertia, UrdfLinkWithProductsOfInertia) {
  // half_arm_1_link of the Gen3: iyz = -0.000691 is not negligible against iyy = 0.001072.
  Eigen::Matrix3d i;
  i << 0.011088, 5e-6, 0, 5e-6, 0.001072, -0.000691, 0, -0.000691, 0.011255;
  const PrincipalInertia p = principalAxes(i, "half_arm_1_link");
  EXPECT_LT((p.axes * p.moments.asDiagonal() * p.axes.transpose() - i).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_NEAR(p.moments.sum(), i.trace(), 1e-15);
  EXPECT_LT(p.moments[0], 0.001072);  // the off-diagonal term moves the smallest moment
}

TEST(Inertia, LumpingUsesTheParallelAxisTheorem) {
  PointMass a, b;
  a.mass = 2.0;
  a.com = Eigen::Vector3d(1, 0, 0);
  b.mass = 2.0;
  b.com = Eigen::Vector3d(-1, 0, 0);
  const PointMass c = combined(a, b);
  EXPECT_DOUBLE_EQ(c.mass, 4.0);
  EXPECT_LT(c.com.norm(), 1e-15);
  EXPECT_NEAR(c.inertia(0, 0), 0.0, 1e-15);
  EXPECT_NEAR(c.inertia(1, 1), 4.0, 1e-15);  // sum m d^2
  EXPECT_NEAR(c.inertia(2, 2), 4.0, 1e-15);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(0, 0, 1);
  t.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const PointMass ct = transformed(c, t);
  EXPECT_LT((ct.com - Eigen::Vector3d(0, 0, 1)).norm(), 1e-15);
  EXPECT_NEAR(ct.inertia(0, 0), 4.0, 1e-14);
  EXPECT_NEAR(ct.inertia(1, 1), 0.0, 1e-14);
}

TEST(Inertia, RejectsBadTensors) {
  Eigen::Matrix3d i = Eigen::Matrix3d::Identity();
  i(0, 1) = 0.5;
  EXPECT_THROW(principalAxes(i, "x"), ModelError);
  Eigen::Matrix3d n = -Eigen::Matrix3d::Identity();
  EXPECT_THROW(principalAxes(n, "x"), ModelError);
  Eigen::Matrix3d f = Eigen::Matrix3d::Identity();
  f(2, 2) = std::nan("");
  EXPECT_THROW(principalAxes(f, "x"), ModelError);
}

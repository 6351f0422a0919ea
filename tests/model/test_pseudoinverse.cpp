#include <gtest/gtest.h>

#include "cocarry/model/pseudoinverse.hpp"
#include "test_util.hpp"

using namespace cocarry;

TEST(WeightedPinv, PenroseConditionsAndWeightedMinimumNorm) {
  const WmmKinematics k(test::model());
  std::mt19937_64 rng(3);
  Vector11d w;
  w << 0.1, 0.1, 0.1, 0.1, 1, 1, 1, 1, 2, 2, 2;
  for (int trial = 0; trial < 100; ++trial) {
    WmmState s;
    k.compute(PlatformPose{0.3, -0.2, 0.4}, test::randomArm(rng), s);
    Eigen::Matrix<double, 11, 6> jp;
    const PinvResult r = weightedPinv<6, 11>(s.jacobian, w, PinvOptions{}, jp);
    if (r.lambda2 > 0) continue;  // near-singular samples are damped on purpose
    EXPECT_LT((s.jacobian * jp * s.jacobian - s.jacobian).norm(), 1e-9);
    EXPECT_LT((jp * s.jacobian * jp - jp).norm(), 1e-9);
    // Weighted minimum norm: the solution is W-orthogonal to the null space, so adding any null-space motion
    // can only increase v^T W v.
    const Vector6d xd = Vector6d::Random();
    const Vector11d v = jp * xd;
    const Matrix11d n = Matrix11d::Identity() - jp * s.jacobian;
    const Vector11d z = n * Vector11d::Random();
    EXPECT_NEAR(v.dot(w.asDiagonal() * z), 0.0, 1e-9);
    EXPECT_LT((s.jacobian * z).norm(), 1e-9);
    // The wheel-fighting mode is never in the solution.
    Vector11d f = Vector11d::Zero();
    f.head<4>() << 1, 1, -1, -1;
    EXPECT_NEAR(f.dot(v), 0.0, 1e-9);
  }
}

TEST(WeightedPinv, StaysBoundedAtASingularity) {
  // Arm stretched straight: joints 2, 4, 6 at 0 is singular for the arm alone (3x7 linear part).
  const ArmKinematics arm(test::model());
  ArmState s;
  arm.forward(Vector7d::Zero(), s);
  const Matrix3x7d jv = arm.flangeJacobian(s).topRows<3>();
  Eigen::Matrix<double, 7, 3> jp;
  const PinvOptions opt{0.04, 0.04};
  const PinvResult r = weightedPinv<3, 7>(jv, Vector7d::Ones(), opt, jp);
  EXPECT_LT(r.sigma_min, 1e-9);
  EXPECT_NEAR(r.lambda2, opt.lambda_max * opt.lambda_max, 1e-12);
  // For s_min -> 0 the gain along that direction is s / (s^2 + lambda^2) <= 1 / (2 lambda).
  Eigen::JacobiSVD<Eigen::Matrix<double, 7, 3>> svd(jp);
  EXPECT_LE(svd.singularValues()(0), 1.0 / (2 * opt.lambda_max) + 1e-9);
  EXPECT_TRUE(jp.allFinite());
}

TEST(WeightedPinv, CholeskyThresholdTestGivesTheSamePseudoinverseAsTheEigensolve) {
  // Configurations from well-conditioned to singular (joints 2, 4, 6 pulled towards the stretched arm), so that the
  // damping threshold is crossed. The fast path decides s_min >= epsilon by a Cholesky factorisation of
  // J W^-1 J^T - epsilon^2 I; J# must equal the one with the exact s_min to rounding (1e-12 relative: 6x6
  // factorisations of a matrix with entries ~1 and condition <= 1 / epsilon^2 = 2500).
  const WmmKinematics k(test::model());
  std::mt19937_64 rng(8);
  const Vector7d w = (Vector7d() << 1, 1, 1, 1, 2, 2, 2).finished();
  int damped = 0, undamped = 0;
  for (int trial = 0; trial < 200; ++trial) {
    Vector7d q = test::randomArm(rng);
    const double shrink = std::pow(10.0, -4.0 * (trial % 10) / 9.0);  // 1 .. 1e-4
    q[1] *= shrink;
    q[3] *= shrink;
    q[5] *= shrink;
    WmmState s;
    k.compute(PlatformPose{}, q, s);
    Eigen::Matrix<double, 7, 6> jf, je;  // the arm alone (6x7): the stretched arm is singular
    const PinvResult rf = weightedPinv<6, 7>(s.arm_jacobian_base, w, PinvOptions{}, jf);
    const PinvResult re = weightedPinv<6, 7>(s.arm_jacobian_base, w, PinvOptions{}, je, true);
    EXPECT_LT((jf - je).norm(), 1e-12 * std::max(1.0, je.norm())) << "trial " << trial;
    EXPECT_NEAR(rf.lambda2, re.lambda2, 1e-15);
    if (re.sigma_min < PinvOptions{}.epsilon) {
      ++damped;
      EXPECT_EQ(rf.sigma_min, re.sigma_min);
    } else {
      ++undamped;
      EXPECT_EQ(rf.sigma_min, PinvOptions{}.epsilon);
    }
  }
  EXPECT_GT(damped, 0);
  EXPECT_GT(undamped, 0);
}

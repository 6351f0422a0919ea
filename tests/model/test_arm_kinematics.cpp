#include <gtest/gtest.h>

#include <limits>
#include <vector>

#include "cocarry/model/fast_trig.hpp"

#include "test_util.hpp"

using namespace cocarry;

TEST(ArmKinematics, FlangeAtQ0MatchesThePaper) {
  const ArmKinematics arm(test::model());
  const Eigen::Isometry3d t = arm.flangePose(test::q0Arm());
  // robot-facts: URDF FK (0.64005, -0.02485, 0.32997); the paper's x0 = (0.640, -0.025, 0.332) within 5 mm.
  EXPECT_NEAR(t.translation().x(), 0.64005, 1e-4);
  EXPECT_NEAR(t.translation().y(), -0.02485, 1e-4);
  EXPECT_NEAR(t.translation().z(), 0.32997, 1e-4);
  EXPECT_LT((t.translation() - Eigen::Vector3d(0.640, -0.025, 0.332)).norm(), 5e-3);
  // Approach axis z = +x_base, x = -z_base.
  EXPECT_NEAR(t.linear().col(2).dot(Eigen::Vector3d::UnitX()), 1.0, 1e-6);
  EXPECT_NEAR(t.linear().col(0).dot(-Eigen::Vector3d::UnitZ()), 1.0, 1e-6);
}

TEST(ArmKinematics, JacobianMatchesCentralDifferencesAt100RandomConfigurations) {
  const ArmKinematics arm(test::model());
  std::mt19937_64 rng(42);
  const double h = 1e-6;
  for (int trial = 0; trial < 100; ++trial) {
    const Vector7d q = test::randomArm(rng);
    ArmState s;
    arm.forward(q, s);
    const Matrix6x7d j = arm.flangeJacobian(s);
    for (int i = 0; i < kNumArmJoints; ++i) {
      Vector7d qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      const Eigen::Isometry3d tp = arm.flangePose(qp), tm = arm.flangePose(qm);
      const Eigen::Vector3d dv = (tp.translation() - tm.translation()) / (2 * h);
      // Angular: R_dot R^T ~ (R+ R-^T - I) / 2h (skew part)
      const Eigen::Matrix3d dr = (tp.linear() * tm.linear().transpose() - Eigen::Matrix3d::Identity()) / (2 * h);
      const Eigen::Vector3d dw(0.5 * (dr(2, 1) - dr(1, 2)), 0.5 * (dr(0, 2) - dr(2, 0)), 0.5 * (dr(1, 0) - dr(0, 1)));
      ASSERT_LT((j.block<3, 1>(0, i) - dv).norm(), 1e-6) << "trial " << trial << " joint " << i;
      ASSERT_LT((j.block<3, 1>(3, i) - dw).norm(), 1e-6) << "trial " << trial << " joint " << i;
    }
  }
}

TEST(ArmKinematics, GravityAtQ0MatchesTheReferenceStatics) {
  const ArmKinematics arm(test::model());
  // robot-facts section 5 (arm only, no vision): (0, -15.03, 0.24, -4.04, 0, -0.76, 0) N m, 1 kg at flange adds
  // J_v^T e_z * 9.81.
  const Vector7d tau = arm.gravityTorques(test::q0Arm(), GravityOptions{false, 0.0, 9.81});
  const Vector7d ref = (Vector7d() << 0, -15.03, 0.24, -4.04, 0.00, -0.76, 0).finished();
  EXPECT_LT((tau - ref).cwiseAbs().maxCoeff(), 0.006);
}

namespace {
double potentialEnergy(const ArmKinematics& arm, const Vector7d& q, const GravityOptions& opt) {
  ArmState s;
  arm.forward(q, s);
  double u = 0;
  for (int i = 0; i < kNumArmJoints; ++i) {
    const auto& l = arm.model().joints[i].link;
    u += l.mass * opt.g * (s.link_pose[i] * l.com).z();
  }
  if (opt.include_tool)
    for (const auto& b : arm.model().tool_bodies) u += b.second.mass * opt.g * (s.link_pose[6] * b.second.com).z();
  u += opt.payload_kg * opt.g * s.tool.translation().z();
  return u;
}
}  // namespace

TEST(ArmKinematics, GravityIsTheGradientOfPotentialEnergy) {
  const ArmKinematics arm(test::model());
  std::mt19937_64 rng(7);
  const GravityOptions opt{true, 2.5, 9.81};
  const double h = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    const Vector7d q = test::randomArm(rng);
    const Vector7d tau = arm.gravityTorques(q, opt);
    for (int i = 0; i < kNumArmJoints; ++i) {
      Vector7d qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      const double du = (potentialEnergy(arm, qp, opt) - potentialEnergy(arm, qm, opt)) / (2 * h);
      ASSERT_NEAR(tau[i], du, 1e-6) << "trial " << trial << " joint " << i;
    }
  }
}

TEST(ArmKinematics, PayloadTorqueIsJacobianTransposeOfItsWeight) {
  const ArmKinematics arm(test::model());
  ArmState s;
  arm.forward(test::q0Arm(), s);
  const GravityOptions with{true, 3.0, 9.81}, without{true, 0.0, 9.81};
  const Vector7d d = arm.gravityTorques(s, with) - arm.gravityTorques(s, without);
  const Matrix6x7d jt = arm.pointJacobian(s, s.tool.translation());
  const Vector7d expected = jt.topRows<3>().transpose() * Eigen::Vector3d(0, 0, 3.0 * 9.81);
  EXPECT_LT((d - expected).norm(), 1e-12);
}

TEST(FastSinCos, AgreesWithLibmToAFewUlp) {
  // Reduction error ~ |n| 2^-86 plus kernel error < 1 ulp plus libm's own < 1 ulp: 4 eps absolute for results of
  // magnitude <= 1. Covers the joint range, many turns of a continuous joint, quadrant boundaries, the fallback.
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  std::vector<double> xs{0.0, -0.0, M_PI / 4, M_PI / 2, M_PI, -M_PI, 3 * M_PI / 2, 2 * M_PI, 1e-300, 1e4, -9.9e4, 2e5};
  for (int i = 0; i < 20000; ++i) xs.push_back(u(rng));
  for (const double x : xs) {
    double s = 0, c = 0;
    fastSinCos(x, s, c);
    EXPECT_NEAR(s, std::sin(x), 4 * std::numeric_limits<double>::epsilon()) << x;
    EXPECT_NEAR(c, std::cos(x), 4 * std::numeric_limits<double>::epsilon()) << x;
  }
}

namespace {
// The URDF chain composed directly, as the URDF states it: T_i = T_{i-1} origin_i Rot(axis_i, q_i); the flange is
// T_6 last_link_to_flange; Jacobian columns (z_i x (p_f - p_i), z_i) with z_i, p_i the joint axes and origins.
void urdfChain(const RobotModel& m, const Vector7d& q, Eigen::Isometry3d& flange, Matrix6x7d& j) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  std::array<Eigen::Vector3d, kNumArmJoints> z, p;
  for (int i = 0; i < kNumArmJoints; ++i) {
    t = t * m.joints[i].origin;
    p[i] = t.translation();
    z[i] = t.linear() * m.joints[i].axis;
    t = t * Eigen::AngleAxisd(q[i], m.joints[i].axis);
  }
  flange = t * m.last_link_to_flange;
  for (int i = 0; i < kNumArmJoints; ++i) {
    j.block<3, 1>(0, i) = z[i].cross(flange.translation() - p[i]);
    j.block<3, 1>(3, i) = z[i];
  }
}
}  // namespace

TEST(ArmKinematics, FastFlangeJacobianEqualsTheFullPathAndTheUrdfChain) {
  // Both paths and the direct chain are the same products in a different order: every entry is O(1) m or O(1), the
  // chain has 7 joints of a few products each, so the rounding differences are ~100 eps ~ 2e-14; 1e-12 bounds them.
  // The second model turns some joint axes off z (y, -z, oblique) to exercise the general axis frames A_i != I.
  RobotModel turned = test::model();
  turned.joints[1].axis = Eigen::Vector3d::UnitY();
  turned.joints[3].axis = -Eigen::Vector3d::UnitZ();
  turned.joints[4].axis = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  turned.joints[6].axis = -Eigen::Vector3d::UnitX();
  for (const RobotModel* m : std::vector<const RobotModel*>{&test::model(), &turned}) {
    const ArmKinematics arm(*m);
    std::mt19937_64 rng(17);
    for (int trial = 0; trial < 500; ++trial) {
      const Vector7d q = test::randomArm(rng);
      Eigen::Isometry3d fast_flange, urdf_flange;
      Matrix6x7d fast_j, urdf_j;
      arm.flangePoseAndJacobian(q, fast_flange, fast_j);
      ArmState s;
      arm.forward(q, s);
      const Matrix6x7d full_j = arm.flangeJacobian(s);
      urdfChain(*m, q, urdf_flange, urdf_j);
      ASSERT_LT((fast_flange.matrix() - s.flange.matrix()).cwiseAbs().maxCoeff(), 1e-12) << "trial " << trial;
      ASSERT_LT((fast_j - full_j).cwiseAbs().maxCoeff(), 1e-12) << "trial " << trial;
      ASSERT_LT((fast_flange.matrix() - urdf_flange.matrix()).cwiseAbs().maxCoeff(), 1e-12) << "trial " << trial;
      ASSERT_LT((fast_j - urdf_j).cwiseAbs().maxCoeff(), 1e-12) << "trial " << trial;
      // The full path's link frames, joint origins and axes are the URDF chain's too.
      Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
      for (int i = 0; i < kNumArmJoints; ++i) {
        t = t * m->joints[i].origin;
        ASSERT_LT((s.joint_pos[i] - t.translation()).cwiseAbs().maxCoeff(), 1e-12) << "trial " << trial;
        ASSERT_LT((s.joint_axis[i] - t.linear() * m->joints[i].axis).cwiseAbs().maxCoeff(), 1e-12);
        t = t * Eigen::AngleAxisd(q[i], m->joints[i].axis);
        ASSERT_LT((s.link_pose[i].matrix() - t.matrix()).cwiseAbs().maxCoeff(), 1e-12) << "trial " << trial;
      }
      ASSERT_LT((s.tool.matrix() - (t * m->last_link_to_tool).matrix()).cwiseAbs().maxCoeff(), 1e-12);
    }
  }
}

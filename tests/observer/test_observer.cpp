#include <gtest/gtest.h>

#include "cocarry/observer/wrench_observer.hpp"
#include "test_util.hpp"

using namespace cocarry;

TEST(WrenchObserver, RecoversAFlangeWrenchFromJointTorques) {
  const WmmKinematics kin(test::model());
  WrenchObserver obs(kin, ObserverParams{});
  RobotStateData s;
  s.q.tail<7>() = test::q0Arm();
  s.pose = PlatformPose{0.4, -0.3, 0.7};
  WmmState ws;
  kin.compute(s.pose, s.qArm(), ws);
  Vector6d f_true;
  f_true << 3, -2, -14.7, 0.4, -0.2, 0.1;  // task frame
  // Motors: tau = tau_g - J^T F (J in the arm-base frame, F rotated there).
  const Eigen::Matrix3d r = ws.arm_base_world.linear();
  Vector6d f_base;
  f_base << r.transpose() * f_true.head<3>(), r.transpose() * f_true.tail<3>();
  s.tau_measured =
      kin.arm().gravityTorques(ws.arm, GravityOptions{true, 0, 9.81}) - ws.arm_jacobian_base.transpose() * f_base;
  double residual = 0;
  const Vector6d f = obs.instantaneous(s, &residual);
  // Away from singularities the pseudoinverse is undamped: exact up to rounding, and no residual.
  EXPECT_LT((f - f_true).norm(), 1e-9 * f_true.norm());
  EXPECT_LT(residual, 1e-9);
  for (int k = 0; k < 1000; ++k) obs.update(s);
  EXPECT_TRUE(obs.estimate().valid);
  EXPECT_LT((obs.estimate().wrench - f).norm(), 1e-9);
}

TEST(WrenchObserver, FilterIsFirstOrderWithTheConfiguredCutoff) {
  const WmmKinematics kin(test::model());
  ObserverParams p;
  p.cutoff_hz = 10;
  WrenchObserver obs(kin, p);
  RobotStateData s;
  s.q.tail<7>() = test::q0Arm();
  s.tau_measured = kin.arm().gravityTorques(s.qArm(), GravityOptions{true, 0, 9.81});
  obs.update(s);  // starts at zero wrench
  WmmState ws;
  kin.compute(s.pose, s.qArm(), ws);
  Vector6d f_base = Vector6d::Zero();
  f_base[2] = -10;
  s.tau_measured -= ws.arm_jacobian_base.transpose() * f_base;
  const double tau = 1 / (2 * M_PI * 10);
  const int n = static_cast<int>(tau / p.dt);
  for (int k = 0; k < n; ++k) obs.update(s);
  // After one time constant: 1 - e^-1 of the step.
  EXPECT_NEAR(obs.estimate().wrench[2] / obs.instantaneous(s)[2], 1 - std::exp(-n * p.dt / tau), 1e-6);
}

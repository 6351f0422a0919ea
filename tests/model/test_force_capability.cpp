#include <gtest/gtest.h>

#include "model/force_capability.hpp"
#include "test_util.hpp"

using namespace cocarry;

TEST(ForceCapability, ValuesAtQ0MatchTheIndependentComputation) {
  const ArmKinematics arm(test::model());
  const ForceCapability fc(arm, CapabilityParams{});
  const CapabilityValue v = fc.evaluate(test::q0Arm());
  // experiment-notes: sigma1 = 1.4165, sigma2 = 1.0822 (3x7 linear Jacobian, arm's own gravity, alpha = 600)
  EXPECT_NEAR(v.sigma1, 1.4165, 5e-4);
  EXPECT_NEAR(v.sigma2, 1.0822, 5e-4);
  EXPECT_NEAR(v.sigma, 0.6 * v.sigma1 - 0.4 * v.sigma2, 1e-15);
}

TEST(ForceCapability, WeightedTorqueOfOneKgAtTheFlange) {
  const ArmKinematics arm(test::model());
  ArmState s;
  arm.forward(test::q0Arm(), s);
  const Vector7d tau = arm.flangeJacobian(s).topRows<3>().transpose() * Eigen::Vector3d(0, 0, 9.81);
  // experiment-notes: 2.242 N m for 1 kg at the flange with W_tau = diag(1,1,1,1,2.5,2.5,2.5)
  EXPECT_NEAR(weightedTorqueNorm(tau, CapabilityParams{}.w_tau), 2.242, 2e-3);
}

TEST(ForceCapability, GradientMatchesARichardsonReference) {
  const ArmKinematics arm(test::model());
  const ForceCapability fc(arm, CapabilityParams{});
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 30; ++trial) {
    Vector7d q = test::randomArm(rng);
    q[3] = std::copysign(std::max(0.5, std::abs(q[3])), q[3]);  // stay away from the elbow singularity
    const Vector7d g = fc.gradient(q);
    // Richardson extrapolation of central differences with steps 1e-3 and 5e-4: O(h^4) accurate.
    for (int i = 0; i < kNumArmJoints; ++i) {
      auto cd = [&](double h) {
        Vector7d a = q, b = q;
        a[i] += h;
        b[i] -= h;
        return (fc.evaluate(a).sigma - fc.evaluate(b).sigma) / (2 * h);
      };
      const double ref = (4 * cd(5e-4) - cd(1e-3)) / 3.0;
      ASSERT_NEAR(g[i], ref, 1e-5 * std::max(1.0, std::abs(ref))) << "trial " << trial << " joint " << i;
    }
  }
}

#include <gtest/gtest.h>

#include <limits>
#include <vector>

#include "cocarry/model/force_capability.hpp"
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

// The analytic gradient against a Richardson-extrapolated central difference, at several configurations and with
// each term alone (w1 or w2 zero), the tool and a payload in the gravity torques, and a non-vertical u.
// Tolerance from the reference's own error budget, per joint:
//  - truncation: central differences D(h) = g + c2 h^2 + c4 h^4 + ..., R(h) = (4 D(h/2) - D(h)) / 3 = g + O(h^4);
//    R(2h) - R(h) = 15 C h^4 to leading order, so |R(h) - g| ~ |R(2h) - R(h)| / 15: allowed twice that;
//  - rounding: a sigma evaluation is exact to delta ~ kappa eps (|w1 sigma1| + |w2 sigma2|) (kappa = 1e3: the 3x3
//    solve of sigma2 away from singularities, and the sums over the chain); D(h) then carries delta / h and R
//    (4 D(h/2) + D(h)) / 3 -> 3 delta / h.
// With h = 1e-3 the budget is ~1e-9 relative, two orders below the forward-difference gradient's 1e-7 error.
TEST(ForceCapability, AnalyticGradientMatchesRichardsonWithinItsTruncationError) {
  const ArmKinematics arm(test::model());
  std::vector<CapabilityParams> variants(4);
  variants[1].w2 = 0.0;  // sigma1 alone
  variants[2].w1 = 0.0;  // sigma2 alone
  variants[3].gravity = GravityOptions{true, 2.0, kGravity};
  variants[3].u = Eigen::Vector3d(0.3, -0.5, 0.8);
  std::mt19937_64 rng(11);
  std::vector<Vector7d> configs{test::q0Arm()};
  while (configs.size() < 12) {
    Vector7d q = test::randomArm(rng);
    q[3] = std::copysign(std::max(0.5, std::abs(q[3])), q[3]);  // away from the elbow singularity
    configs.push_back(q);
  }
  const double h = 1e-3;
  const double eps = std::numeric_limits<double>::epsilon();
  for (size_t vi = 0; vi < variants.size(); ++vi) {
    const ForceCapability fc(arm, variants[vi]);
    const CapabilityParams& p = fc.params();
    for (size_t ci = 0; ci < configs.size(); ++ci) {
      const Vector7d& q = configs[ci];
      CapabilityValue v;
      const Vector7d g = fc.gradient(q, &v);
      const CapabilityValue ve = fc.evaluate(q);
      EXPECT_EQ(v.sigma, ve.sigma);  // the value comes from the same pass
      const double delta = 1e3 * eps * (std::abs(p.w1 * v.sigma1) + std::abs(p.w2 * v.sigma2));
      for (int i = 0; i < kNumArmJoints; ++i) {
        auto cd = [&](double step) {
          Vector7d a = q, b = q;
          a[i] += step;
          b[i] -= step;
          return (fc.evaluate(a).sigma - fc.evaluate(b).sigma) / (2 * step);
        };
        auto richardson = [&](double step) { return (4 * cd(step / 2) - cd(step)) / 3.0; };
        const double ref = richardson(h);
        const double truncation = std::abs(richardson(2 * h) - ref) / 15.0;
        const double tol = 2.0 * truncation + 3.0 * delta / h;
        ASSERT_NEAR(g[i], ref, tol) << "variant " << vi << " config " << ci << " joint " << i;
      }
    }
  }
}

TEST(ForceCapability, AnalyticAndForwardDifferenceGradientsAgreeToTheStepsError) {
  // The forward difference (h = 1e-7) errs by ~h |d2 sigma / dq2| / 2 + eps |sigma| / h: 1e-6 absolute is the bound
  // for |d2 sigma / dq2| up to ~10 (sigma ~ 1) with margin; the analytic one replaces it in the controller.
  const ArmKinematics arm(test::model());
  const ForceCapability fc(arm, CapabilityParams{});
  CapabilityValue va, vf;
  const Vector7d ga = fc.gradient(test::q0Arm(), &va);
  const Vector7d gf = fc.gradientForwardDifference(test::q0Arm(), &vf);
  EXPECT_EQ(va.sigma, vf.sigma);
  for (int i = 0; i < kNumArmJoints; ++i) EXPECT_NEAR(ga[i], gf[i], 1e-6) << "joint " << i;
}

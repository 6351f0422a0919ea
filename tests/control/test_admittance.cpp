#include <gtest/gtest.h>

#include <cmath>

#include "cocarry/control/admittance.hpp"

using namespace cocarry;

// Lambda v' + Psi v = f (Gamma = 0): step response v(t) = f/Psi (1 - exp(-Psi t / Lambda)).
TEST(Admittance, StepResponseMatchesTheAnalyticSolution) {
  AdmittanceParams p;  // paper: Lambda = (100,100,200), Psi = (200,200,400), Gamma = 0
  p.deadband = 0;
  AdmittanceFilter a(p);
  const Eigen::Vector3d f(10, -5, 20);
  double max_err = 0;
  for (int k = 1; k <= 3000; ++k) {
    const Eigen::Vector3d v = a.step(f);
    const double t = k * p.dt;
    for (int i = 0; i < 3; ++i) {
      const double ref = f[i] / p.psi[i] * (1 - std::exp(-p.psi[i] / p.lambda[i] * t));
      max_err = std::max(max_err, std::abs(v[i] - ref));
    }
  }
  // ZOH discretisation is exact for a piecewise-constant input: only rounding remains.
  EXPECT_LT(max_err, 1e-12);
  // Displacement x = f/Psi (t - tau (1 - exp(-t/tau)))
  const double tau = p.lambda[0] / p.psi[0], t = 3.0;
  EXPECT_NEAR(a.displacement()[0], f[0] / p.psi[0] * (t - tau * (1 - std::exp(-t / tau))), 1e-10);
}

// With stiffness: Lambda x'' + Psi x' + Gamma x = delta(t) I  ->  v(t) = I/Lambda * e^{-zeta wn t} (cos wd t - zeta
// wn/wd sin wd t)
TEST(Admittance, ImpulseResponseWithStiffnessMatchesTheAnalyticSolution) {
  AdmittanceParams p;
  p.lambda = Eigen::Vector3d(10, 10, 10);
  p.psi = Eigen::Vector3d(20, 20, 20);
  p.gamma = Eigen::Vector3d(400, 400, 400);
  p.deadband = 0;
  AdmittanceFilter a(p);
  const double impulse = 2.0;  // [N s] as one sample of force impulse/dt
  const double wn = std::sqrt(400.0 / 10.0), zeta = 20.0 / (2 * std::sqrt(400.0 * 10.0));
  const double wd = wn * std::sqrt(1 - zeta * zeta);
  double max_err = 0;
  for (int k = 0; k < 2000; ++k) {
    const double f = (k == 0) ? impulse / p.dt : 0.0;
    const Eigen::Vector3d v = a.step(Eigen::Vector3d::Constant(f));
    const double t = (k + 1) * p.dt;
    const double ref =
        impulse / p.lambda[0] * std::exp(-zeta * wn * t) * (std::cos(wd * t) - zeta * wn / wd * std::sin(wd * t));
    if (k > 0) max_err = std::max(max_err, std::abs(v[0] - ref));
  }
  // A one-sample pulse of width dt differs from a Dirac impulse by O(dt) relative: |v| <= I/Lambda = 0.2 m/s.
  EXPECT_LT(max_err, 0.2 * 3 * wn * p.dt);
  // The spring brings the displacement back to zero.
  for (int k = 0; k < 20000; ++k) a.step(Eigen::Vector3d::Zero());
  EXPECT_NEAR(a.displacement()[0], 0.0, 1e-9);
}

TEST(Admittance, DeadbandRemovesSmallForces) {
  AdmittanceParams p;
  p.deadband = 0.5;
  AdmittanceFilter a(p);
  for (int k = 0; k < 1000; ++k) a.step(Eigen::Vector3d(0.49, -0.3, 0.0));
  EXPECT_EQ(a.velocity().norm(), 0.0);
  EXPECT_DOUBLE_EQ(AdmittanceFilter::applyDeadband(2.0, 0.5), 1.5);
  EXPECT_DOUBLE_EQ(AdmittanceFilter::applyDeadband(-2.0, 0.5), -1.5);
}

TEST(Admittance, RejectsBadParameters) {
  AdmittanceParams p;
  p.lambda[1] = 0;
  EXPECT_THROW(AdmittanceFilter{p}, std::runtime_error);
  p = AdmittanceParams();
  p.psi[2] = std::nan("");
  EXPECT_THROW(AdmittanceFilter{p}, std::runtime_error);
}

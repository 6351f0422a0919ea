#include <gtest/gtest.h>

#include <cmath>

#include "cocarry/learning/anomaly.hpp"

namespace cocarry::learning {
namespace {

// One component over (z, dz, f): z ~ N(0.1, 0.01^2), f = 5 + 100 (z - 0.1) + noise 1 N; dz independent.
GmmModel lineModel() {
  GmmModel m;
  m.dim_names = {"z", "dz", "f_z"};
  m.dim_units = {"m", "m/s", "N"};
  m.priors = Eigen::VectorXd::Ones(1);
  m.means = {Eigen::Vector3d(0.1, 0.0, 5.0)};
  Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
  const double sz = 0.01, b = 100.0, sf = 1.0;
  c(0, 0) = sz * sz;
  c(1, 1) = 0.01;
  c(0, 2) = c(2, 0) = b * sz * sz;
  c(2, 2) = b * b * sz * sz + sf * sf;
  m.covariances = {c};
  m.norm_offset = Eigen::Vector3d::Zero();
  m.norm_scale = Eigen::Vector3d::Ones();
  m.inputs = {0};
  m.outputs = {2};
  m.validate();
  return m;
}

TEST(Anomaly, ResidualIsTheConditionalMahalanobisDistance) {
  // Conditional of the single Gaussian: f | z = 5 + 100 (z - 0.1), variance sf^2 = 1 N^2: a measured force 3 N
  // above the line is 3 sigma; with a 1 N floor in quadrature it is 3 / sqrt(2).
  const GmmModel m = lineModel();
  StageScorer plain(m, {0}, {2});
  Eigen::VectorXd x(1), y(1);
  x << 0.11;
  y << 5 + 1.0 + 3.0;
  EXPECT_NEAR(plain.score(x, y).residual, 3.0, 1e-9);
  EXPECT_NEAR(plain.score(x, y).predicted[0], 6.0, 1e-9);
  StageScorer floored(m, {0}, {2}, Eigen::VectorXd::Ones(1));
  EXPECT_NEAR(floored.score(x, y).residual, 3.0 / std::sqrt(2.0), 1e-9);
  // Extra residual dims add in quadrature.
  Eigen::VectorXd extra(1);
  extra << 4.0;
  EXPECT_NEAR(plain.score(x, y, extra).residual, 5.0, 1e-9);
}

TEST(Anomaly, NllIsTheMarginalDensityPerDimension) {
  // Marginal over (z, f): bivariate normal, NLL = 0.5 (2 log 2pi + log det S + d^T S^-1 d), per dimension / 2.
  const GmmModel m = lineModel();
  StageScorer s(m, {0}, {2});
  Eigen::VectorXd x(1), y(1);
  x << 0.1;
  y << 5.0;
  Eigen::Matrix2d c;
  c << m.covariances[0](0, 0), m.covariances[0](0, 2), m.covariances[0](2, 0), m.covariances[0](2, 2);
  const double nll_mean = 0.5 * (2 * std::log(2 * M_PI) + std::log(c.determinant()));
  EXPECT_NEAR(s.score(x, y).nll, nll_mean / 2, 1e-9);
  y << 8.0;  // 3 sigma off the conditional: d^T S^-1 d = 9 (the z part is at its mean)
  EXPECT_NEAR(s.score(x, y).nll, (nll_mean + 4.5) / 2, 1e-9);
}

TEST(Anomaly, ThresholdIsMarginTimesTheLargestNormalScoreAboveTheFloor) {
  EXPECT_DOUBLE_EQ(calibrateThreshold({1.0, 2.5, 2.0}, 1.5, 1.0), 3.75);
  EXPECT_DOUBLE_EQ(calibrateThreshold({1.0, 2.0}, 1.5, 4.0), 4.0);
  EXPECT_THROW(calibrateThreshold({}, 1.5, 1.0), InputError);
  EXPECT_THROW(calibrateThreshold({1.0, NAN}, 1.5, 1.0), InputError);
  EXPECT_THROW(calibrateThreshold({1.0}, 0.5, 1.0), InputError);
}

TEST(Anomaly, HysteresisRaisesAfterOnTicksAndClearsAfterOffTicks) {
  HysteresisParams p;
  p.on_ticks = 3;
  p.off_ticks = 4;
  p.clear_ratio = 0.5;
  HysteresisDetector h(p);
  // A single or double tick over the threshold does not raise.
  EXPECT_FALSE(h.update(2.0));
  EXPECT_FALSE(h.update(2.0));
  EXPECT_FALSE(h.update(0.1));
  EXPECT_FALSE(h.update(1.0));
  EXPECT_FALSE(h.update(1.0));
  EXPECT_TRUE(h.update(1.0));  // third consecutive
  // Between clear_ratio and 1 it stays raised however long.
  for (int i = 0; i < 100; ++i) EXPECT_TRUE(h.update(0.6));
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(h.update(0.4));
  EXPECT_TRUE(h.update(0.9));  // breaks the run of clearing ticks
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(h.update(0.4));
  EXPECT_FALSE(h.update(0.4));
  // A non-finite ratio counts as over the threshold.
  for (int i = 0; i < 2; ++i) EXPECT_FALSE(h.update(NAN));
  EXPECT_TRUE(h.update(NAN));
  HysteresisParams bad = p;
  bad.clear_ratio = 1.5;
  EXPECT_THROW(HysteresisDetector{bad}, InputError);
}

TEST(Anomaly, TaskScorerSignsTheSupportResidualAndScalesTheHorizontalForce) {
  GmmModel lift = lineModel(), lower = lineModel();
  lift.target = Eigen::Vector3d(0, 0, 0.1);
  lift.force_spread = Eigen::Vector3d(5, 5, 0);
  // Carry: one component over (x, y, dx, dy).
  GmmModel carry;
  carry.dim_names = {"x", "y", "dx", "dy"};
  carry.dim_units = {"m", "m", "m/s", "m/s"};
  carry.priors = Eigen::VectorXd::Ones(1);
  carry.means = {Eigen::Vector4d(0.5, 0, 0.1, 0)};
  carry.covariances = {Eigen::Vector4d(0.04, 0.0004, 0.001, 0.001).asDiagonal()};
  carry.norm_offset = Eigen::Vector4d::Zero();
  carry.norm_scale = Eigen::Vector4d::Ones();
  carry.inputs = {0, 1};
  carry.outputs = {2, 3};
  carry.force_spread = Eigen::Vector3d(10, 10, 0);
  TaskAnomalyOptions o;
  o.support_floor = 1e-6;  // negligible beside the model's own 1 N conditional spread
  o.spread_floor = 1.0;
  TaskAnomalyScorer s(lift, carry, lower, o);
  TaskSample t;
  t.stage = kStageCarry;
  t.x = Eigen::Vector3d(0.5, 0, 0.1);
  t.support = 5.0 + 4.0;                  // lift prediction at its end height 0.1 m is 5 N: 4 sigma more than learned
  t.horizontal = Eigen::Vector2d(30, 0);  // 3 carry spreads
  const AnomalyValue& v = s.score(t);
  EXPECT_NEAR(s.supportResidual(), 4.0, 1e-6);
  EXPECT_NEAR(s.horizontalResidual(), 3.0, 1e-9);
  EXPECT_NEAR(v.residual, 5.0, 1e-6);
  t.stage = kStageLift;
  t.support = 5.0 - 2.0;
  t.horizontal = Eigen::Vector2d(0, 0);
  s.score(t);
  EXPECT_NEAR(s.supportResidual(), -2.0, 1e-6);
  t.stage = kStageIdle;
  EXPECT_THROW(s.score(t), InputError);
}

}  // namespace
}  // namespace cocarry::learning

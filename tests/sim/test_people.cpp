#include <gtest/gtest.h>

#include <cmath>

#include "cocarry/sim/people.hpp"
#include "cocarry/util/parse.hpp"

using namespace cocarry;
using namespace cocarry::sim;

TEST(People, MinimumJerkProfile) {
  EXPECT_DOUBLE_EQ(minimumJerk(0), 0);
  EXPECT_DOUBLE_EQ(minimumJerk(1), 1);
  EXPECT_DOUBLE_EQ(minimumJerk(0.5), 0.5);
  EXPECT_DOUBLE_EQ(minimumJerkRate(0.5), 1.875);  // peak speed 1.875 D / T
  EXPECT_DOUBLE_EQ(minimumJerk(-1), 0);
  EXPECT_DOUBLE_EQ(minimumJerk(2), 1);
  for (double t = 0.01; t < 1; t += 0.01) {
    const double h = 1e-6;
    EXPECT_NEAR((minimumJerk(t + h) - minimumJerk(t - h)) / (2 * h), minimumJerkRate(t), 1e-8);
  }
}

TEST(People, DefaultScriptStagesDisplacementsAndPeakSpeeds) {
  const CarryScript s{ScriptConfig(), ScriptVariation()};
  EXPECT_DOUBLE_EQ(s.stageStart(1), 1.0);
  EXPECT_DOUBLE_EQ(s.stageStart(2), 6.5);
  EXPECT_DOUBLE_EQ(s.stageStart(3), 33.0);
  EXPECT_DOUBLE_EQ(s.duration(), 37.0);
  EXPECT_EQ(s.at(0.5).stage, 0);
  EXPECT_EQ(s.at(3).stage, 1);
  EXPECT_EQ(s.at(6).stage, 1);  // pause after the lift
  EXPECT_EQ(s.at(20).stage, 2);
  EXPECT_EQ(s.at(35).stage, 3);
  EXPECT_EQ(s.at(40).stage, 4);
  EXPECT_NEAR(s.at(6.0).offset.z(), 0.16, 1e-12);
  const Eigen::Vector3d end = s.at(100).offset;
  EXPECT_LT((end - Eigen::Vector3d(0.9, -1.35, 0)).norm(), 1e-12);
  // Peak speeds: 0.075 m/s lift, 1.875 * 1.6225 / 25 = 0.1217 m/s carry.
  double peak_lift = 0, peak_carry = 0;
  Eigen::Vector3d prev = s.at(0).offset;
  const double dt = 1e-3;
  for (double t = dt; t < 38; t += dt) {
    const ScriptTarget k = s.at(t);
    const double v = k.velocity.norm();
    if (k.stage == 1) peak_lift = std::max(peak_lift, v);
    if (k.stage == 2) peak_carry = std::max(peak_carry, v);
    // Continuous position and consistent velocity.
    ASSERT_LT((k.offset - prev).norm(), 0.13 * dt * 1.01) << t;
    ASSERT_LT((k.offset - prev - k.velocity * dt).norm(), 1e-6) << t;
    prev = k.offset;
  }
  EXPECT_NEAR(peak_lift, 1.875 * 0.16 / 4, 1e-6);
  EXPECT_NEAR(peak_carry, 1.875 * std::hypot(0.9, 1.35) / 25, 1e-6);
}

TEST(People, VariationStaysWithinItsBoundsAndIsSeeded) {
  const PeopleConfig cfg;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    const ScriptVariation v = ScriptVariation::draw(cfg, seed);
    EXPECT_LE(std::abs(v.time_scale - 1), 0.1);
    EXPECT_LE(v.path_bump.cwiseAbs().maxCoeff(), 0.02);
    EXPECT_LE(std::abs(v.user_gain_scale - 1), 0.1);
    EXPECT_LE(std::abs(v.demonstrator_gain_scale - 1), 0.1);
  }
  const ScriptVariation a = ScriptVariation::draw(cfg, 5), b = ScriptVariation::draw(cfg, 5),
                        c = ScriptVariation::draw(cfg, 6);
  EXPECT_EQ(a.time_scale, b.time_scale);
  EXPECT_EQ(a.path_bump, b.path_bump);
  EXPECT_NE(a.time_scale, c.time_scale);
  PeopleConfig none;
  none.timing_variation = none.path_variation = none.gain_variation = 0;
  const ScriptVariation z = ScriptVariation::draw(none, 5);
  EXPECT_EQ(z.time_scale, 1.0);
  EXPECT_EQ(z.path_bump, Eigen::Vector3d::Zero());
  // The bump changes the carry path but not its end points; timing scales every stage.
  const CarryScript s(ScriptConfig(), a);
  EXPECT_NEAR(s.duration(), 37.0 * a.time_scale, 1e-12);
  EXPECT_LT((s.at(1e3).offset - Eigen::Vector3d(0.9, -1.35, 0)).norm(), 1e-12);
  const double mid = 0.5 * (s.stageStart(2) + s.stageStart(3) - ScriptConfig().pause * a.time_scale);
  const CarryScript n(ScriptConfig(), z);
  const Eigen::Vector3d dev = s.at(mid).offset - n.at(mid / a.time_scale).offset;
  EXPECT_LT((dev - a.path_bump).norm(), 1e-9);
}

TEST(People, SpringDamperLaw) {
  const Eigen::Vector3d f = personForce(300, 40, Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 0.1, 0),
                                        Eigen::Vector3d(0.9, 0, 0), Eigen::Vector3d(0, 0, 0.2), 9.81);
  EXPECT_NEAR(f.x(), 30.0, 1e-12);
  EXPECT_NEAR(f.y(), 4.0, 1e-12);
  EXPECT_NEAR(f.z(), -8.0 + 9.81, 1e-12);
}

TEST(People, RngIsPortableAndGaussian) {
  Rng a(1), b(1);
  double sum = 0, sq = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = a.gaussian();
    ASSERT_EQ(x, b.gaussian());
    sum += x;
    sq += x * x;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sq / n, 1.0, 0.01);
  // mt19937_64's 10000th output is fixed by the C++ standard: the stream is the same everywhere.
  std::mt19937_64 e;
  e.discard(9999);
  EXPECT_EQ(e(), 9981545732273789042ull);
}

TEST(People, ConfigValidation) {
  ScriptConfig s;
  s.lift_duration = 0;
  EXPECT_THROW(s.validate(), InputError);
  s = ScriptConfig();
  s.carry_dx = std::nan("");
  EXPECT_THROW(s.validate(), InputError);
  PeopleConfig p;
  p.user_stiffness = -1;
  EXPECT_THROW(p.validate(), InputError);
  p = PeopleConfig();
  p.timing_variation = 0.9;
  EXPECT_THROW(p.validate(), InputError);
}

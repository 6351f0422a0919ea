#pragma once
#include <cmath>
#include <random>

#include "cocarry/model/wmm_kinematics.hpp"

namespace cocarry::test {

inline const RobotModel& model() {
  static const RobotModel m = RobotModel::load(defaultUrdfPath());
  return m;
}

constexpr double kDeg = M_PI / 180.0;
inline Vector7d q0Arm() {
  return (Vector7d() << 0, 44, 0, 101, 0, -55, 0).finished() * kDeg;
}

/// Random arm configuration within the joint limits (continuous joints in [-pi, pi]).
inline Vector7d randomArm(std::mt19937_64& rng) {
  Vector7d q;
  for (int i = 0; i < kNumArmJoints; ++i) {
    const auto& j = model().joints[i];
    const double lo = j.continuous ? -M_PI : j.lower, hi = j.continuous ? M_PI : j.upper;
    q[i] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

}  // namespace cocarry::test

#pragma once
// Synthetic co-carrying demonstrations for the lfd tests: the flange follows the minimum-jerk script (lift 0.16 m
// in 4 s, pause 1.5 s, carry (0.9, -1.35) m in 25 s, pause 1.5 s, lower 0.16 m in 4 s, all durations scaled by one
// factor per demonstration), and the demonstrator's hand leads it by `lead_s` along the same path, so the handle
// force is the support share of the object's weight plus a spring-damper lead:
//   f_demo = K (p(t + lead) - p(t)) + D (v(t + lead) - v(t)) + (0, 0, m g / 2)   (+ noise).
#include <cstdint>

#include "cocarry/lfd/demonstration.hpp"

namespace cocarry::lfd::test {

struct SynthOptions {
  std::uint64_t seed = 1;
  double rate_hz = 1000.0;
  double time_scale = 0.0;  ///< 0: drawn uniformly in [0.9, 1.1] from the seed
  double start_delay = 1.0, lift = 4.0, pause = 1.5, carry = 25.0, lower = 4.0, end_rest = 1.0;  // [s]
  double height = 0.16;
  double carry_dx = 0.9, carry_dy = -1.35;
  double path_bump = 0.02;  ///< [m] max per-axis mid-carry bump, drawn from the seed
  double payload_kg = 1.0;
  double stiffness = 300.0, damping = 40.0, lead_s = 0.15;
  double pos_noise = 1e-4;    ///< [m] std
  double vel_noise = 2e-3;    ///< [m/s] std
  double force_noise = 0.05;  ///< [N] std
  Eigen::Vector3d start = Eigen::Vector3d(0.64005, -0.02485, 0.32997);
};

struct SynthDemo {
  Demonstration demo;
  double time_scale = 1.0;
  // True stage motions [s] (same convention as Segments).
  double lift[2], carry[2], lower[2];
  Eigen::Vector3d end_lift, end_carry, end_lower;  ///< noise-free end points
};

/// The noise-free script displacement and velocity at time t (for one demonstration's draw).
struct Script {
  double k, t1, t2, t3, t4;
  SynthOptions o;
  Eigen::Vector3d bump;
  void at(double t, Eigen::Vector3d& p, Eigen::Vector3d& v) const;
};

Script makeScript(const SynthOptions& o);
SynthDemo makeDemo(const SynthOptions& o);

}  // namespace cocarry::lfd::test

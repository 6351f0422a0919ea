#pragma once
// The paper's force-capability costs (eqs. 4-6), functions of the arm joints q_m:
//   sigma1 = [u^T J_v W_tau W_tau J_v^T u]^-1        (force transmission ratio along u, torque-limit scaled)
//   sigma2 = f_g^T f_g / alpha,  f_g = (J_v^T)^+ tau_g   (end-effector force equivalent of the arm's own gravity)
//   sigma  = w1 sigma1 - w2 sigma2,  and its gradient d sigma / d q_m.
// J_v is the 3x7 linear flange Jacobian; u is a unit direction in the arm-base frame (the paper: vertical).
// The gradient is analytic (derivation in force_capability.cpp), from the same single pass over the chain as the
// value; tests check it against a Richardson-extrapolated central-difference reference. A forward-difference
// gradient (step fd_step) is kept as the slow reference of benchmarks and tests.
#include "cocarry/model/arm_kinematics.hpp"

namespace cocarry {

struct CapabilityParams {
  Eigen::Vector3d u = Eigen::Vector3d::UnitZ();
  Vector7d w_tau = (Vector7d() << 1, 1, 1, 1, 2.5, 2.5, 2.5).finished();  // W_tau diagonal
  double alpha = 600.0;
  double w1 = 0.6;
  double w2 = 0.4;
  GravityOptions gravity{false, 0.0, kGravity};  // the arm's own gravity (tool excluded by default, as eq. 5)
  double fd_step = 1e-7;                         // forward-difference step of gradientForwardDifference [rad]
};

struct CapabilityValue {
  double sigma1 = 0, sigma2 = 0, sigma = 0;
};

class ForceCapability {
 public:
  ForceCapability(const ArmKinematics& arm, const CapabilityParams& p);
  CapabilityValue evaluate(const Vector7d& q) const;
  CapabilityValue evaluate(const ArmState& s) const;
  /// d sigma / d q, analytic; also returns the value at q.
  Vector7d gradient(const Vector7d& q, CapabilityValue* value = nullptr) const;
  /// The same from a forward pass already done at q (no FK of its own).
  Vector7d gradient(const ArmState& s, CapabilityValue* value = nullptr) const;
  /// d sigma / d q by forward differences with step fd_step (8 evaluations): a reference, not for the loop.
  Vector7d gradientForwardDifference(const Vector7d& q, CapabilityValue* value = nullptr) const;
  const CapabilityParams& params() const { return p_; }

 private:
  const ArmKinematics& arm_;
  CapabilityParams p_;
};

/// Weighted joint-torque norm of a load's torques: sqrt(sum W_i tau_i^2 / sum W_i)  (the paper's ||tau_mw||).
double weightedTorqueNorm(const Vector7d& tau, const Vector7d& w);

}  // namespace cocarry

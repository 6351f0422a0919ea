#include "model/force_capability.hpp"

#include <Eigen/Cholesky>

namespace cocarry {

ForceCapability::ForceCapability(const ArmKinematics& arm, const CapabilityParams& p) : arm_(arm), p_(p) {
  p_.u.normalize();
}

CapabilityValue ForceCapability::evaluate(const ArmState& s) const {
  const Matrix3x7d jv = arm_.flangeJacobian(s).topRows<3>();
  CapabilityValue v;
  const Eigen::Matrix<double, 1, 7> ujw = (p_.u.transpose() * jv).cwiseProduct(p_.w_tau.transpose());
  v.sigma1 = 1.0 / ujw.squaredNorm();
  const Vector7d tau_g = arm_.gravityTorques(s, p_.gravity);
  // f_g = (J_v^T)^+ tau_g = (J_v J_v^T)^-1 J_v tau_g  (J_v full row rank away from singularities)
  const Eigen::Vector3d fg = (jv * jv.transpose()).ldlt().solve(jv * tau_g);
  v.sigma2 = fg.squaredNorm() / p_.alpha;
  v.sigma = p_.w1 * v.sigma1 - p_.w2 * v.sigma2;
  return v;
}

CapabilityValue ForceCapability::evaluate(const Vector7d& q) const {
  ArmState s;
  arm_.forward(q, s);
  return evaluate(s);
}

Vector7d ForceCapability::gradient(const Vector7d& q, CapabilityValue* value) const {
  // Forward differences: 8 evaluations instead of central differences' 14. With h = 1e-7 rad the truncation error is
  // ~h |d2 sigma/dq2| / 2 (1e-7 relative) and rounding ~1e-16 / h (1e-9): far below what gradient ascent needs.
  Vector7d g;
  Vector7d qq = q;
  const double h = p_.fd_step;
  const CapabilityValue v0 = evaluate(q);
  for (int i = 0; i < kNumArmJoints; ++i) {
    qq[i] = q[i] + h;
    g[i] = (evaluate(qq).sigma - v0.sigma) / h;
    qq[i] = q[i];
  }
  if (value) *value = v0;
  return g;
}

double weightedTorqueNorm(const Vector7d& tau, const Vector7d& w) {
  return std::sqrt((w.array() * tau.array().square()).sum() / w.sum());
}

}  // namespace cocarry

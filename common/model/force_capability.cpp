#include "cocarry/model/force_capability.hpp"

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
  ArmState s;
  arm_.forward(q, s);
  return gradient(s, value);
}

// Analytic gradient. Notation (arm-base frame): z_k joint axes, p_k joint origins, p_e the flange, J_k = z_k x (p_e -
// p_k) the columns of J_v, g = (0, 0, g) the gravity direction of tau_g = sum_k z_k . (h_k x g) with h_k the lever
// of ArmKinematics::gravityTorques.
//
// Column derivatives of the geometric Jacobian (q_i rotates everything beyond joint i about z_i):
//   dJ_k/dq_i = z_i x J_k  (i <= k),    dJ_k/dq_i = z_k x J_i  (i > k)
// (for i < k both z_k and p_e - p_k rotate with joint i; the i = k case has dz_k = 0, d(p_e - p_k) = z_k x (p_e -
// p_k)). Gravity torques: for k > i, z_k and h_k rotate about z_i, so d tau_k/dq_i = z_i . ((z_k x h_k) x g); for k <=
// i, only the masses beyond joint i move: dh_k/dq_i = z_i x h_i and d tau_k/dq_i = z_k . ((z_i x h_i) x g).
//
// sigma1 = 1/S, S = sum_k a_k^2, a_k = w_k u.J_k:  d sigma1 = -2 sigma1^2 sum_k a_k w_k u . dJ_k.
// sigma2 = |f|^2/alpha, f = A^-1 J tau, A = J J^T: with y = A^-1 f, r = tau - J^T f, s = J^T y,
//   f . df = sum_k (r_k y - s_k f) . dJ_k + s . dtau       (from df = A^-1 (dJ tau + J dtau - (dJ J^T + J dJ^T) f)).
// So d sigma/dq_i = sum_k M_k . dJ_k/dq_i + c s . dtau/dq_i with
//   M_k = -2 w1 sigma1^2 a_k w_k u - (2 w2/alpha)(r_k y - s_k f),  c = -2 w2/alpha,
// and with the column derivatives above (a . (b x c) = b . (c x a)) each sum is a prefix or suffix sum:
//   sum_k M_k . dJ_k/dq_i = z_i . sum_{k>=i} (J_k x M_k) + J_i . sum_{k<i} (M_k x z_k)
//   s . dtau/dq_i = z_i . ((sum_{k>i} s_k z_k x h_k) x g) + (sum_{k<=i} s_k z_k) . ((z_i x h_i) x g).
// O(7) after one forward pass, instead of 7 more passes for differences.
Vector7d ForceCapability::gradient(const ArmState& s, CapabilityValue* value) const {
  constexpr int n = kNumArmJoints;
  const Eigen::Vector3d pe = s.flange.translation();
  Matrix3x7d jv;
  for (int k = 0; k < n; ++k) jv.col(k) = s.joint_axis[k].cross(pe - s.joint_pos[k]);
  std::array<Eigen::Vector3d, n> lever;
  const Vector7d tau = arm_.gravityTorques(s, p_.gravity, &lever);
  const Eigen::Vector3d g_up(0, 0, p_.gravity.g);

  CapabilityValue v;
  const Eigen::Matrix<double, 1, 7> ujw = (p_.u.transpose() * jv).cwiseProduct(p_.w_tau.transpose());
  v.sigma1 = 1.0 / ujw.squaredNorm();
  const Eigen::LDLT<Eigen::Matrix3d> a(jv * jv.transpose());
  const Eigen::Vector3d f = a.solve(jv * tau);
  v.sigma2 = f.squaredNorm() / p_.alpha;
  v.sigma = p_.w1 * v.sigma1 - p_.w2 * v.sigma2;
  if (value) *value = v;

  const Eigen::Vector3d y = a.solve(f);
  const Vector7d r = tau - jv.transpose() * f;
  const Vector7d sv = jv.transpose() * y;
  const double c1 = -2.0 * p_.w1 * v.sigma1 * v.sigma1;
  const double c2 = -2.0 * p_.w2 / p_.alpha;
  std::array<Eigen::Vector3d, n> m;
  for (int k = 0; k < n; ++k) m[k] = (c1 * ujw[k] * p_.w_tau[k]) * p_.u + c2 * (r[k] * y - sv[k] * f);

  Vector7d grad;
  // Suffix sums (k >= i for the Jacobian term, k > i for the gravity term), backwards.
  Eigen::Vector3d suf_j = Eigen::Vector3d::Zero(), suf_g = Eigen::Vector3d::Zero();
  for (int i = n - 1; i >= 0; --i) {
    suf_j += jv.col(i).cross(m[i]);
    grad[i] = s.joint_axis[i].dot(suf_j) + c2 * s.joint_axis[i].dot(suf_g.cross(g_up));
    suf_g += sv[i] * s.joint_axis[i].cross(lever[i]);
  }
  // Prefix sums (k < i for the Jacobian term, k <= i for the gravity term), forwards.
  Eigen::Vector3d pre_j = Eigen::Vector3d::Zero(), pre_g = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    pre_g += sv[i] * s.joint_axis[i];
    grad[i] += jv.col(i).dot(pre_j) + c2 * pre_g.dot(s.joint_axis[i].cross(lever[i]).cross(g_up));
    pre_j += m[i].cross(s.joint_axis[i]);
  }
  return grad;
}

Vector7d ForceCapability::gradientForwardDifference(const Vector7d& q, CapabilityValue* value) const {
  // Forward differences: 8 evaluations. With h = 1e-7 rad the truncation error is ~h |d2 sigma/dq2| / 2 (1e-7
  // relative) and rounding ~1e-16 / h (1e-9).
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

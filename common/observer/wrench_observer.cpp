#include "cocarry/observer/wrench_observer.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <stdexcept>

#include "cocarry/model/pseudoinverse.hpp"
#include "cocarry/util/parse.hpp"

namespace cocarry {

void ObserverParams::validate() const {
  if (!(cutoff_hz > 0) || !std::isfinite(cutoff_hz)) throw InputError("observer cutoff_hz must be positive");
  if (!(dt > 0) || !std::isfinite(dt)) throw InputError("observer dt must be positive");
  if (!(damping >= 0) || !std::isfinite(damping)) throw InputError("observer damping must be >= 0");
  if (!(singular_threshold > 0) || !std::isfinite(singular_threshold))
    throw InputError("observer singular_threshold must be positive");
  if (!(g > 0) || !std::isfinite(g)) throw InputError("observer g must be positive");
}

WrenchObserver::WrenchObserver(const WmmKinematics& kin, const ObserverParams& p) : kin_(kin), p_(p) {
  p_.validate();
  alpha_ = 1.0 - std::exp(-2.0 * M_PI * p_.cutoff_hz * p_.dt);
  warmup_samples_ = static_cast<int64_t>(std::ceil(5.0 / (2.0 * M_PI * p_.cutoff_hz) / p_.dt));
}

void WrenchObserver::reset() {
  samples_ = 0;
  est_ = WrenchEstimate();
}

Vector6d WrenchObserver::instantaneous(const RobotStateData& s, double* residual) const {
  ArmState as;
  const Vector7d q = s.qArm();
  kin_.arm().forward(q, as);
  const Matrix6x7d j = kin_.arm().flangeJacobian(as);
  const Vector7d r = kin_.arm().gravityTorques(as, GravityOptions{p_.include_tool, 0.0, p_.g}) - s.tau_measured;
  // (J^T)^+ = (J#)^T with J# = J^T (J J^T + lambda^2 I)^-1, damped only near singularities.
  Eigen::Matrix<double, 7, 6> jp;
  weightedPinv<6, 7>(j, Vector7d::Ones(), PinvOptions{p_.singular_threshold, p_.damping}, jp);
  const Vector6d f_base = jp.transpose() * r;
  if (residual) *residual = (r - j.transpose() * f_base).norm();
  // Arm base -> task frame.
  Eigen::Isometry3d platform = Eigen::Isometry3d::Identity();
  platform.linear() = Eigen::AngleAxisd(s.pose.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d rot = (platform * kin_.model().platform_to_arm_base).linear();
  Vector6d f;
  f.head<3>() = rot * f_base.head<3>();
  f.tail<3>() = rot * f_base.tail<3>();
  return f;
}

const WrenchEstimate& WrenchObserver::update(const RobotStateData& s) {
  double residual = 0;
  const Vector6d f = instantaneous(s, &residual);
  if (samples_ == 0) {
    est_.wrench = f;
  } else {
    est_.wrench += alpha_ * (f - est_.wrench);
  }
  ++samples_;
  est_.utime = s.utime;
  est_.state_seq = s.seq;
  est_.residual_norm = residual;
  est_.valid = samples_ >= warmup_samples_;
  return est_;
}

}  // namespace cocarry

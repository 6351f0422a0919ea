#include "cocarry/control/admittance.hpp"

#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "cocarry/util/parse.hpp"

namespace cocarry {

void AdmittanceParams::validate() const {
  for (int i = 0; i < 3; ++i) {
    if (!(lambda[i] > 0) || !std::isfinite(lambda[i]))
      throw InputError("admittance lambda[" + std::to_string(i) + "] must be positive");
    if (!(psi[i] > 0) || !std::isfinite(psi[i]))
      throw InputError("admittance psi[" + std::to_string(i) + "] must be positive");
    if (!(gamma[i] >= 0) || !std::isfinite(gamma[i]))
      throw InputError("admittance gamma[" + std::to_string(i) + "] must be >= 0");
  }
  if (!(deadband >= 0) || !std::isfinite(deadband)) throw InputError("admittance deadband must be >= 0");
  if (!(dt > 0) || !std::isfinite(dt)) throw InputError("admittance dt must be positive");
}

AdmittanceFilter::AdmittanceFilter(const AdmittanceParams& p) : p_(p) {
  p_.validate();
  for (int i = 0; i < 3; ++i) {
    Eigen::Matrix3d aug = Eigen::Matrix3d::Zero();
    aug(0, 1) = 1.0;
    aug(1, 0) = -p_.gamma[i] / p_.lambda[i];
    aug(1, 1) = -p_.psi[i] / p_.lambda[i];
    aug(1, 2) = 1.0 / p_.lambda[i];
    const Eigen::Matrix3d e = (aug * p_.dt).exp();
    ad_[i] = e.topLeftCorner<2, 2>();
    bd_[i] = e.block<2, 1>(0, 2);
  }
}

double AdmittanceFilter::applyDeadband(double f, double band) {
  if (std::abs(f) <= band) return 0.0;
  return f > 0 ? f - band : f + band;
}

Eigen::Vector3d AdmittanceFilter::step(const Eigen::Vector3d& f) {
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector2d s(x_[i], v_[i]);
    const Eigen::Vector2d n = ad_[i] * s + bd_[i] * applyDeadband(f[i], p_.deadband);
    x_[i] = n[0];
    v_[i] = n[1];
  }
  return v_;
}

void AdmittanceFilter::reset() {
  x_.setZero();
  v_.setZero();
}

void AdmittanceFilter::resetAxis(int axis) {
  x_[axis] = 0;
  v_[axis] = 0;
}

}  // namespace cocarry

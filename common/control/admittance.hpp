#pragma once
// Cartesian admittance at velocity level, eq. (2), per axis:  x_dot_e(s) / f_e(s) = s / (Lambda s^2 + Psi s + Gamma),
// i.e. Lambda x_e'' + Psi x_e' + Gamma x_e = f_e, output x_e'.
// Discretisation: exact zero-order-hold (matrix exponential of the 2x2 state matrix, augmented with the input)
// at the loop period: stable for any positive Lambda, Psi and Gamma >= 0, and exact for piecewise-constant force.
// A symmetric force dead-band removes sensor/observer noise below `deadband` [N] before the filter.
#include <Eigen/Core>
#include <array>

#include "cocarry/util/limits.hpp"

namespace cocarry {

struct AdmittanceParams {
  Eigen::Vector3d lambda{100, 100, 200};  // Lambda [N s^2/m]
  Eigen::Vector3d psi{200, 200, 400};     // Psi [N s/m]
  Eigen::Vector3d gamma{0, 0, 0};         // Gamma [N/m]
  double deadband = 0.3;                  // [N]
  double dt = kControlDt;                 // [s]: the controller's ControllerParams::dt
  void validate() const;
};

class AdmittanceFilter {
 public:
  explicit AdmittanceFilter(const AdmittanceParams& p);
  /// Advances one period with force f [N] (held constant over the period); returns x_e' [m/s].
  Eigen::Vector3d step(const Eigen::Vector3d& f);
  void reset();
  /// Sets only the state of some axes (e.g. for axes the task does not make compliant).
  void resetAxis(int axis);
  const Eigen::Vector3d& velocity() const { return v_; }
  const Eigen::Vector3d& displacement() const { return x_; }
  static double applyDeadband(double f, double band);

 private:
  AdmittanceParams p_;
  // Per axis: [x; v]_{k+1} = Ad [x; v]_k + Bd f_k
  std::array<Eigen::Matrix2d, 3> ad_;
  std::array<Eigen::Vector2d, 3> bd_;
  Eigen::Vector3d x_ = Eigen::Vector3d::Zero(), v_ = Eigen::Vector3d::Zero();
};

}  // namespace cocarry

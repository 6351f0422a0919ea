#include "cocarry/model/pseudoinverse.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace cocarry {

template <int Rows, int Cols>
PinvResult weightedPinv(const Eigen::Matrix<double, Rows, Cols>& j, const Eigen::Matrix<double, Cols, 1>& w_diag,
                        const PinvOptions& opt, Eigen::Matrix<double, Cols, Rows>& j_pinv, bool exact_sigma_min) {
  const Eigen::Matrix<double, Cols, 1> w_inv = w_diag.cwiseInverse();
  const Eigen::Matrix<double, Cols, Rows> wjt = w_inv.asDiagonal() * j.transpose();
  Eigen::Matrix<double, Rows, Rows> a = j * wjt;  // J W^-1 J^T
  PinvResult r;
  r.sigma_min = opt.epsilon;
  const double eps2 = opt.epsilon * opt.epsilon;
  Eigen::Matrix<double, Rows, Rows> shifted = a;
  shifted.diagonal().array() -= eps2;
  const Eigen::LLT<Eigen::Matrix<double, Rows, Rows>> above(shifted);
  // LLT reports failure on a non-positive pivot; a positive definite shifted matrix means s_min^2 > epsilon^2.
  const bool undamped = above.info() == Eigen::Success && (above.matrixLLT().diagonal().array() > 0.0).all();
  if (!undamped || exact_sigma_min) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, Rows, Rows>> eig(a, Eigen::EigenvaluesOnly);
    r.sigma_min = std::sqrt(std::max(0.0, eig.eigenvalues()(0)));
  }
  if (!undamped && r.sigma_min < opt.epsilon) {
    const double ratio = r.sigma_min / opt.epsilon;
    r.lambda2 = (1.0 - ratio * ratio) * opt.lambda_max * opt.lambda_max;
  }
  a.diagonal().array() += r.lambda2;
  const Eigen::LLT<Eigen::Matrix<double, Rows, Rows>> llt(a);
  // J# = W^-1 J^T A^-1  ->  J#^T = A^-1 (W^-1 J^T)^T
  j_pinv = llt.solve(wjt.transpose()).transpose();
  return r;
}

template PinvResult weightedPinv<6, 11>(const Eigen::Matrix<double, 6, 11>&, const Eigen::Matrix<double, 11, 1>&,
                                        const PinvOptions&, Eigen::Matrix<double, 11, 6>&, bool);
template PinvResult weightedPinv<3, 11>(const Eigen::Matrix<double, 3, 11>&, const Eigen::Matrix<double, 11, 1>&,
                                        const PinvOptions&, Eigen::Matrix<double, 11, 3>&, bool);
template PinvResult weightedPinv<3, 7>(const Eigen::Matrix<double, 3, 7>&, const Eigen::Matrix<double, 7, 1>&,
                                       const PinvOptions&, Eigen::Matrix<double, 7, 3>&, bool);
template PinvResult weightedPinv<6, 7>(const Eigen::Matrix<double, 6, 7>&, const Eigen::Matrix<double, 7, 1>&,
                                       const PinvOptions&, Eigen::Matrix<double, 7, 6>&, bool);

}  // namespace cocarry

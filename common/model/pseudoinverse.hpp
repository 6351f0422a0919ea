#pragma once
// Weighted, damped pseudoinverse J# = W^-1 J^T (J W^-1 J^T + lambda^2 I)^-1 and null-space projector I - J# J.
//
// Damping choice (documented): lambda^2 is zero while the smallest singular value s_min of J W^-1/2 is above
// `epsilon`, and rises smoothly to `lambda_max^2` as s_min goes to zero: lambda^2 = (1 - (s_min/eps)^2) lambda_max^2
// (Maciejewski & Klein / Nakamura). Away from singularities this is the exact weighted pseudoinverse
// (J J# = I); near them it stays bounded (|J#| <= 1 / (2 lambda_max) along the singular direction).
// W is diagonal and positive: entries weight the cost v^T W v of each input's motion.
#include <Eigen/Core>

namespace cocarry {

//
// Cost: whether s_min >= epsilon is decided by a Cholesky factorisation of J W^-1 J^T - epsilon^2 I (it succeeds iff
// that matrix is positive definite, i.e. s_min > epsilon); only when it fails is s_min computed (6x6 eigenvalues),
// since only then does it set the damping. The pseudoinverse is the same either way.
struct PinvOptions {
  double epsilon = 0.02;     // singular-value threshold where damping starts [same units as J W^-1/2]
  double lambda_max = 0.04;  // maximal damping
};

struct PinvResult {
  // Smallest singular value of J W^-1/2 when it is below epsilon (or with exact_sigma_min); above epsilon, where J# is
  // undamped, it is reported as epsilon (a lower bound).
  double sigma_min = 0;
  double lambda2 = 0;  // damping used
};

template <int Rows, int Cols>
PinvResult weightedPinv(const Eigen::Matrix<double, Rows, Cols>& j, const Eigen::Matrix<double, Cols, 1>& w_diag,
                        const PinvOptions& opt, Eigen::Matrix<double, Cols, Rows>& j_pinv,
                        bool exact_sigma_min = false);  // true: s_min also above epsilon (costs an eigensolve)

}  // namespace cocarry

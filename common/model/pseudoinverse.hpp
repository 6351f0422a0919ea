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

struct PinvOptions {
  double epsilon = 0.02;     // singular-value threshold where damping starts [same units as J W^-1/2]
  double lambda_max = 0.04;  // maximal damping
};

struct PinvResult {
  double sigma_min = 0;  // smallest singular value of J W^-1/2
  double lambda2 = 0;    // damping used
};

template <int Rows, int Cols>
PinvResult weightedPinv(const Eigen::Matrix<double, Rows, Cols>& j, const Eigen::Matrix<double, Cols, 1>& w_diag,
                        const PinvOptions& opt, Eigen::Matrix<double, Cols, Rows>& j_pinv);

}  // namespace cocarry

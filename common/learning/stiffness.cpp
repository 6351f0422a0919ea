#include "cocarry/learning/stiffness.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace cocarry::learning {
namespace {

void checkShapes(const GmmModel& model, const std::vector<int>& pos, const Eigen::MatrixXd& positions) {
  if (pos.empty()) throw InputError("stiffness: no position dims");
  if (positions.cols() != static_cast<Eigen::Index>(pos.size()))
    throw InputError("stiffness: positions have " + std::to_string(positions.cols()) + " columns, expected " +
                     std::to_string(pos.size()));
  if (positions.rows() == 0) throw InputError("stiffness: no samples");
  if (!positions.allFinite()) throw InputError("stiffness: non-finite positions");
  (void)model;
}

}  // namespace

Eigen::MatrixXd stiffnessDesignMatrix(const GmmModel& model, const std::vector<int>& position_dims,
                                      const Eigen::MatrixXd& positions) {
  checkShapes(model, position_dims, positions);
  const Eigen::MatrixXd w = responsibilities(model, positions, position_dims);  // N x K
  const Eigen::Index n = positions.rows();
  const auto p = static_cast<Eigen::Index>(position_dims.size());
  const int k = model.numComponents();
  Eigen::MatrixXd phi(n * p, k);
  for (int c = 0; c < k; ++c) {
    const Eigen::VectorXd& mu = model.means[static_cast<size_t>(c)];
    for (Eigen::Index i = 0; i < n; ++i)
      for (Eigen::Index j = 0; j < p; ++j)
        phi(i * p + j, c) = w(i, c) * (mu(position_dims[static_cast<size_t>(j)]) - positions(i, j));
  }
  return phi;
}

Eigen::VectorXd nnls(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, int max_iterations) {
  const Eigen::Index n = a.cols();
  if (a.rows() != b.size()) throw std::invalid_argument("nnls: size mismatch");
  if (max_iterations < 0) max_iterations = static_cast<int>(3 * n + 10);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  std::vector<bool> passive(static_cast<size_t>(n), false);
  const double tol = 10.0 * std::numeric_limits<double>::epsilon() * a.cwiseAbs().colwise().sum().maxCoeff() *
                     std::max<Eigen::Index>(a.rows(), n);
  Eigen::VectorXd grad = a.transpose() * (b - a * x);
  auto solvePassive = [&](Eigen::VectorXd& z) {
    std::vector<Eigen::Index> idx;
    for (Eigen::Index j = 0; j < n; ++j)
      if (passive[static_cast<size_t>(j)]) idx.push_back(j);
    Eigen::MatrixXd ap(a.rows(), static_cast<Eigen::Index>(idx.size()));
    for (size_t c = 0; c < idx.size(); ++c) ap.col(static_cast<Eigen::Index>(c)) = a.col(idx[c]);
    const Eigen::VectorXd zp = ap.completeOrthogonalDecomposition().solve(b);
    z.setZero(n);
    for (size_t c = 0; c < idx.size(); ++c) z(idx[c]) = zp(static_cast<Eigen::Index>(c));
  };
  Eigen::VectorXd z(n);
  for (int outer = 0; outer < max_iterations; ++outer) {
    Eigen::Index best = -1;
    double best_g = tol;
    for (Eigen::Index j = 0; j < n; ++j)
      if (!passive[static_cast<size_t>(j)] && grad(j) > best_g) {
        best_g = grad(j);
        best = j;
      }
    if (best < 0) break;
    passive[static_cast<size_t>(best)] = true;
    for (int inner = 0; inner <= n; ++inner) {
      solvePassive(z);
      bool feasible = true;
      for (Eigen::Index j = 0; j < n; ++j)
        if (passive[static_cast<size_t>(j)] && z(j) <= 0.0) feasible = false;
      if (feasible) break;
      double alpha = std::numeric_limits<double>::infinity();
      for (Eigen::Index j = 0; j < n; ++j)
        if (passive[static_cast<size_t>(j)] && z(j) <= 0.0) {
          const double denom = x(j) - z(j);
          alpha = std::min(alpha, denom > 0.0 ? x(j) / denom : 0.0);
        }
      x += alpha * (z - x);
      for (Eigen::Index j = 0; j < n; ++j)
        if (passive[static_cast<size_t>(j)] && x(j) <= tol) {
          passive[static_cast<size_t>(j)] = false;
          x(j) = 0.0;
        }
    }
    for (Eigen::Index j = 0; j < n; ++j) x(j) = passive[static_cast<size_t>(j)] ? std::max(z(j), 0.0) : 0.0;
    grad = a.transpose() * (b - a * x);
  }
  return x;
}

StiffnessResult estimateStiffness(const GmmModel& model, const std::vector<int>& position_dims,
                                  const Eigen::MatrixXd& positions, const Eigen::MatrixXd& forces,
                                  const StiffnessOptions& options) {
  if (forces.rows() != positions.rows() || forces.cols() != positions.cols())
    throw InputError("stiffness: forces must have the same shape as positions (N x p)");
  if (!forces.allFinite()) throw InputError("stiffness: non-finite forces");
  const Eigen::MatrixXd phi = stiffnessDesignMatrix(model, position_dims, positions);
  const Eigen::Index k = phi.cols();
  Eigen::VectorXd f(phi.rows());
  const auto p = positions.cols();
  for (Eigen::Index i = 0; i < positions.rows(); ++i)
    for (Eigen::Index j = 0; j < p; ++j) f(i * p + j) = forces(i, j);
  if (options.biased) {
    if (options.force_dims.size() != static_cast<size_t>(p))
      throw InputError("stiffness: the biased form needs one force dim per position dim");
    // Remove the feed-forward sum_k w_k mu_k^f; K then fits the position-dependent rest.
    const Eigen::MatrixXd w = responsibilities(model, positions, position_dims);
    for (Eigen::Index i = 0; i < positions.rows(); ++i)
      for (Eigen::Index j = 0; j < p; ++j) {
        double ff = 0;
        for (Eigen::Index c = 0; c < w.cols(); ++c) ff += w(i, c) * model.means[c](options.force_dims[j]);
        f(i * p + j) -= ff;
      }
  }

  StiffnessResult res;
  // Reduce the tall system to K x K: Phi = Q R, ||Phi K - f||^2 = ||R K - Q^T f||^2 + const.
  Eigen::MatrixXd r;
  Eigen::VectorXd qtf;
  if (phi.rows() >= k) {
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(phi);
    r = qr.matrixQR().topRows(k).triangularView<Eigen::Upper>();
    qtf = (qr.householderQ().transpose() * f).head(k);
  } else {
    r = phi;
    qtf = f;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(r);
  const Eigen::VectorXd sv = svd.singularValues();
  const double smax = sv.size() ? sv(0) : 0.0;
  const double smin = sv.size() ? sv(sv.size() - 1) : 0.0;
  res.rank = static_cast<int>((sv.array() > options.rank_tol * smax).count());
  res.condition_number = smin > 0.0 ? smax / smin : std::numeric_limits<double>::infinity();
  if (options.non_negative) {
    res.stiffness = nnls(r, qtf);
    res.num_clamped = static_cast<int>((res.stiffness.array() == 0.0).count());
  } else {
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod;
    cod.setThreshold(options.rank_tol);
    cod.compute(r);
    res.stiffness = cod.solve(qtf);
  }
  res.residual_rms = std::sqrt((phi * res.stiffness - f).squaredNorm() / static_cast<double>(f.size()));
  return res;
}

ImpedanceModel::ImpedanceModel(const GmmModel& model, const WeightOptions& options)
    : ImpedanceModel(model, model.inputs, model.stiffness, options) {
  if (model.impedance_form == kImpedanceBiased) {
    if (model.outputs.size() != model.inputs.size())
      throw ModelError("field 'outputs': the biased impedance form needs one force dim per position dim");
    force_means_.resize(static_cast<Eigen::Index>(model.outputs.size()), model.numComponents());
    for (int c = 0; c < model.numComponents(); ++c)
      for (size_t j = 0; j < model.outputs.size(); ++j)
        force_means_(static_cast<Eigen::Index>(j), c) = model.means[c](model.outputs[j]);
  }
}

ImpedanceModel::ImpedanceModel(const GmmModel& model, const std::vector<int>& position_dims,
                               const Eigen::VectorXd& stiffness, const WeightOptions& options)
    : weights_(model, position_dims, options), stiffness_(stiffness), w_(model.numComponents()) {
  if (stiffness_.size() != model.numComponents())
    throw ModelError("field 'stiffness': size " + std::to_string(stiffness_.size()) + ", expected " +
                     std::to_string(model.numComponents()));
}

QueryInfo ImpedanceModel::force(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> f) {
  const QueryInfo info = weights_.compute(x, w_);
  const Eigen::MatrixXd& mu = weights_.inputMeans();
  f.setZero();
  for (Eigen::Index c = 0; c < mu.cols(); ++c) {
    const double g = w_(c) * stiffness_(c);
    for (Eigen::Index j = 0; j < mu.rows(); ++j) f(j) += g * (mu(j, c) - x(j));
    if (force_means_.size())
      for (Eigen::Index j = 0; j < mu.rows(); ++j) f(j) += w_(c) * force_means_(j, c);
  }
  return info;
}

Eigen::MatrixXd ImpedanceModel::forces(const Eigen::MatrixXd& positions) {
  Eigen::MatrixXd out(positions.rows(), positions.cols());
  Eigen::VectorXd x(positions.cols()), f(positions.cols());
  for (Eigen::Index i = 0; i < positions.rows(); ++i) {
    x = positions.row(i).transpose();
    force(x, f);
    out.row(i) = f.transpose();
  }
  return out;
}

}  // namespace cocarry::learning

#include "cocarry/learning/kmeans.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "cocarry/learning/gmm_kernels.hpp"

namespace cocarry::learning {
namespace {

// Nearest centre (the lowest index among ties) of every point and its squared distance: the vectorised row kernel
// of gmm_kernels on the points as rows (Xt = X^T, N x D). Returns whether any label changed.
bool assignNearest(const Eigen::MatrixXd& Xt, const Eigen::MatrixXd& C, std::vector<int>& labels,
                   Eigen::VectorXd& min_d, Eigen::VectorXd& lab) {
  return detail::assignNearestRows(Xt, C, labels, min_d, lab);
}

// Index drawn with probability proportional to weights (uniform if all weights are zero).
Eigen::Index drawWeighted(const Eigen::VectorXd& cumulative, std::mt19937_64& rng) {
  const double total = cumulative(cumulative.size() - 1);
  if (!(total > 0.0)) {
    std::uniform_int_distribution<Eigen::Index> uni(0, cumulative.size() - 1);
    return uni(rng);
  }
  std::uniform_real_distribution<double> u(0.0, total);
  const double r = u(rng);
  const double* begin = cumulative.data();
  const double* it = std::upper_bound(begin, begin + cumulative.size(), r);
  return std::min<Eigen::Index>(it - begin, cumulative.size() - 1);
}

void checkArgs(const Eigen::MatrixXd& points, int k) {
  if (k < 1 || k > points.cols())
    throw std::invalid_argument("kmeans: need 1 <= k <= number of points (k=" + std::to_string(k) +
                                ", N=" + std::to_string(points.cols()) + ")");
}

}  // namespace

Eigen::MatrixXd kmeansPlusPlus(const Eigen::MatrixXd& points, int k, std::mt19937_64& rng) {
  checkArgs(points, k);
  const Eigen::Index n = points.cols();
  const int trials = 2 + static_cast<int>(std::log(static_cast<double>(k)));
  Eigen::MatrixXd centers(points.rows(), k);
  std::uniform_int_distribution<Eigen::Index> uni(0, n - 1);
  centers.col(0) = points.col(uni(rng));
  Eigen::VectorXd closest = (points.colwise() - centers.col(0)).colwise().squaredNorm().transpose();
  Eigen::VectorXd cumulative(n);
  Eigen::VectorXd candidate_d(n);
  Eigen::VectorXd best_d(n);
  for (int c = 1; c < k; ++c) {
    std::partial_sum(closest.data(), closest.data() + n, cumulative.data());
    double best_pot = std::numeric_limits<double>::infinity();
    Eigen::Index best_idx = 0;
    for (int t = 0; t < trials; ++t) {
      const Eigen::Index idx = drawWeighted(cumulative, rng);
      candidate_d = (points.colwise() - points.col(idx)).colwise().squaredNorm().transpose().cwiseMin(closest);
      const double pot = candidate_d.sum();
      if (pot < best_pot) {
        best_pot = pot;
        best_idx = idx;
        best_d = candidate_d;
      }
    }
    centers.col(c) = points.col(best_idx);
    closest = best_d;
  }
  return centers;
}

KMeansResult kmeans(const Eigen::MatrixXd& points, int k, std::mt19937_64& rng, const KMeansOptions& options) {
  checkArgs(points, k);
  const Eigen::Index n = points.cols();
  const Eigen::Index d = points.rows();
  KMeansResult res;
  res.centers = kmeansPlusPlus(points, k, rng);
  res.labels.assign(static_cast<size_t>(n), -1);
  const Eigen::VectorXd mean = points.rowwise().mean();
  const double mean_var = (points.colwise() - mean).squaredNorm() / static_cast<double>(n * d);
  const double shift_tol = options.tol * mean_var;
  Eigen::VectorXd min_d(n), lab(n);
  Eigen::MatrixXd sums(d, k);
  Eigen::VectorXd counts(k);
  const Eigen::MatrixXd xt = points.transpose();  // rows for the assignment kernel
  for (int it = 0; it < std::max(1, options.max_iterations); ++it) {
    res.iterations = it + 1;
    bool changed = assignNearest(xt, res.centers, res.labels, min_d, lab);
    sums.setZero();
    counts.setZero();
    const double* p = points.data();
    double* sp = sums.data();
    for (Eigen::Index i = 0; i < n; ++i) {
      const int l = res.labels[static_cast<size_t>(i)];
      for (Eigen::Index j = 0; j < d; ++j) sp[l * d + j] += p[i * d + j];
      counts(l) += 1.0;
    }
    // Relocate empty clusters to the points farthest from their centres.
    for (int c = 0; c < k; ++c) {
      if (counts(c) > 0.0) continue;
      Eigen::Index far = 0;
      min_d.maxCoeff(&far);
      const int old = res.labels[static_cast<size_t>(far)];
      if (counts(old) <= 1.0) continue;  // cannot steal the only member (duplicated data)
      sums.col(old) -= points.col(far);
      counts(old) -= 1.0;
      sums.col(c) = points.col(far);
      counts(c) = 1.0;
      res.labels[static_cast<size_t>(far)] = c;
      min_d(far) = 0.0;
      changed = true;
    }
    double shift = 0.0;
    for (int c = 0; c < k; ++c) {
      if (counts(c) <= 0.0) continue;
      const Eigen::VectorXd nc = sums.col(c) / counts(c);
      shift += (nc - res.centers.col(c)).squaredNorm();
      res.centers.col(c) = nc;
    }
    if (!changed || shift <= shift_tol) {
      res.converged = true;
      break;
    }
  }
  // Final assignment and inertia for the final centres.
  assignNearest(xt, res.centers, res.labels, min_d, lab);
  res.inertia = min_d.sum();
  return res;
}

}  // namespace cocarry::learning

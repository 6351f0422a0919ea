#include "learning/kmeans.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace cocarry::learning {
namespace {

// Squared distances of every point (column of X) to every centre (column of C): returns K x N.
void squaredDistances(const Eigen::MatrixXd& X, const Eigen::VectorXd& x_sq, const Eigen::MatrixXd& C,
                      Eigen::MatrixXd& out) {
  out.noalias() = -2.0 * C.transpose() * X;
  out.colwise() += C.colwise().squaredNorm().transpose();
  out.rowwise() += x_sq.transpose();
  out = out.cwiseMax(0.0);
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
  const Eigen::VectorXd x_sq = points.colwise().squaredNorm().transpose();
  Eigen::MatrixXd dist(k, n);
  Eigen::VectorXd min_d(n);
  Eigen::MatrixXd sums(d, k);
  Eigen::VectorXd counts(k);
  for (int it = 0; it < std::max(1, options.max_iterations); ++it) {
    res.iterations = it + 1;
    squaredDistances(points, x_sq, res.centers, dist);
    bool changed = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::Index best = 0;
      min_d(i) = dist.col(i).minCoeff(&best);
      if (res.labels[static_cast<size_t>(i)] != static_cast<int>(best)) changed = true;
      res.labels[static_cast<size_t>(i)] = static_cast<int>(best);
    }
    sums.setZero();
    counts.setZero();
    for (Eigen::Index i = 0; i < n; ++i) {
      const int l = res.labels[static_cast<size_t>(i)];
      sums.col(l) += points.col(i);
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
  squaredDistances(points, x_sq, res.centers, dist);
  res.inertia = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    Eigen::Index best = 0;
    res.inertia += dist.col(i).minCoeff(&best);
    res.labels[static_cast<size_t>(i)] = static_cast<int>(best);
  }
  return res;
}

}  // namespace cocarry::learning

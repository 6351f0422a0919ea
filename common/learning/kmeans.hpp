#pragma once
// k-means clustering (Lloyd) with k-means++ seeding; used to initialise EM.
#include <Eigen/Dense>
#include <random>
#include <vector>

namespace cocarry::learning {

struct KMeansOptions {
  int max_iterations = 300;
  /// Converged when the summed squared centre shift is below tol * (mean per-dimension variance of the
  /// data), as in scikit-learn; or when no label changes.
  double tol = 1e-4;
};

struct KMeansResult {
  Eigen::MatrixXd centers;  ///< D x K, same units as the points
  std::vector<int> labels;  ///< size N, in [0, K)
  double inertia = 0.0;     ///< sum of squared distances to the assigned centre [units^2]
  int iterations = 0;
  bool converged = false;
};

/// k-means++ seeding (greedy variant with 2 + floor(ln K) candidate draws per centre, as scikit-learn).
/// `points` is D x N (one point per column). Requires 1 <= k <= N. Returns D x K centres (chosen points).
/// Degenerate data (all points identical) is handled by uniform draws.
Eigen::MatrixXd kmeansPlusPlus(const Eigen::MatrixXd& points, int k, std::mt19937_64& rng);

/// Lloyd's k-means from k-means++ seeds. `points` is D x N (one point per column), 1 <= k <= N.
/// An empty cluster is moved to the point farthest from its current centre. Deterministic for a given
/// rng state.
KMeansResult kmeans(const Eigen::MatrixXd& points, int k, std::mt19937_64& rng, const KMeansOptions& options = {});

}  // namespace cocarry::learning

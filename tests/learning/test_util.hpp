#pragma once
// Shared helpers for the learning tests: sampling from known mixtures.
#include <Eigen/Dense>
#include <random>
#include <vector>

namespace cocarry::learning::test {

/// Draws `counts[k]` samples from N(means[k], covs[k]) for each k; rows = samples; labels optional.
inline Eigen::MatrixXd sampleMixture(const std::vector<Eigen::VectorXd>& means,
                                     const std::vector<Eigen::MatrixXd>& covs, const std::vector<int>& counts,
                                     std::uint64_t seed, std::vector<int>* labels = nullptr) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  int n = 0;
  for (int c : counts) n += c;
  const auto d = means[0].size();
  Eigen::MatrixXd x(n, d);
  int row = 0;
  for (size_t k = 0; k < means.size(); ++k) {
    const Eigen::MatrixXd l = covs[k].llt().matrixL();
    for (int i = 0; i < counts[k]; ++i, ++row) {
      Eigen::VectorXd z(d);
      for (Eigen::Index j = 0; j < d; ++j) z(j) = g(rng);
      x.row(row) = (means[k] + l * z).transpose();
      if (labels) labels->push_back(static_cast<int>(k));
    }
  }
  return x;
}

}  // namespace cocarry::learning::test

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "cocarry/learning/gmm.hpp"
#include "cocarry/learning/kmeans.hpp"
#include "test_util.hpp"

namespace cocarry::learning {
namespace {

using test::sampleMixture;

Eigen::MatrixXd cov2(double sx, double sy, double rho) {
  Eigen::MatrixXd c(2, 2);
  c << sx * sx, rho * sx * sy, rho * sx * sy, sy * sy;
  return c;
}

Eigen::VectorXd vec2(double a, double b) {
  return Eigen::Vector2d(a, b);
}

Eigen::MatrixXd overlapping(std::uint64_t seed) {
  return sampleMixture({vec2(0, 0), vec2(2, 1), vec2(-1, 2.5), vec2(3, -2)},
                       {cov2(1, 0.7, 0.3), cov2(1.2, 1, -0.5), cov2(0.6, 1.3, 0.2), cov2(1, 1, 0)},
                       {400, 300, 250, 250}, seed);
}

void expectFiniteValidModel(const GmmFitResult& r) {
  EXPECT_NO_THROW(r.model.validate());
  EXPECT_TRUE(std::isfinite(r.status.mean_log_likelihood));
  for (const double h : r.status.log_likelihood_history) EXPECT_TRUE(std::isfinite(h));
}

TEST(KMeans, FindsSeparatedClustersAndIsReproducible) {
  const Eigen::MatrixXd x = sampleMixture({vec2(0, 0), vec2(20, 0), vec2(0, 20)},
                                          {cov2(1, 1, 0), cov2(1, 1, 0), cov2(1, 1, 0)}, {100, 100, 100}, 3);
  std::mt19937_64 rng(5), rng2(5);
  const KMeansResult a = kmeans(x.transpose(), 3, rng);
  const KMeansResult b = kmeans(x.transpose(), 3, rng2);
  EXPECT_TRUE(a.converged);
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.centers, b.centers);
  // Every true cluster maps to one label.
  for (int c = 0; c < 3; ++c)
    for (int i = 1; i < 100; ++i)
      EXPECT_EQ(a.labels[static_cast<size_t>(c * 100 + i)], a.labels[static_cast<size_t>(c * 100)]);
  EXPECT_THROW(kmeans(x.transpose(), 301, rng), std::invalid_argument);
}

TEST(Gmm, EmNeverDecreasesLogLikelihood) {
  const Eigen::MatrixXd x = overlapping(11);
  for (const std::uint64_t seed : {0u, 1u, 2u}) {
    GmmFitOptions o;
    o.num_components = 4;
    o.tol = 1e-12;
    o.max_iterations = 400;
    o.restarts = 1;
    o.seed = seed;
    const GmmFitResult r = fitGmm(x, o);
    ASSERT_TRUE(r.status.reseed_iterations.empty());
    const auto& h = r.status.log_likelihood_history;
    ASSERT_GT(h.size(), 10u);
    for (size_t i = 1; i < h.size(); ++i) EXPECT_GE(h[i], h[i - 1] - 1e-10) << "iteration " << i;
    EXPECT_DOUBLE_EQ(h.back(), r.status.mean_log_likelihood);
  }
}

TEST(Gmm, RecoversSeparatedMixtureWithinSamplingError) {
  const std::vector<Eigen::VectorXd> mu = {vec2(0, 0), vec2(12, 1), vec2(-3, 14)};
  const std::vector<Eigen::MatrixXd> cov = {cov2(1, 0.5, 0.3), cov2(2, 1, -0.6), cov2(0.8, 1.5, 0)};
  const std::vector<int> counts = {1500, 1000, 500};
  const Eigen::MatrixXd x = sampleMixture(mu, cov, counts, 42);
  GmmFitOptions o;
  o.num_components = 3;
  o.seed = 7;
  const GmmFitResult r = fitGmm(x, o);
  ASSERT_TRUE(r.status.converged);
  for (size_t k = 0; k < 3; ++k) {
    int best = 0;
    double bd = 1e300;
    for (int c = 0; c < 3; ++c) {
      const double dist = (r.model.means[static_cast<size_t>(c)] - mu[k]).norm();
      if (dist < bd) {
        bd = dist;
        best = c;
      }
    }
    const double nk = counts[k];
    for (int j = 0; j < 2; ++j) {
      const double sigma = std::sqrt(cov[k](j, j));
      EXPECT_NEAR(r.model.means[static_cast<size_t>(best)](j), mu[k](j), 4.0 * sigma / std::sqrt(nk));
      // Variance estimate: std error of a variance ~ sigma^2 sqrt(2/N).
      EXPECT_NEAR(r.model.covariances[static_cast<size_t>(best)](j, j), cov[k](j, j),
                  4.0 * cov[k](j, j) * std::sqrt(2.0 / nk));
    }
    const double p = nk / 3000.0;
    EXPECT_NEAR(r.model.priors(best), p, 4.0 * std::sqrt(p * (1 - p) / 3000.0));
  }
}

TEST(Gmm, ModelInOriginalUnitsMatchesFitLikelihood) {
  Eigen::MatrixXd x = overlapping(3);
  x.col(0) *= 0.01;  // metres-like
  x.col(1) *= 30.0;  // newtons-like
  x.col(1).array() += 100.0;
  GmmFitOptions o;
  o.num_components = 4;
  const GmmFitResult r = fitGmm(x, o, {"z", "f"}, {"m", "N"});
  EXPECT_NEAR(meanLogLikelihood(r.model, x), r.status.mean_log_likelihood, 1e-9);
  EXPECT_EQ(r.model.dim_units[1], "N");
  EXPECT_NEAR(r.model.norm_offset(1), x.col(1).mean(), 1e-9);
  // Scaling the data by c shifts the mean log-likelihood by exactly -log c per scaled dim.
  Eigen::MatrixXd y = x;
  y.col(0) *= 1000.0;
  const GmmFitResult ry = fitGmm(y, o);
  EXPECT_NEAR(ry.status.mean_log_likelihood, r.status.mean_log_likelihood - std::log(1000.0), 1e-6);
}

TEST(Gmm, ReproducibleWithSeed) {
  const Eigen::MatrixXd x = overlapping(5);
  GmmFitOptions o;
  o.num_components = 5;
  o.seed = 1234;
  const GmmFitResult a = fitGmm(x, o);
  const GmmFitResult b = fitGmm(x, o);
  EXPECT_EQ(a.model.priors, b.model.priors);
  for (size_t c = 0; c < 5; ++c) {
    EXPECT_EQ(a.model.means[c], b.model.means[c]);
    EXPECT_EQ(a.model.covariances[c], b.model.covariances[c]);
  }
  EXPECT_EQ(a.status.log_likelihood_history, b.status.log_likelihood_history);
  EXPECT_EQ(a.status.restarts, 3);
  EXPECT_EQ(a.status.restart_log_likelihoods.size(), 3u);
  for (const double l : a.status.restart_log_likelihoods) EXPECT_LE(l, a.status.mean_log_likelihood);
}

TEST(Gmm, FiniteOnDuplicatedPoints) {
  Eigen::MatrixXd x(200, 3);
  x.rowwise() = Eigen::RowVector3d(1.0, -2.0, 3.0);
  GmmFitOptions o;
  o.num_components = 3;
  expectFiniteValidModel(fitGmm(x, o));
  // Half the data a single duplicated point, half a blob.
  Eigen::MatrixXd y = sampleMixture({Eigen::Vector3d(0, 0, 0)}, {Eigen::Matrix3d::Identity()}, {400}, 9);
  y.topRows(200).rowwise() = Eigen::RowVector3d(5, 5, 5);
  o.num_components = 4;
  const GmmFitResult r = fitGmm(y, o);
  expectFiniteValidModel(r);
  EXPECT_TRUE(meanLogLikelihood(r.model, y) > -10.0);
}

TEST(Gmm, FiniteOnCollinearData) {
  Eigen::MatrixXd x(500, 3);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 500; ++i) {
    const double t = u(rng);
    x.row(i) << t, 2 * t + 1, -0.5 * t;
  }
  GmmFitOptions o;
  o.num_components = 4;
  expectFiniteValidModel(fitGmm(x, o));
}

TEST(Gmm, FiniteWithKCloseToN) {
  const Eigen::MatrixXd x = overlapping(2).topRows(12);
  GmmFitOptions o;
  o.num_components = 10;
  const GmmFitResult r = fitGmm(x, o);
  expectFiniteValidModel(r);
  o.num_components = 12;
  expectFiniteValidModel(fitGmm(x, o));
  o.num_components = 13;
  EXPECT_THROW(fitGmm(x, o), InputError);
  o.num_components = 0;
  EXPECT_THROW(fitGmm(x, o), InputError);
}

TEST(Gmm, ReseedsCollapsedComponent) {
  // One far outlier and K=3 on two clusters: whatever happens, the fit must stay finite and valid.
  const Eigen::MatrixXd blobs =
      sampleMixture({vec2(0, 0), vec2(10, 10)}, {cov2(1, 1, 0), cov2(1, 1, 0)}, {300, 300}, 4);
  Eigen::MatrixXd x(blobs.rows() + 1, 2);
  x << blobs, Eigen::RowVector2d(60, -60);  // the outlier: k-means++ gives it its own centre, N_k = 1 < 50
  GmmFitOptions o;
  o.num_components = 3;
  o.collapse_min_points = 50.0;  // force the reseed path
  const GmmFitResult r = fitGmm(x, o);
  expectFiniteValidModel(r);
  // The point of the test: a reseed happened, and the status says when.
  std::printf("[ gmm ] reseed iterations:");
  for (int it : r.status.reseed_iterations) std::printf(" %d", it);
  std::printf("\n");
  ASSERT_FALSE(r.status.reseed_iterations.empty());
  EXPECT_EQ(r.status.reseed_iterations.front(), 1);  // the outlier's component collapses at the first M-step
  EXPECT_LE(static_cast<int>(r.status.reseed_iterations.size()), o.max_reseeds);
}

TEST(Gmm, ResponsibilitiesSumToOneAndMarginalMatches) {
  const Eigen::MatrixXd x = overlapping(8);
  GmmFitOptions o;
  o.num_components = 3;
  const GmmFitResult r = fitGmm(x, o);
  const Eigen::MatrixXd w = responsibilities(r.model, x);
  EXPECT_LT((w.rowwise().sum().array() - 1.0).abs().maxCoeff(), 1e-12);
  const Eigen::MatrixXd w0 = responsibilities(r.model, x, {0});
  const Eigen::MatrixXd w0b = responsibilities(r.model, x.col(0), {0});
  EXPECT_LT((w0 - w0b).cwiseAbs().maxCoeff(), 1e-15);
  const GmmModel m0 = marginal(r.model, {0});
  EXPECT_LT((responsibilities(m0, x.col(0)) - w0).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Gmm, BicSelectsTrueComponentCount) {
  const Eigen::MatrixXd x = sampleMixture({vec2(0, 0), vec2(8, 0), vec2(0, 8)},
                                          {cov2(1, 1, 0.2), cov2(1, 0.5, 0), cov2(0.7, 1, 0)}, {300, 300, 300}, 6);
  GmmFitOptions o;
  const BicResult b = bicSweep(x, 1, 6, o);
  ASSERT_EQ(b.entries.size(), 6u);
  EXPECT_EQ(b.best_k, 3);
  EXPECT_EQ(numFreeParameters(3, 2), 2 + 6 + 9);
  EXPECT_THROW(bicSweep(x, 5, 2, o), InputError);
}

}  // namespace
}  // namespace cocarry::learning

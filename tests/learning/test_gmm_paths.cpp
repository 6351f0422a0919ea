// GMM fitting paths the basic tests do not reach: results independent of the thread count on more rows than one
// E-step chunk (4096), the k-means subsample initialisation, the reseed of a collapsed component and its
// wsum == 0 fallback (every component collapsed). Expected values are computed here from the formulas
// (hard-label M-step, Gaussian log-density), not taken from the implementation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "cocarry/learning/gmm.hpp"
#include "cocarry/learning/gmm_kernels.hpp"
#include "test_util.hpp"

namespace cocarry::learning {
namespace {

using test::sampleMixture;

constexpr int kChunkRows = 4096;  // gmm.cpp's E-step chunk (documented in GmmFitOptions::num_threads)

Eigen::MatrixXd cov2(double sx, double sy, double rho) {
  Eigen::MatrixXd c(2, 2);
  c << sx * sx, rho * sx * sy, rho * sx * sy, sy * sy;
  return c;
}
Eigen::VectorXd vec2(double a, double b) {
  return Eigen::Vector2d(a, b);
}

// An independent mixture: priors, means, covariances in original units.
struct Mixture {
  std::vector<double> priors;
  std::vector<Eigen::VectorXd> means;
  std::vector<Eigen::MatrixXd> covs;
};

// log N(x | mu, S) written out: -0.5 (D log 2 pi + log det S + (x-mu)^T S^-1 (x-mu)).
double logGauss(const Eigen::VectorXd& x, const Eigen::VectorXd& mu, const Eigen::MatrixXd& s) {
  const Eigen::LLT<Eigen::MatrixXd> llt(s);
  const Eigen::VectorXd y = llt.matrixL().solve(x - mu);
  const double log_det = 2.0 * llt.matrixL().toDenseMatrix().diagonal().array().log().sum();
  return -0.5 * (static_cast<double>(x.size()) * std::log(2 * M_PI) + log_det + y.squaredNorm());
}
// log sum_k pi_k N(x | mu_k, S_k), by log-sum-exp.
double logMix(const Mixture& m, const Eigen::VectorXd& x) {
  std::vector<double> l;
  for (size_t k = 0; k < m.priors.size(); ++k) l.push_back(std::log(m.priors[k]) + logGauss(x, m.means[k], m.covs[k]));
  const double mx = *std::max_element(l.begin(), l.end());
  double s = 0;
  for (double v : l) s += std::exp(v - mx);
  return mx + std::log(s);
}
// The M-step of a hard assignment as GmmFitOptions documents it: prior n_k / N, sample mean, population covariance
// plus reg_rel * var_d (var_d: variance of dimension d over all the data) on the diagonal.
Mixture hardLabelMixture(const Eigen::MatrixXd& x, const std::vector<int>& labels, int k, double reg_rel) {
  const Eigen::Index n = x.rows(), d = x.cols();
  const Eigen::RowVectorXd mean_all = x.colwise().mean();
  const Eigen::RowVectorXd var_all = (x.rowwise() - mean_all).colwise().squaredNorm() / static_cast<double>(n);
  Mixture m;
  for (int c = 0; c < k; ++c) {
    std::vector<Eigen::Index> rows;
    for (Eigen::Index i = 0; i < n; ++i)
      if (labels[static_cast<size_t>(i)] == c) rows.push_back(i);
    Eigen::MatrixXd xc(static_cast<Eigen::Index>(rows.size()), d);
    for (size_t r = 0; r < rows.size(); ++r) xc.row(static_cast<Eigen::Index>(r)) = x.row(rows[r]);
    const Eigen::RowVectorXd mu = xc.colwise().mean();
    const Eigen::MatrixXd centred = xc.rowwise() - mu;
    Eigen::MatrixXd s = centred.transpose() * centred / static_cast<double>(rows.size());
    s.diagonal() += reg_rel * var_all.transpose();
    m.priors.push_back(static_cast<double>(rows.size()) / static_cast<double>(n));
    m.means.push_back(mu.transpose());
    m.covs.push_back(s);
  }
  return m;
}
double meanLogMix(const Mixture& m, const Eigen::MatrixXd& x) {
  double s = 0;
  for (Eigen::Index i = 0; i < x.rows(); ++i) s += logMix(m, x.row(i).transpose());
  return s / static_cast<double>(x.rows());
}

void expectBitIdentical(const GmmFitResult& a, const GmmFitResult& b, const std::string& what) {
  EXPECT_TRUE(a.model.priors == b.model.priors) << what;
  for (size_t c = 0; c < a.model.means.size(); ++c) {
    EXPECT_TRUE(a.model.means[c] == b.model.means[c]) << what << " component " << c;
    EXPECT_TRUE(a.model.covariances[c] == b.model.covariances[c]) << what << " component " << c;
  }
  EXPECT_EQ(a.status.log_likelihood_history, b.status.log_likelihood_history) << what;
  EXPECT_EQ(a.status.iterations, b.status.iterations) << what;
}

// Index of the row of x equal to v (within rounding of the normalisation round trip), or -1.
Eigen::Index rowOf(const Eigen::MatrixXd& x, const Eigen::VectorXd& v) {
  for (Eigen::Index i = 0; i < x.rows(); ++i)
    if ((x.row(i).transpose() - v).cwiseAbs().maxCoeff() <= 1e-12 * std::max(1.0, v.cwiseAbs().maxCoeff())) return i;
  return -1;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------------------

TEST(GmmThreads, ResultsAreBitIdenticalForAnyThreadCountOnSeveralChunks) {
  // 3 full chunks and a partial one; overlapping components so that every chunk contributes to every component.
  const Eigen::MatrixXd x =
      sampleMixture({Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(2, 1, -1), Eigen::Vector3d(-1, 2, 1)},
                    {Eigen::Matrix3d::Identity(), 0.7 * Eigen::Matrix3d::Identity(), 1.3 * Eigen::Matrix3d::Identity()},
                    {5000, 4500, 4000}, 21);
  ASSERT_GT(x.rows(), 3 * kChunkRows);
  GmmFitOptions o;
  o.num_components = 4;
  o.restarts = 1;
  o.max_iterations = 15;
  o.tol = 0;  // always 15 iterations: many reductions to disagree in
  o.seed = 3;
  o.num_threads = 1;
  const GmmFitResult one = fitGmm(x, o);
  ASSERT_EQ(one.status.iterations, 15);
  for (const int t : {2, 3, 4, 7}) {
    o.num_threads = t;
    expectBitIdentical(one, fitGmm(x, o), "threads " + std::to_string(t));
  }
  // And the returned model's likelihood is the one reported.
  EXPECT_NEAR(meanLogLikelihood(one.model, x), one.status.mean_log_likelihood, 1e-9);
}

// ---------------------------------------------------------------------------------------------------------------

TEST(GmmKMeansSubsample, UsedOnlyAboveKmeansMaxPointsAndLabelsEveryPoint) {
  const Eigen::MatrixXd x =
      sampleMixture({vec2(0, 0), vec2(1.5, 1), vec2(-1, 1.8)},
                    {cov2(1, 0.8, 0.3), cov2(0.9, 1.1, -0.4), cov2(0.7, 1, 0.1)}, {1200, 1000, 800}, 13);
  const auto n = static_cast<int>(x.rows());
  GmmFitOptions o;
  o.num_components = 3;
  o.restarts = 1;
  o.seed = 9;
  o.kmeans_max_points = 0;  // never subsample
  const GmmFitResult all = fitGmm(x, o);
  // At the boundary (N == kmeans_max_points) and when the subsample could not hold K points: no subsample.
  o.kmeans_max_points = n;
  expectBitIdentical(all, fitGmm(x, o), "kmeans_max_points = N");
  o.kmeans_max_points = 2;  // < K
  expectBitIdentical(all, fitGmm(x, o), "kmeans_max_points < K");
  // One point fewer than N: the subsample branch (a different random draw, so a different initialisation).
  o.kmeans_max_points = n - 1;
  const GmmFitResult sub = fitGmm(x, o);
  EXPECT_NE(sub.status.log_likelihood_history.front(), all.status.log_likelihood_history.front());
  EXPECT_NO_THROW(sub.model.validate());
}

TEST(GmmKMeansSubsample, InitialModelIsTheHardLabelFitOfAllPoints) {
  // Clusters 40 sigma apart: whichever 30 points the subsample draws, k-means puts one centre in each cluster and
  // the nearest-centre labels of ALL 6000 points are the true ones. The initial model (history entry 0) must then be
  // the M-step of the true labels over all points, computed here independently. Had only the subsample been
  // labelled, its priors and covariances (30 points) would differ at the 10 % level.
  std::vector<int> labels;
  const Eigen::MatrixXd x =
      sampleMixture({vec2(0, 0), vec2(40, 0), vec2(0, 40)}, {cov2(1, 1, 0.2), cov2(1.5, 0.8, 0), cov2(0.6, 1.2, -0.3)},
                    {3000, 2000, 1000}, 17, &labels);
  GmmFitOptions o;
  o.num_components = 3;
  o.restarts = 1;
  o.seed = 4;
  o.kmeans_max_points = 30;
  o.max_iterations = 0;  // the initial model only
  const GmmFitResult r = fitGmm(x, o);
  const Mixture ref = hardLabelMixture(x, labels, 3, o.reg_rel);
  // Summation order differs (chunked products vs. per-row sums): agreement to ~1e-12 nats per sample.
  EXPECT_NEAR(r.status.log_likelihood_history.front(), meanLogMix(ref, x), 1e-9);
  // The model returned after 0 iterations is that initial model: match it component by component.
  for (int c = 0; c < 3; ++c) {
    int best = 0;
    for (int j = 1; j < 3; ++j)
      if ((r.model.means[static_cast<size_t>(j)] - ref.means[static_cast<size_t>(c)]).norm() <
          (r.model.means[static_cast<size_t>(best)] - ref.means[static_cast<size_t>(c)]).norm())
        best = j;
    const auto b = static_cast<size_t>(best);
    EXPECT_LT((r.model.means[b] - ref.means[static_cast<size_t>(c)]).norm(), 1e-9) << c;
    EXPECT_LT((r.model.covariances[b] - ref.covs[static_cast<size_t>(c)]).norm(), 1e-9) << c;
    EXPECT_NEAR(r.model.priors(best), ref.priors[static_cast<size_t>(c)], 1e-12) << c;
  }
}

// ---------------------------------------------------------------------------------------------------------------

namespace {
// Two clusters of 300 and a tight group of 6 far points: K = 3 k-means gives the 6 points their own component,
// whose N_k = 6 < collapse_min_points = 10: it collapses at the first M-step.
Eigen::MatrixXd withSmallFarGroup(std::vector<int>* labels) {
  return sampleMixture({vec2(0, 0), vec2(10, 10), vec2(40, -40)}, {cov2(1, 1, 0), cov2(1, 1, 0), cov2(0.3, 0.3, 0)},
                       {300, 300, 6}, 4, labels);
}
}  // namespace

TEST(GmmReseed, CollapsedComponentMovesToTheWorstExplainedSampleWithTheAverageCovariance) {
  std::vector<int> labels;
  const Eigen::MatrixXd x = withSmallFarGroup(&labels);
  const auto n = static_cast<double>(x.rows());
  GmmFitOptions o;
  o.num_components = 3;
  o.restarts = 1;
  o.collapse_min_points = 10.0;
  o.max_iterations = 1;  // the model returned is the one just reseeded
  const GmmFitResult r = fitGmm(x, o);
  ASSERT_EQ(r.status.reseed_iterations, std::vector<int>{1});
  // The collapsed component is identified by its covariance: the prior-weighted average of the other two.
  int found = -1;
  for (int j = 0; j < 3; ++j) {
    Eigen::MatrixXd avg = Eigen::MatrixXd::Zero(2, 2);
    double w = 0;
    for (int i = 0; i < 3; ++i)
      if (i != j) {
        avg += r.model.priors(i) * r.model.covariances[static_cast<size_t>(i)];
        w += r.model.priors(i);
      }
    if ((r.model.covariances[static_cast<size_t>(j)] - avg / w).norm() <= 1e-12 * avg.norm() / w) found = j;
  }
  ASSERT_GE(found, 0) << "no component has the prior-weighted average covariance of the others";
  const auto f = static_cast<size_t>(found);
  // Its mean is a data sample: the one the k-means initial model explains worst (computed here from the true
  // labels, which k-means finds on clusters this far apart).
  const Mixture init = hardLabelMixture(x, labels, 3, o.reg_rel);
  Eigen::Index worst = 0;
  double worst_ll = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    const double l = logMix(init, x.row(i).transpose());
    if (l < worst_ll) {
      worst_ll = l;
      worst = i;
    }
  }
  EXPECT_EQ(rowOf(x, r.model.means[f]), worst)
      << "reseeded at " << r.model.means[f].transpose() << ", worst sample " << x.row(worst);
  // Its prior: min(1/K, 2 max(1, collapse_min_points) / N) = 20/606, then all priors renormalised; the collapsed
  // component had N_k = 6 (the far group's responsibilities to the others are ~exp(-800)).
  const double q = std::min(1.0 / 3, 2 * 10.0 / n);
  EXPECT_NEAR(r.model.priors(found), q / (1 - 6 / n + q), 1e-9);
  EXPECT_NEAR(r.model.priors.sum(), 1.0, 1e-12);
}

TEST(GmmReseed, FullFitReportsTheReseedAndEmIsMonotoneElsewhere) {
  const Eigen::MatrixXd x = withSmallFarGroup(nullptr);
  GmmFitOptions o;
  o.num_components = 3;
  o.restarts = 1;
  o.collapse_min_points = 10.0;
  o.tol = 1e-10;
  const GmmFitResult r = fitGmm(x, o);
  ASSERT_FALSE(r.status.reseed_iterations.empty());
  EXPECT_EQ(r.status.reseed_iterations.front(), 1);
  EXPECT_LE(static_cast<int>(r.status.reseed_iterations.size()), o.max_reseeds);
  EXPECT_NO_THROW(r.model.validate());
  // EM never lowers the likelihood, except at an iteration that reseeded (documented non-monotonic there).
  const auto& h = r.status.log_likelihood_history;
  const auto& rs = r.status.reseed_iterations;
  for (size_t i = 1; i < h.size(); ++i)
    if (std::find(rs.begin(), rs.end(), static_cast<int>(i)) == rs.end()) {
      EXPECT_GE(h[i], h[i - 1] - 1e-10) << "iteration " << i;
    }
}

TEST(GmmReseed, WhenEveryComponentCollapsesTheyGetTheRegularisedUnitCovariance) {
  // K = 2 with collapse_min_points 1000 > N = 100: no component is healthy (wsum == 0), so the reseeded covariance
  // is the identity in working units plus reg: in original units (standardised, scale = std) diag(var_d (1 + reg)).
  std::vector<int> labels;
  const Eigen::MatrixXd x =
      sampleMixture({vec2(0, 0), vec2(30, 5)}, {cov2(1, 2, 0.3), cov2(1.5, 0.5, 0)}, {50, 50}, 8, &labels);
  const double n = static_cast<double>(x.rows());
  const Eigen::RowVectorXd mean = x.colwise().mean();
  const Eigen::RowVectorXd var = (x.rowwise() - mean).colwise().squaredNorm() / n;
  for (const bool standardise : {true, false}) {
    SCOPED_TRACE(standardise ? "standardised" : "centred only");
    GmmFitOptions o;
    o.num_components = 2;
    o.restarts = 1;
    o.collapse_min_points = 1000.0;
    o.max_iterations = 1;
    o.standardise = standardise;
    const GmmFitResult r = fitGmm(x, o);
    ASSERT_EQ(r.status.reseed_iterations, std::vector<int>{1});
    // Working units: scale_d = std_d (standardised) or 1; reg_d = reg_rel * var_d / scale_d^2.
    Eigen::Matrix2d expected = Eigen::Matrix2d::Zero();
    for (int d = 0; d < 2; ++d) {
      const double scale = standardise ? std::sqrt(var[d]) : 1.0;
      expected(d, d) = scale * scale * (1.0 + o.reg_rel * var[d] / (scale * scale));
    }
    for (int c = 0; c < 2; ++c)
      EXPECT_LT((r.model.covariances[static_cast<size_t>(c)] - expected).norm(), 1e-12 * expected.norm()) << c;
    // Priors min(1/K, 2 * 1000 / N) = 1/2 each.
    EXPECT_NEAR(r.model.priors(0), 0.5, 1e-15);
    EXPECT_NEAR(r.model.priors(1), 0.5, 1e-15);
    // Means: the two samples worst explained by the initial (true-label) model, worst first.
    const Mixture init = hardLabelMixture(x, labels, 2, o.reg_rel);
    std::vector<Eigen::Index> order(static_cast<size_t>(x.rows()));
    std::iota(order.begin(), order.end(), Eigen::Index{0});
    std::vector<double> ll(order.size());
    for (Eigen::Index i = 0; i < x.rows(); ++i) ll[static_cast<size_t>(i)] = logMix(init, x.row(i).transpose());
    std::sort(order.begin(), order.end(),
              [&](Eigen::Index a, Eigen::Index b) { return ll[static_cast<size_t>(a)] < ll[static_cast<size_t>(b)]; });
    EXPECT_EQ(rowOf(x, r.model.means[0]), order[0]);
    EXPECT_EQ(rowOf(x, r.model.means[1]), order[1]);
  }
  // Run on: two reseeds per iteration until max_reseeds (20) is used up, i.e. iterations 1..10, then plain EM.
  GmmFitOptions o;
  o.num_components = 2;
  o.restarts = 1;
  o.collapse_min_points = 1000.0;
  const GmmFitResult r = fitGmm(x, o);
  std::vector<int> expected(10);
  std::iota(expected.begin(), expected.end(), 1);
  EXPECT_EQ(r.status.reseed_iterations, expected);
  EXPECT_NO_THROW(r.model.validate());
}

}  // namespace cocarry::learning

// ---------------------------------------------------------------------------------------------------------------
// The vectorised kernels (learning/gmm_kernels.hpp).

namespace cocarry::learning {

TEST(GmmKernels, ExpNonPositiveIsWithinAFewUlpOfLibmAndCutsAtMinus40) {
  // Reduction: n ln2 with ln2's 32-bit head is exact for |n| <= 60, the tail adds ~1e-26; the degree-13 Taylor
  // polynomial truncates at < 5e-18 relative; Horner's rounding is ~2 ulp: 4 eps relative bounds the sum, with libm's
  // own < 1 ulp.
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(-40.0, 0.0);
  std::vector<double> vs{0.0, -0.0, -1e-300, -0.5 * std::log(2.0), -std::log(2.0), -1.0, -20.0, -39.999999};
  for (int i = 0; i < 100000; ++i) vs.push_back(u(rng));
  for (const double v : vs) {
    if (!(v > -40.0)) continue;
    const double ref = std::exp(v);
    EXPECT_LE(std::abs(detail::expNonPositive(v) - ref), 4 * std::numeric_limits<double>::epsilon() * ref) << v;
  }
  for (const double v : {-40.0, -40.5, -700.0, -1e300, -std::numeric_limits<double>::infinity()})
    EXPECT_EQ(detail::expNonPositive(v), 0.0) << v;
}

TEST(GmmKernels, Avx2AndPortableKernelsGiveTheSameFitToRounding) {
  // The AVX2+FMA kernels and the portable ones evaluate the same formulas; they differ by FMA contraction (one
  // rounding less per multiply-add) only. Per-sample log-densities are sums of O(10) terms of magnitude <= ~50 (D = 3
  // standardised data): ~1e-14 apart. EM is a contraction near its fixed point, so a fit run the same number of
  // iterations stays within ~1e-12 in mean log-likelihood. On a CPU without AVX2 both runs take the portable kernels.
  const Eigen::MatrixXd x =
      sampleMixture({Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(2, 1, -1), Eigen::Vector3d(-1, 2, 1)},
                    {Eigen::Matrix3d::Identity(), 0.7 * Eigen::Matrix3d::Identity(), 1.3 * Eigen::Matrix3d::Identity()},
                    {1500, 1200, 1000}, 5);
  GmmFitOptions o;
  o.num_components = 5;
  o.restarts = 2;
  o.max_iterations = 40;
  o.tol = 0;  // always 40 iterations: the same number of steps in both runs
  o.seed = 9;
  const bool had = detail::useAvx2();
  detail::setUseAvx2(true);
  const GmmFitResult fast = fitGmm(x, o);
  const Eigen::VectorXd ll_fast = logLikelihoods(fast.model, x);
  detail::setUseAvx2(false);
  EXPECT_FALSE(detail::useAvx2());
  const GmmFitResult portable = fitGmm(x, o);
  const Eigen::VectorXd ll_portable = logLikelihoods(fast.model, x);
  detail::setUseAvx2(had);
  EXPECT_EQ(fast.status.iterations, portable.status.iterations);
  EXPECT_EQ(fast.status.best_restart, portable.status.best_restart);
  EXPECT_NEAR(fast.status.mean_log_likelihood, portable.status.mean_log_likelihood, 1e-12);
  EXPECT_LT((ll_fast - ll_portable).cwiseAbs().maxCoeff(), 1e-13);
  for (size_t c = 0; c < fast.model.means.size(); ++c)
    EXPECT_LT((fast.model.means[c] - portable.model.means[c]).cwiseAbs().maxCoeff(), 1e-9) << "component " << c;
}

}  // namespace cocarry::learning

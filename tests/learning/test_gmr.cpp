#include <gtest/gtest.h>

#include <cmath>

#include "cocarry/learning/gmm.hpp"
#include "cocarry/learning/gmr.hpp"
#include "test_util.hpp"

namespace cocarry::learning {
namespace {

GmmModel makeModel(const std::vector<double>& priors, const std::vector<Eigen::VectorXd>& means,
                   const std::vector<Eigen::MatrixXd>& covs) {
  GmmModel m;
  const auto d = means[0].size();
  for (Eigen::Index j = 0; j < d; ++j) {
    m.dim_names.push_back("x" + std::to_string(j));
    m.dim_units.push_back("u");
  }
  m.priors = Eigen::Map<const Eigen::VectorXd>(priors.data(), static_cast<Eigen::Index>(priors.size()));
  m.means = means;
  m.covariances = covs;
  m.norm_offset = Eigen::VectorXd::Zero(d);
  m.norm_scale = Eigen::VectorXd::Ones(d);
  m.validate();
  return m;
}

Eigen::MatrixXd sub(const Eigen::MatrixXd& m, const std::vector<int>& r, const std::vector<int>& c) {
  Eigen::MatrixXd o(r.size(), c.size());
  for (size_t i = 0; i < r.size(); ++i)
    for (size_t j = 0; j < c.size(); ++j) o(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = m(r[i], c[j]);
  return o;
}
Eigen::VectorXd sub(const Eigen::VectorXd& v, const std::vector<int>& r) {
  Eigen::VectorXd o(r.size());
  for (size_t i = 0; i < r.size(); ++i) o(static_cast<Eigen::Index>(i)) = v(r[i]);
  return o;
}

// Analytic GMR with explicit inverses/determinants (reference only).
void analytic(const GmmModel& m, const std::vector<int>& in, const std::vector<int>& out, const Eigen::VectorXd& x,
              Eigen::VectorXd& mean, Eigen::MatrixXd& cov) {
  const int k = m.numComponents();
  std::vector<Eigen::VectorXd> mk;
  std::vector<Eigen::MatrixXd> ck;
  Eigen::VectorXd h(k);
  for (int c = 0; c < k; ++c) {
    const auto cs = static_cast<size_t>(c);
    const Eigen::MatrixXd sii = sub(m.covariances[cs], in, in);
    const Eigen::MatrixXd soi = sub(m.covariances[cs], out, in);
    const Eigen::MatrixXd soo = sub(m.covariances[cs], out, out);
    const Eigen::MatrixXd inv = sii.inverse();
    const Eigen::VectorXd dx = x - sub(m.means[cs], in);
    mk.push_back(sub(m.means[cs], out) + soi * inv * dx);
    ck.push_back(soo - soi * inv * soi.transpose());
    h(c) = m.priors(c) * std::exp(-0.5 * dx.dot(inv * dx)) /
           std::sqrt(std::pow(2 * M_PI, static_cast<double>(in.size())) * sii.determinant());
  }
  h /= h.sum();
  mean = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(out.size()));
  for (int c = 0; c < k; ++c) mean += h(c) * mk[static_cast<size_t>(c)];
  cov = -mean * mean.transpose();
  for (int c = 0; c < k; ++c)
    cov += h(c) * (ck[static_cast<size_t>(c)] + mk[static_cast<size_t>(c)] * mk[static_cast<size_t>(c)].transpose());
}

Eigen::MatrixXd spd(int d, std::uint64_t seed, double scale = 1.0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g;
  Eigen::MatrixXd a(d, d);
  for (int i = 0; i < a.size(); ++i) a(i) = g(rng);
  return scale * (a * a.transpose() + 0.5 * Eigen::MatrixXd::Identity(d, d));
}

TEST(Gmr, SingleComponentEqualsAnalyticConditional) {
  Eigen::VectorXd mu(4);
  mu << 0.3, -1.0, 2.0, 5.0;
  const GmmModel m = makeModel({1.0}, {mu}, {spd(4, 1)});
  const std::vector<int> in = {2, 0}, out = {3, 1};
  Gmr gmr(m, in, out);
  Eigen::VectorXd mean(2), ref_mean;
  Eigen::MatrixXd cov(2, 2), ref_cov;
  for (const auto& x : {Eigen::Vector2d(2.0, 0.3), Eigen::Vector2d(-1.0, 4.0), Eigen::Vector2d(3.5, -2.0)}) {
    const QueryInfo info = gmr.query(x, mean, cov);
    EXPECT_FALSE(info.fallback);
    analytic(m, in, out, x, ref_mean, ref_cov);
    EXPECT_LT((mean - ref_mean).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((cov - ref_cov).cwiseAbs().maxCoeff(), 1e-9);
  }
}

GmmModel twoComponentModel() {
  Eigen::VectorXd mu0(3), mu1(3);
  mu0 << 0.0, 0.0, 1.0;
  mu1 << 1.5, -0.5, -2.0;
  return makeModel({0.35, 0.65}, {mu0, mu1}, {spd(3, 2, 0.5), spd(3, 3, 0.8)});
}

// gmr (inputs {0, 1}, output {2}) against the analytic conditional of `reference` along a line of queries.
void expectAnalyticAlongLine(Gmr& gmr, const GmmModel& reference) {
  const std::vector<int> in = {0, 1}, out = {2};
  Eigen::VectorXd mean(1), ref_mean, mean_only(1);
  Eigen::MatrixXd cov(1, 1), ref_cov;
  for (double t = -2.0; t <= 3.0; t += 0.25) {
    const Eigen::Vector2d x(t, 0.3 - 0.4 * t);
    gmr.query(x, mean, cov);
    analytic(reference, in, out, x, ref_mean, ref_cov);
    EXPECT_NEAR(mean(0), ref_mean(0), 1e-9) << t;
    EXPECT_NEAR(cov(0, 0), ref_cov(0, 0), 1e-9) << t;
    EXPECT_NEAR(gmr.lastWeights().sum(), 1.0, 1e-12);
    gmr.queryMean(x, mean_only);
    EXPECT_EQ(mean_only(0), mean(0));
  }
}

TEST(Gmr, TwoComponentsEqualAnalyticMixtureConditional) {
  const GmmModel m = twoComponentModel();
  Gmr gmr(m, {0, 1}, {2});
  expectAnalyticAlongLine(gmr, m);
}

TEST(Gmr, InputNoiseIsTheConditionalOfTheModelWithInflatedInputCovariances) {
  const GmmModel m = twoComponentModel();
  const double sigma = 0.3;
  GmmModel inflated = m;
  for (auto& c : inflated.covariances) c.topLeftCorner(2, 2).diagonal().array() += sigma * sigma;
  WeightOptions opt;
  opt.input_noise_std = sigma;
  Gmr gmr(m, {0, 1}, {2}, opt);
  expectAnalyticAlongLine(gmr, inflated);
}

// A component of a demonstrated path: long along s (input 0), 1 mm thin across it (input 1), with a chance
// correlation of the across-path offset and the output (speed). Plain GMR turns 1 cm across into the full
// regression gain sigma_nv / sigma_nn * 0.01 = 0.1 m/s; with query noise sigma the gain is sigma_nv / (sigma_nn +
// sigma^2), here 0.02 m: 1e-5 / (1e-6 + 4e-4) = 0.0249 per m, 0.25 mm/s for 1 cm.
TEST(Gmr, InputNoiseBoundsTheGainAcrossAThinComponent) {
  Eigen::Vector3d mu(0.5, 0.0, 0.06);
  Eigen::Matrix3d c;
  c << 0.01, 0, 0,    //
      0, 1e-6, 1e-5,  //
      0, 1e-5, 1.01e-4;
  const GmmModel m = makeModel({1.0}, {mu}, {c});
  Eigen::VectorXd v(1);
  Gmr plain(m, {0, 1}, {2});
  plain.queryMean(Eigen::Vector2d(0.5, 0.01), v);
  EXPECT_NEAR(v(0), 0.06 + 10.0 * 0.01, 1e-12);
  WeightOptions opt;
  opt.input_noise_std = 0.02;
  Gmr noisy(m, {0, 1}, {2}, opt);
  noisy.queryMean(Eigen::Vector2d(0.5, 0.01), v);
  EXPECT_NEAR(v(0), 0.06 + 1e-5 / (1e-6 + 4e-4) * 0.01, 1e-12);
  opt.input_noise_std = -0.01;
  EXPECT_THROW(Gmr(m, {0, 1}, {2}, opt), ModelError);
  opt.input_noise_std = std::nan("");
  EXPECT_THROW(Gmr(m, {0, 1}, {2}, opt), ModelError);
}

TEST(Gmr, FarQueryUsesNearestComponentFallback) {
  std::vector<Eigen::VectorXd> means;
  std::vector<Eigen::MatrixXd> covs;
  std::vector<double> priors;
  for (int c = 0; c < 12; ++c) {
    Eigen::VectorXd mu(4);
    mu << 0.1 * c, 0.05 * (c % 3), 0.2 * std::sin(c), 0.1 * std::cos(c);
    means.push_back(mu);
    covs.push_back(spd(4, 100 + static_cast<std::uint64_t>(c), 1e-3));
    priors.push_back(1.0 / 12.0);
  }
  const GmmModel m = makeModel(priors, means, covs);
  Gmr gmr(m, {0, 1}, {2, 3});
  Eigen::VectorXd mean(2);
  Eigen::MatrixXd cov(2, 2);
  QueryInfo near = gmr.query(Eigen::Vector2d(0.5, 0.05), mean, cov);
  EXPECT_FALSE(near.fallback);
  for (const auto& x : {Eigen::Vector2d(1e3, -1e3), Eigen::Vector2d(1e9, 1e9), Eigen::Vector2d(-50.0, 0.0)}) {
    const QueryInfo info = gmr.query(x, mean, cov);
    EXPECT_TRUE(info.fallback);
    ASSERT_GE(info.nearest, 0);
    EXPECT_TRUE(mean.allFinite());
    EXPECT_TRUE(cov.allFinite());
    EXPECT_EQ(gmr.lastWeights()(info.nearest), 1.0);
    EXPECT_GT(info.min_mahalanobis, 20.0);
  }
  EXPECT_THROW(Gmr(m, {0, 1}, {1, 2}), ModelError);
  EXPECT_THROW(Gmr(m, {0, 7}, {2}), ModelError);
}

TEST(Gmr, FittedModelQueriesAreFiniteAndSmooth) {
  // Velocity field v = A p + noise sampled on a grid: GMR should reproduce it closely.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> g(0, 0.01);
  Eigen::MatrixXd x(2000, 4);
  for (int i = 0; i < 2000; ++i) {
    const double px = u(rng), py = u(rng);
    x.row(i) << px, py, -0.5 * px + 0.2 * py + g(rng), 0.1 * px - 0.7 * py + g(rng);
  }
  GmmFitOptions o;
  o.num_components = 4;
  const GmmFitResult r = fitGmm(x, o);
  Gmr gmr(r.model, {0, 1}, {2, 3});
  Eigen::VectorXd mean(2);
  Eigen::MatrixXd cov(2, 2);
  for (double t = -0.9; t < 0.9; t += 0.1) {
    gmr.query(Eigen::Vector2d(t, -t), mean, cov);
    EXPECT_NEAR(mean(0), -0.7 * t, 0.02);
    EXPECT_NEAR(mean(1), 0.8 * t, 0.02);
    EXPECT_GT(cov.determinant(), 0.0);
  }
}

}  // namespace
}  // namespace cocarry::learning

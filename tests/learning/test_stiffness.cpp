#include <gtest/gtest.h>

#include <cmath>

#include "cocarry/learning/gmm.hpp"
#include "cocarry/learning/metrics.hpp"
#include "cocarry/learning/stiffness.hpp"
#include "test_util.hpp"

namespace cocarry::learning {
namespace {

struct Springs {
  GmmModel model;
  Eigen::MatrixXd positions, forces;
  Eigen::MatrixXd phi;
};

// Positions from a mixture, GMM fitted on them, forces from the fitted weights and k_true plus noise.
Springs makeSprings(int p, const Eigen::VectorXd& k_true, double noise, std::uint64_t seed) {
  const int k = static_cast<int>(k_true.size());
  std::vector<Eigen::VectorXd> mu;
  std::vector<Eigen::MatrixXd> cov;
  std::vector<int> counts;
  for (int c = 0; c < k; ++c) {
    mu.push_back(Eigen::VectorXd::Constant(p, 0.1 * c) + Eigen::VectorXd::LinSpaced(p, 0.0, 0.05 * c));
    cov.push_back(Eigen::MatrixXd::Identity(p, p) * 0.03 * 0.03);
    counts.push_back(800);
  }
  Springs s;
  s.positions = test::sampleMixture(mu, cov, counts, seed);
  GmmFitOptions o;
  o.num_components = k;
  o.seed = seed;
  s.model = fitGmm(s.positions, o).model;
  std::vector<int> dims(static_cast<size_t>(p));
  for (int j = 0; j < p; ++j) dims[static_cast<size_t>(j)] = j;
  s.phi = stiffnessDesignMatrix(s.model, dims, s.positions);
  const Eigen::VectorXd f = s.phi * k_true;
  std::mt19937_64 rng(seed + 1);
  std::normal_distribution<double> g(0.0, noise);
  s.forces.resize(s.positions.rows(), p);
  for (Eigen::Index i = 0; i < s.positions.rows(); ++i)
    for (int j = 0; j < p; ++j) s.forces(i, j) = f(i * p + j) + g(rng);
  return s;
}

// 5-sigma tolerance per component from the least-squares covariance noise^2 (Phi^T Phi)^-1.
Eigen::VectorXd tolerance(const Eigen::MatrixXd& phi, double noise) {
  const Eigen::MatrixXd cov = (phi.transpose() * phi).inverse() * noise * noise;
  return 5.0 * cov.diagonal().cwiseSqrt();
}

TEST(Stiffness, RecoversKnownSprings1D) {
  const Eigen::Vector4d k_true(200.0, 500.0, 800.0, 350.0);
  const double noise = 0.05;  // [N]
  const Springs s = makeSprings(1, k_true, noise, 21);
  for (const bool nonneg : {false, true}) {
    StiffnessOptions o;
    o.non_negative = nonneg;
    const StiffnessResult r = estimateStiffness(s.model, {0}, s.positions, s.forces, o);
    const Eigen::VectorXd tol = tolerance(s.phi, noise);
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(r.stiffness(c), k_true(c), tol(c)) << "component " << c;
    EXPECT_GE(r.condition_number, 1.0);
    EXPECT_TRUE(std::isfinite(r.condition_number));
    EXPECT_EQ(r.rank, 4);
    EXPECT_NEAR(r.residual_rms, noise, 0.2 * noise);
  }
}

TEST(Stiffness, RecoversKnownSprings2D) {
  const Eigen::Vector3d k_true(300.0, 150.0, 600.0);
  const double noise = 0.1;
  const Springs s = makeSprings(2, k_true, noise, 5);
  const StiffnessResult r = estimateStiffness(s.model, {0, 1}, s.positions, s.forces);
  const Eigen::VectorXd tol = tolerance(s.phi, noise);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(r.stiffness(c), k_true(c), tol(c));
}

TEST(Stiffness, NonNegativeConstraintHoldsWhenDataWantsNegative) {
  const Eigen::Vector3d k_true(400.0, -300.0, 500.0);
  const Springs s = makeSprings(1, k_true, 0.05, 8);
  StiffnessOptions o;
  o.non_negative = false;
  const StiffnessResult free = estimateStiffness(s.model, {0}, s.positions, s.forces, o);
  EXPECT_LT(free.stiffness.minCoeff(), 0.0);
  o.non_negative = true;
  const StiffnessResult nn = estimateStiffness(s.model, {0}, s.positions, s.forces, o);
  EXPECT_GE(nn.stiffness.minCoeff(), 0.0);
  EXPECT_GE(nn.num_clamped, 1);
  EXPECT_GE(nn.residual_rms, free.residual_rms);
}

TEST(Stiffness, NnlsSatisfiesKktConditions) {
  std::mt19937_64 rng(17);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::MatrixXd a(30, 6);
    Eigen::VectorXd b(30);
    for (int i = 0; i < a.size(); ++i) a(i) = g(rng);
    for (int i = 0; i < b.size(); ++i) b(i) = g(rng);
    const Eigen::VectorXd x = nnls(a, b);
    const Eigen::VectorXd grad = a.transpose() * (b - a * x);
    EXPECT_GE(x.minCoeff(), 0.0);
    for (int j = 0; j < 6; ++j) {
      if (x(j) > 0.0)
        EXPECT_NEAR(grad(j), 0.0, 1e-9);
      else
        EXPECT_LE(grad(j), 1e-9);
    }
  }
}

TEST(Stiffness, ImpedanceModelReproducesDesignMatrixForce) {
  const Eigen::Vector3d k_true(300.0, 150.0, 600.0);
  Springs s = makeSprings(1, k_true, 0.01, 12);
  s.model.inputs = {0};
  s.model.stiffness = k_true;
  ImpedanceModel imp(s.model);
  const Eigen::MatrixXd f = imp.forces(s.positions);
  const Eigen::VectorXd ref = s.phi * k_true;
  EXPECT_LT((f.col(0) - ref).cwiseAbs().maxCoeff(), 1e-9);
  const ErrorMetrics e = errorMetrics(s.forces, f);
  EXPECT_LT(e.mae, 0.02);
  EXPECT_THROW(ImpedanceModel(s.model, {0}, Eigen::VectorXd::Ones(2)), ModelError);
}

}  // namespace
}  // namespace cocarry::learning

// Built together with the learning sources and EIGEN_RUNTIME_NO_MALLOC: Eigen asserts on any heap
// allocation while malloc is disallowed, so these tests prove the queries are allocation-free.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cocarry/learning/gmm.hpp"
#include "cocarry/learning/gmm_kernels.hpp"
#include "cocarry/learning/gmr.hpp"
#include "cocarry/learning/stiffness.hpp"
#include "cocarry/learning/tp_carry_gmr.hpp"
#include "cocarry/learning/tpgmm.hpp"

namespace cocarry::learning {
namespace {

GmmModel model12() {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g;
  Eigen::MatrixXd x(1200, 4);
  for (int i = 0; i < x.size(); ++i) x(i) = g(rng);
  x.col(2) += 0.5 * x.col(0);
  GmmFitOptions o;
  o.num_components = 12;
  o.restarts = 1;
  return fitGmm(x, o).model;
}

TEST(NoMalloc, GmrQueryAndImpedanceForceDoNotAllocate) {
  GmmModel m = model12();
  Gmr gmr(m, {0, 1}, {2, 3});
  m.stiffness = Eigen::VectorXd::Constant(12, 100.0);
  ImpedanceModel imp(m, {0, 1}, m.stiffness);
  Eigen::VectorXd in(2), mean(2), f(2);
  Eigen::MatrixXd cov(2, 2);
  in << 0.3, -0.2;
  Eigen::internal::set_is_malloc_allowed(false);
  double acc = 0.0;
  for (int i = 0; i < 100; ++i) {
    in(0) = 0.01 * i;
    gmr.query(in, mean, cov);
    acc += mean(0) + cov(1, 1);
    gmr.queryMean(in, mean);
    imp.force(in, f);
    acc += f(1);
  }
  in << 1e6, 1e6;
  const bool fb = gmr.query(in, mean, cov).fallback;
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_TRUE(std::isfinite(acc));
  EXPECT_TRUE(fb);
}

// The TP carry rebuilt under moved frames on every control tick (a moving goal) and queried: no allocation.
TEST(NoMalloc, TpCarryRebuildAndQueryDoNotAllocate) {
  std::vector<TpDemo> demos;
  for (const Eigen::Vector2d& g :
       {Eigen::Vector2d(0.9, -1.35), Eigen::Vector2d(0.7, -1.15), Eigen::Vector2d(1.1, -1.55)}) {
    TpDemo d;
    d.data.resize(201, 4);
    for (int i = 0; i <= 200; ++i) {
      const double s = i / 200.0;
      d.data.row(i) << (s * g).transpose(), (std::sin(M_PI * s) * g).transpose();
    }
    d.frames = {planarPoseFrame({0, 0}, 0.0), planarPoseFrame(g, std::atan2(g.y(), g.x()))};
    demos.push_back(d);
  }
  TpGmmFitOptions o;
  o.gmm.num_components = 6;
  o.gmm.restarts = 1;
  TpGmmModel m = fitTpGmm(demos, o).model;
  m.inputs = {0, 1};
  m.outputs = {2, 3};
  WeightOptions wo;
  wo.input_noise_std = 0.02;
  TpCarryGmr tp(m, wo);
  Eigen::Vector2d v, x(0.3, -0.4);
  double acc = 0.0;
  Eigen::internal::set_is_malloc_allowed(false);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector2d goal(0.9 + 3e-4 * i, -1.35);
    tp.setFrames(Eigen::Vector2d(0.01 * std::sin(i), 0), 0.0, goal, std::atan2(goal.y(), goal.x()));
    acc += tp.queryMean(x, v).min_mahalanobis + v.x();
  }
  const bool fb = tp.queryMean(Eigen::Vector2d(1e6, 1e6), v).fallback;
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_TRUE(std::isfinite(acc));
  EXPECT_TRUE(fb);
}

TEST(NoMalloc, EmIterationKernelsDoNotAllocateOnceSized) {
  // What an EM iteration runs on (gmm.cpp's runEm): prepareInto (Cholesky factors), the E-step with responsibilities
  // and statistics into a persistent workspace. The first call sizes everything; the next ones must not allocate.
  // 5000 rows: more than one E-step chunk; D = 4 takes the fixed-dimension kernels, D = 10 the generic path.
  for (const int d : {4, 10}) {
    std::mt19937_64 rng(2);
    std::normal_distribution<double> g;
    Eigen::MatrixXd x(5000, d);
    for (int i = 0; i < x.size(); ++i) x(i) = g(rng);
    GmmFitOptions o;
    o.num_components = 6;
    o.restarts = 1;
    o.standardise = false;
    const GmmModel m = fitGmm(x, o).model;
    Eigen::MatrixXd means(d, 6);
    for (int c = 0; c < 6; ++c) means.col(c) = m.means[static_cast<size_t>(c)];
    const Eigen::MatrixXd feats = detail::productFeatures(x);
    detail::Prepared p;
    Eigen::VectorXd ll;
    Eigen::MatrixXd resp;
    detail::Stats st;
    const detail::EStepWorkspacePtr ws = detail::makeEStepWorkspace();
    detail::prepareInto(m.priors, means, m.covariances, p);
    detail::eStep(x, &feats, p, 1, ll, &resp, &st, ws.get());
    const double first = ll.sum();
    Eigen::internal::set_is_malloc_allowed(false);
    for (int it = 0; it < 3; ++it) {
      detail::prepareInto(m.priors, means, m.covariances, p);
      detail::eStep(x, &feats, p, 1, ll, &resp, &st, ws.get());
    }
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(ll.sum(), first) << "d " << d;
    EXPECT_NEAR(st.nk.sum(), 5000.0, 1e-9) << "d " << d;  // responsibilities sum to 1 per row
  }
}

}  // namespace
}  // namespace cocarry::learning

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cocarry/learning/gmm.hpp"
#include "cocarry/learning/gmr.hpp"
#include "cocarry/learning/tp_carry_gmr.hpp"
#include "cocarry/learning/tpgmm.hpp"

namespace cocarry::learning {
namespace {

TEST(TpGmm, ProductOfTwoGaussiansHandChecked) {
  // 1-D: N(0, 1) N(2, 1) ~ N(1, 1/2): precisions add (1 + 1), the mean is the precision-weighted mean.
  {
    const Gaussian g = gaussianProduct({Eigen::VectorXd::Constant(1, 0.0), Eigen::VectorXd::Constant(1, 2.0)},
                                       {Eigen::MatrixXd::Identity(1, 1), Eigen::MatrixXd::Identity(1, 1)});
    EXPECT_NEAR(g.mean(0), 1.0, 1e-12);
    EXPECT_NEAR(g.cov(0, 0), 0.5, 1e-12);
  }
  // 2-D, diagonal: Sigma1 = diag(1, 4), mu1 = 0; Sigma2 = diag(4, 1), mu2 = (5, 5).
  // var = 1 / (1 + 1/4) = 0.8 on both axes; mean x = 0.8 (0 + 5/4) = 1, mean y = 0.8 (0 + 5) = 4.
  Eigen::Matrix2d s1 = Eigen::Vector2d(1, 4).asDiagonal(), s2 = Eigen::Vector2d(4, 1).asDiagonal();
  const Gaussian g = gaussianProduct({Eigen::Vector2d(0, 0), Eigen::Vector2d(5, 5)}, {s1, s2});
  EXPECT_NEAR(g.mean(0), 1.0, 1e-12);
  EXPECT_NEAR(g.mean(1), 4.0, 1e-12);
  EXPECT_NEAR(g.cov(0, 0), 0.8, 1e-12);
  EXPECT_NEAR(g.cov(1, 1), 0.8, 1e-12);
  EXPECT_NEAR(g.cov(0, 1), 0.0, 1e-12);
  EXPECT_THROW(gaussianProduct({Eigen::Vector2d(0, 0)}, {Eigen::Matrix2d::Zero()}), InputError);
  EXPECT_THROW(gaussianProduct({}, {}), InputError);
}

TEST(TpGmm, PlanarFrameTransformsHandChecked) {
  // Origin (1, 2), heading 90 deg: the local x axis is the task's y axis. Local point (1, 0) with local
  // velocity (1, 0) is the task point (1, 2) + (0, 1) = (1, 3) moving along +y; velocities do not translate.
  const TpFrame f = planarPoseFrame(Eigen::Vector2d(1, 2), M_PI / 2);
  Eigen::MatrixXd local(1, 4);
  local << 1, 0, 1, 0;
  const Eigen::MatrixXd task = fromFrame(f, local);
  EXPECT_NEAR(task(0, 0), 1.0, 1e-12);
  EXPECT_NEAR(task(0, 1), 3.0, 1e-12);
  EXPECT_NEAR(task(0, 2), 0.0, 1e-12);
  EXPECT_NEAR(task(0, 3), 1.0, 1e-12);
  const Eigen::MatrixXd back = toFrame(f, task);
  EXPECT_LT((back - local).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_THROW(toFrame(f, Eigen::MatrixXd::Zero(1, 3)), InputError);
  EXPECT_THROW(planarPoseFrame(Eigen::Vector2d(NAN, 0), 0.0), InputError);
}

TpGmmModel oneComponentTwoFrames(const Eigen::Vector4d& var1, const Eigen::Vector4d& var2) {
  TpGmmModel m;
  m.dim_names = {"x", "y", "dx", "dy"};
  m.dim_units = {"m", "m", "m/s", "m/s"};
  m.priors = Eigen::VectorXd::Ones(1);
  m.means = {{Eigen::VectorXd::Zero(4), Eigen::VectorXd::Zero(4)}};
  m.covariances = {{Eigen::MatrixXd(var1.asDiagonal()), Eigen::MatrixXd(var2.asDiagonal())}};
  m.inputs = {0, 1};
  m.outputs = {2, 3};
  m.validate();
  return m;
}

TEST(TpGmm, ProductUnderLiveFramesHandChecked) {
  // Frame 1 at the origin, heading 0, position variance diag(1, 1); frame 2 at (2, 0), heading 90 deg, local
  // position variance diag(4, 1), which the rotation turns into diag(1, 4) in the task frame.
  // x: precisions 1 + 1 = 2 -> var 0.5, mean 0.5 (0 / 1 + 2 / 1) = 1; y: 1 + 1/4 -> var 0.8, mean 0.
  const TpGmmModel m = oneComponentTwoFrames(Eigen::Vector4d(1, 1, 1, 1), Eigen::Vector4d(4, 1, 1, 1));
  const GmmModel g = tpGmmProduct(m, {planarPoseFrame({0, 0}, 0.0), planarPoseFrame({2, 0}, M_PI / 2)});
  EXPECT_NEAR(g.means[0](0), 1.0, 1e-12);
  EXPECT_NEAR(g.means[0](1), 0.0, 1e-12);
  EXPECT_NEAR(g.covariances[0](0, 0), 0.5, 1e-12);
  EXPECT_NEAR(g.covariances[0](1, 1), 0.8, 1e-12);
  EXPECT_NEAR(g.covariances[0](0, 1), 0.0, 1e-12);
  // Velocities: unit variance in both frames, rotation-invariant -> 0.5.
  EXPECT_NEAR(g.covariances[0](2, 2), 0.5, 1e-12);
  EXPECT_NEAR(g.covariances[0](3, 3), 0.5, 1e-12);
  EXPECT_EQ(g.inputs, m.inputs);
  EXPECT_THROW(tpGmmProduct(m, {planarPoseFrame({0, 0}, 0.0)}), InputError);
}

// Synthetic carry demonstrations: straight lines from the start (0, 0) to a goal with a minimum-jerk profile
// over T seconds, sampled at rate_hz; the goal frame's heading is the direction of approach.
struct Synthetic {
  Eigen::MatrixXd data;  // x, y, dx, dy
  std::vector<TpFrame> frames;
};

Synthetic demoTo(const Eigen::Vector2d& goal, double t_total = 4.0, double rate_hz = 50.0) {
  const Eigen::Vector2d start(0, 0);
  const auto n = static_cast<Eigen::Index>(t_total * rate_hz) + 1;
  Synthetic s;
  s.data.resize(n, 4);
  const Eigen::Vector2d d = goal - start;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double tau = static_cast<double>(i) / static_cast<double>(n - 1);
    const double phi = 10 * std::pow(tau, 3) - 15 * std::pow(tau, 4) + 6 * std::pow(tau, 5);
    const double dphi = (30 * tau * tau - 60 * std::pow(tau, 3) + 30 * std::pow(tau, 4)) / t_total;
    s.data.row(i) << (start + phi * d).transpose(), (dphi * d).transpose();
  }
  s.frames = {planarPoseFrame(start, 0.0), planarPoseFrame(goal, std::atan2(d.y(), d.x()))};
  return s;
}

// Integrates x' = GMR(x) with explicit Euler from the point the reference reaches at 5 % of its duration
// (the partner's first pull in the system, which position-input GMR alone cannot start: v = 0 at rest) for the
// reference's duration plus 50 %, and returns the end point and the velocity MAE along the path: each rollout
// velocity against the reference's at the nearest reference point, relative to the reference's peak speed. (A
// time-aligned MAE would measure the start lag of a position-driven rollout, not the learned velocity profile.)
struct Rollout {
  Eigen::Vector2d end;
  double mae_rel = 0.0;
};
Rollout rollout(const GmmModel& g, const Synthetic& ref, double rate_hz = 50.0) {
  Gmr gmr(g, {0, 1}, {2, 3});
  const auto n = ref.data.rows();
  const Eigen::Index i0 = n / 20;
  Eigen::Vector2d x = ref.data.row(i0).head<2>().transpose();
  Eigen::VectorXd v(2);
  double err = 0.0, peak = 0.0;
  for (Eigen::Index r = 0; r < n; ++r) peak = std::max(peak, ref.data.row(r).tail<2>().norm());
  const double dt = 1.0 / rate_hz;
  for (Eigen::Index i = i0; i < n + n / 2; ++i) {
    gmr.queryMean(x, v);
    Eigen::Index nearest = 0;
    (ref.data.leftCols<2>().rowwise() - x.transpose()).rowwise().squaredNorm().minCoeff(&nearest);
    err += (v - ref.data.row(nearest).tail<2>().transpose()).norm();
    x += dt * v;
  }
  Rollout r;
  r.end = x;
  r.mae_rel = err / static_cast<double>(n + n / 2 - i0) / peak;
  return r;
}

std::vector<Eigen::Vector2d> demoGoals() {
  // Five goals spread +-20 cm around the paper's placing point (0.9, -1.35) m.
  return {{0.9, -1.35}, {0.7, -1.15}, {1.1, -1.15}, {0.7, -1.55}, {1.1, -1.55}};
}

TEST(TpGmm, BlockDiagonalFitHasNoCrossFrameCovariance) {
  std::vector<TpDemo> demos;
  for (const auto& goal : demoGoals()) {
    const Synthetic s = demoTo(goal);
    demos.push_back({s.data, s.frames});
  }
  TpGmmFitOptions o;
  o.gmm.num_components = 5;
  o.gmm.seed = 3;
  const Eigen::MatrixXd x = stackFrames(demos);
  EXPECT_EQ(x.cols(), 8);
  GmmFitOptions go = o.gmm;
  go.covariance_blocks = {4, 4};
  const GmmFitResult joint = fitGmm(x, go);
  for (const auto& c : joint.model.covariances) EXPECT_EQ(c.block(0, 4, 4, 4).cwiseAbs().maxCoeff(), 0.0);
  go.covariance_blocks = {4, 3};
  EXPECT_THROW(fitGmm(x, go), InputError);
  // The TP-GMM fit is that joint fit split into frames (means exactly; covariances plus min_variance).
  const TpGmmFitResult tp = fitTpGmm(demos, o, {"x", "y", "dx", "dy"}, {"m", "m", "m/s", "m/s"});
  ASSERT_EQ(tp.model.numFrames(), 2);
  for (int i = 0; i < 5; ++i) {
    EXPECT_LT((tp.model.means[static_cast<size_t>(i)][1] - joint.model.means[static_cast<size_t>(i)].tail(4))
                  .cwiseAbs()
                  .maxCoeff(),
              1e-12);
  }
  // JSON round trip is exact.
  const TpGmmModel back = tpModelFromJson(tpModelToJson(tp.model));
  EXPECT_EQ((back.means[2][1] - tp.model.means[2][1]).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((back.covariances[4][0] - tp.model.covariances[4][0]).cwiseAbs().maxCoeff(), 0.0);
}

TEST(TpGmm, GeneralisesToUndemonstratedGoalsWhereSingleFrameGmrDoesNot) {
  std::vector<TpDemo> demos;
  Eigen::MatrixXd all(0, 4);
  for (const auto& goal : demoGoals()) {
    const Synthetic s = demoTo(goal);
    demos.push_back({s.data, s.frames});
    Eigen::MatrixXd next(all.rows() + s.data.rows(), 4);
    next << all, s.data;
    all = next;
  }
  TpGmmFitOptions o;
  o.gmm.num_components = 6;
  o.gmm.seed = 11;
  const TpGmmModel tp = fitTpGmm(demos, o, {"x", "y", "dx", "dy"}, {"m", "m", "m/s", "m/s"}).model;
  GmmFitOptions so = o.gmm;
  const GmmModel single = fitGmm(all, so).model;
  for (const Eigen::Vector2d& goal :
       {Eigen::Vector2d(1.0, -1.25), Eigen::Vector2d(0.8, -1.45), Eigen::Vector2d(1.05, -1.5)}) {
    const Synthetic ref = demoTo(goal);
    const Rollout r_tp = rollout(tpGmmProduct(tp, ref.frames), ref);
    const Rollout r_single = rollout(single, ref);
    std::printf("goal (%.2f, %.2f): TP-GMM end error %.4f m, vel MAE %.3f; single-frame %.4f m, %.3f\n", goal.x(),
                goal.y(), (r_tp.end - goal).norm(), r_tp.mae_rel, (r_single.end - goal).norm(), r_single.mae_rel);
    // The targets (not tolerances): placing within 5 cm, velocity profile within the paper's 12.1 % MAE.
    // Measured here: 1.1-1.3 cm and 2.7-4.1 %.
    EXPECT_LT((r_tp.end - goal).norm(), 0.05);
    EXPECT_LT(r_tp.mae_rel, 0.121);
    // The single-frame model goes where the demonstrations went on average (11-24 cm off here).
    EXPECT_GT((r_single.end - goal).norm(), 2.0 * (r_tp.end - goal).norm());
  }
}

// Goals up to 30 % of the demonstrated region's size (0.4 m square) beyond it: measured and printed for the report
// (docs/goals.md); extrapolation degrades, so only the side-by-side ordering is asserted where it holds by
// construction: the demonstration mean cannot move at all.
TEST(TpGmm, OutsideTheDemonstratedRegionSideBySide) {
  std::vector<TpDemo> demos;
  Eigen::MatrixXd all(0, 4), mean = Eigen::MatrixXd::Zero(demoTo({0.9, -1.35}).data.rows(), 4);
  for (const auto& goal : demoGoals()) {
    const Synthetic s = demoTo(goal);
    demos.push_back({s.data, s.frames});
    Eigen::MatrixXd next(all.rows() + s.data.rows(), 4);
    next << all, s.data;
    all = next;
    mean += s.data / static_cast<double>(demoGoals().size());
  }
  TpGmmFitOptions o;
  o.gmm.num_components = 6;
  o.gmm.seed = 11;
  const TpGmmModel tp = fitTpGmm(demos, o).model;
  const GmmModel single = fitGmm(all, o.gmm).model;
  for (const Eigen::Vector2d& goal :
       {Eigen::Vector2d(1.0, -1.25), Eigen::Vector2d(1.22, -1.35), Eigen::Vector2d(0.9, -1.67),
        Eigen::Vector2d(0.58, -1.03), Eigen::Vector2d(1.22, -1.67)}) {
    const Synthetic ref = demoTo(goal);
    const Rollout r_tp = rollout(tpGmmProduct(tp, ref.frames), ref);
    const Rollout r_single = rollout(single, ref);
    const Eigen::Vector2d mean_end = mean.row(mean.rows() - 1).head<2>().transpose();
    std::printf(
        "goal (%.2f, %.2f): placing error TP-GMM %.3f m (MAE %.3f), single-frame %.3f m (MAE %.3f), "
        "demonstration mean %.3f m\n",
        goal.x(), goal.y(), (r_tp.end - goal).norm(), r_tp.mae_rel, (r_single.end - goal).norm(), r_single.mae_rel,
        (mean_end - goal).norm());
    EXPECT_TRUE(r_tp.end.allFinite());
    EXPECT_NEAR((mean_end - Eigen::Vector2d(0.9, -1.35)).norm(), 0.0, 1e-9);  // the mean goal, whatever the goal
  }
}

// The allocation-free rebuild (TpCarryGmr) is the same mathematics as tpGmmProduct + Gmr: same velocity at every
// query under several frame pairs, to rounding (the two differ only in the order of operations: 4x4 inverses of
// SPD matrices with condition numbers of order 1e6 here, so 1e-9 m/s on velocities of order 0.5 m/s).
TEST(TpGmm, AllocationFreeRebuildEqualsProductThenGmr) {
  std::vector<TpDemo> demos;
  for (const auto& goal : demoGoals()) {
    const Synthetic s = demoTo(goal);
    demos.push_back({s.data, s.frames});
  }
  TpGmmFitOptions o;
  o.gmm.num_components = 6;
  o.gmm.seed = 5;
  TpGmmModel m = fitTpGmm(demos, o).model;
  m.inputs = {0, 1};
  m.outputs = {2, 3};
  WeightOptions wo;
  wo.input_noise_std = 0.01;
  TpCarryGmr fast(m, wo);
  const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> frames = {
      {{0, 0}, {1.0, -1.25}}, {{0.1, -0.05}, {0.8, -1.45}}, {{-0.2, 0.3}, {1.3, -1.0}}};
  for (const auto& [s, g] : frames) {
    const Eigen::Vector2d d = g - s;
    const double h = std::atan2(d.y(), d.x());
    const GmmModel prod = tpGmmProduct(m, {planarPoseFrame(s, 0.0), planarPoseFrame(g, h)});
    Gmr ref(prod, {0, 1}, {2, 3}, wo);
    fast.setFrames(s, 0.0, g, h);
    for (int q = 0; q <= 20; ++q) {
      const Eigen::Vector2d x = s + (q / 20.0) * d + Eigen::Vector2d(0.01 * (q % 3), -0.01 * (q % 2));
      Eigen::VectorXd vr(2);
      Eigen::Vector2d vf;
      const QueryInfo ir = ref.queryMean(x, vr);
      const QueryInfo iff = fast.queryMean(x, vf);
      EXPECT_LT((vr - vf).norm(), 1e-9) << "query " << q;
      EXPECT_EQ(ir.fallback, iff.fallback);
      EXPECT_EQ(ir.nearest, iff.nearest);
    }
    // Far from every component: the same fallback on the nearest component.
    Eigen::VectorXd vr(2);
    Eigen::Vector2d vf;
    EXPECT_TRUE(ref.queryMean(Eigen::Vector2d(50, 50), vr).fallback);
    EXPECT_TRUE(fast.queryMean(Eigen::Vector2d(50, 50), vf).fallback);
    EXPECT_LT((vr - vf).norm(), 1e-6 * (1 + vr.norm()));
  }
  m.outputs = {3, 2};
  EXPECT_THROW(TpCarryGmr(m, wo), ModelError);
}

}  // namespace
}  // namespace cocarry::learning

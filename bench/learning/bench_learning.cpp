// Benchmarks of the learning library: EM fit, GMR query, a training-like workload of three stages.
// The fit data can be replaced by a CSV (header row, 4 numeric columns) via COCARRY_BENCH_FIT_CSV, which
// tools/bench_vs_sklearn.py uses to time scikit-learn on the very same points.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <random>

#include "cocarry/learning/csv.hpp"
#include "cocarry/learning/gmm.hpp"
#include "cocarry/learning/gmm_kernels.hpp"
#include "cocarry/learning/gmr.hpp"
#include "cocarry/learning/stiffness.hpp"

namespace {

using namespace cocarry::learning;

// 4000 x 4 points from 12 overlapping anisotropic Gaussian blobs (like sklearn's make_blobs with
// cluster_std 2.5 in a [-10, 10]^4 box, then a random linear map), so that EM needs >10 iterations.
Eigen::MatrixXd blobs4000() {
  if (const char* path = std::getenv("COCARRY_BENCH_FIT_CSV")) return readCsv(path).data;
  std::mt19937_64 rng(2024);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  Eigen::Matrix4d map;
  for (int j = 0; j < 16; ++j) map(j) = g(rng);
  Eigen::MatrixXd x(4000, 4);
  for (int c = 0; c < 12; ++c) {
    Eigen::Vector4d mu;
    for (int j = 0; j < 4; ++j) mu(j) = u(rng);
    for (int i = c; i < 4000; i += 12) {
      Eigen::Vector4d z;
      for (int j = 0; j < 4; ++j) z(j) = 2.5 * g(rng);
      x.row(i) = (map * (mu + z)).transpose();
    }
  }
  return x;
}

void BM_FitGmm_4000x4_K12(benchmark::State& state) {
  const Eigen::MatrixXd x = blobs4000();
  GmmFitOptions o;
  o.num_components = 12;
  o.restarts = static_cast<int>(state.range(0));
  o.seed = 0;
  int iterations = 0;
  double ll = 0;
  for (auto _ : state) {
    const GmmFitResult r = fitGmm(x, o);
    iterations = r.status.iterations;
    ll = r.status.mean_log_likelihood;
    benchmark::DoNotOptimize(r.status.mean_log_likelihood);
  }
  state.counters["em_iters"] = iterations;
  state.counters["mean_ll"] = ll;                      // [nats/sample], for tools/bench_vs_sklearn.py
  state.counters["avx2"] = detail::useAvx2() ? 1 : 0;  // which E-step/k-means kernels ran
}
BENCHMARK(BM_FitGmm_4000x4_K12)->ArgName("restarts")->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same fit on the portable (SSE2) kernels, as on a CPU without AVX2.
void BM_PortableKernelsFitGmm_4000x4_K12(benchmark::State& state) {
  const bool had = detail::useAvx2();
  detail::setUseAvx2(false);
  BM_FitGmm_4000x4_K12(state);
  detail::setUseAvx2(had);
}
BENCHMARK(BM_PortableKernelsFitGmm_4000x4_K12)
    ->ArgName("restarts")
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_GmrQuery_2in2out_K12(benchmark::State& state) {
  const Eigen::MatrixXd x = blobs4000();
  GmmFitOptions o;
  o.num_components = 12;
  o.restarts = 1;
  const GmmModel m = fitGmm(x, o).model;
  Gmr gmr(m, {0, 1}, {2, 3});
  Eigen::VectorXd in(2), mean(2);
  Eigen::MatrixXd cov(2, 2);
  Eigen::Index row = 0;
  const bool with_cov = state.range(0) != 0;
  for (auto _ : state) {
    in(0) = x(row, 0);
    in(1) = x(row, 1);
    row = (row + 1) % x.rows();
    if (with_cov) {
      gmr.query(in, mean, cov);
    } else {
      gmr.queryMean(in, mean);
    }
    benchmark::DoNotOptimize(mean.data());
    benchmark::DoNotOptimize(cov.data());
  }
}
BENCHMARK(BM_GmrQuery_2in2out_K12)->ArgName("with_cov")->Arg(1)->Arg(0);

// Synthetic demonstrations. Lifting/lowering: 12 demos x 3 s at 1 kHz = 3000 samples each of (z [m],
// dz [m/s], f_z [N]), K = 10, plus the stiffness fit. Carrying: 12 demos x 20 s of (x, y [m], dx, dy [m/s]),
// K = 12, either at the 1 kHz logging rate (20000 samples/demo) or downsampled to 100 Hz (2000/demo).
struct Demos {
  Eigen::MatrixXd lift, carry, lower;
};

Demos makeDemos(int carry_samples_per_demo) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g;
  const int n_demo = 12, n_lift = 3000, n_carry = carry_samples_per_demo;
  Demos d;
  d.lift.resize(n_demo * n_lift, 3);
  d.lower.resize(n_demo * n_lift, 3);
  d.carry.resize(n_demo * n_carry, 4);
  for (int demo = 0; demo < n_demo; ++demo) {
    const double height = 0.3 + 0.02 * g(rng);
    for (int i = 0; i < n_lift; ++i) {
      const double s = static_cast<double>(i) / (n_lift - 1);
      const double mj = 10 * std::pow(s, 3) - 15 * std::pow(s, 4) + 6 * std::pow(s, 5);
      const double dmj = (30 * s * s - 60 * s * s * s + 30 * std::pow(s, 4)) / 3.0;
      const double z = height * mj + 0.002 * g(rng);
      const double f = 400.0 * (height - z) * (1.0 - s) + 2.0 * g(rng);
      d.lift.row(demo * n_lift + i) << z, height * dmj, f;
      d.lower.row(demo * n_lift + i) << height - z, -height * dmj, -f;
    }
    const double ex = 2.0 + 0.1 * g(rng), ey = 1.0 + 0.1 * g(rng);
    for (int i = 0; i < n_carry; ++i) {
      const double s = static_cast<double>(i) / (n_carry - 1);
      const double px = ex * s + 0.05 * std::sin(6.28 * s) + 0.003 * g(rng);
      const double py = ey * s * s + 0.003 * g(rng);
      d.carry.row(demo * n_carry + i) << px, py, ex / 20.0 + 0.01 * g(rng), 2 * ey * s / 20.0 + 0.01 * g(rng);
    }
  }
  return d;
}

void BM_TrainThreeStages(benchmark::State& state) {
  const Demos d = makeDemos(static_cast<int>(state.range(0)));
  const int restarts = static_cast<int>(state.range(1));
  for (auto _ : state) {
    GmmFitOptions o;
    o.restarts = restarts;
    o.num_components = 10;
    for (const Eigen::MatrixXd* stage : {&d.lift, &d.lower}) {
      GmmModel m = fitGmm(*stage, o, {"z", "dz", "f_z"}, {"m", "m/s", "N"}).model;
      const StiffnessResult k = estimateStiffness(m, {0}, stage->col(0), stage->col(2));
      m.stiffness = k.stiffness;
      benchmark::DoNotOptimize(m.stiffness.data());
    }
    o.num_components = 12;
    const GmmModel carry = fitGmm(d.carry, o).model;
    benchmark::DoNotOptimize(carry.priors.data());
  }
  state.counters["samples"] = static_cast<double>(d.lift.rows() + d.lower.rows() + d.carry.rows());
}
BENCHMARK(BM_TrainThreeStages)
    ->ArgNames({"carry_per_demo", "restarts"})
    ->Args({2000, 1})
    ->Args({2000, 3})
    ->Args({20000, 1})
    ->Args({20000, 3})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(2);

}  // namespace

BENCHMARK_MAIN();

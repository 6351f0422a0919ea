// Segmentation paths the synthetic-demonstration tests do not reach: the fallback when the minimum-jerk fit fails
// (and when the fit band holds too few samples), overlapping stages resolved to the middle, every error branch of
// segmentDemonstration and SegmentOptions::validate.
//
// The demonstrations here are built from analytic, noise-free minimum-jerk motions, so every expected boundary
// follows from the profile s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5: a progress fraction u is crossed at
// t0 + T s^-1(u). With the smoothing window below one sample (h = 0) the segmenter sees the samples themselves, and
// a crossing it reports can differ from the analytic one only by the sampling: at most one period.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "cocarry/lfd/segmentation.hpp"

using namespace cocarry;
using namespace cocarry::lfd;

namespace {

struct Move {
  Eigen::Vector3d d;  // displacement [m]
  double t0, T;       // start, duration [s]
};

// x(t) = start + sum_i d_i s((t - t0_i) / T_i), sampled at rate_hz from 0 to t_end.
Demonstration build(const std::vector<Move>& moves, double t_end, double rate_hz, const std::string& source) {
  Demonstration demo;
  demo.source = source;
  const auto n = static_cast<size_t>(std::floor(t_end * rate_hz)) + 1;
  for (size_t i = 0; i < n; ++i) {
    DemoSample s;
    s.t = static_cast<double>(i) / rate_hz;
    s.x = Eigen::Vector3d(0.64, -0.02, 0.33);
    for (const Move& m : moves) s.x += m.d * minimumJerk((s.t - m.t0) / m.T);
    demo.samples.push_back(s);
  }
  return demo;
}

// The standard task: lift 0.16 m, carry (0.9, -1.35) m, lower 0.16 m.
std::vector<Move> task(double lift0, double lift_T, double carry0, double carry_T, double lower0, double lower_T) {
  return {{Eigen::Vector3d(0, 0, 0.16), lift0, lift_T},
          {Eigen::Vector3d(0.9, -1.35, 0), carry0, carry_T},
          {Eigen::Vector3d(0, 0, -0.16), lower0, lower_T}};
}

SegmentOptions unsmoothed() {
  SegmentOptions o;
  o.smooth_window_s = 1e-4;  // h = round(0.5 * 1e-4 / 1e-3) = 0: no smoothing
  return o;
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

constexpr double kRate = 1000.0, kDt = 1.0 / kRate;

}  // namespace

TEST(SegmentationPaths, NoiseFreeMinimumJerkStagesAreFoundExactly) {
  const Demonstration d = build(task(1.0, 4.0, 6.5, 20.0, 28.0, 4.0), 33.0, kRate, "exact");
  const Segments s = segmentDemonstration(d, unsmoothed());
  EXPECT_EQ(s.method, "crossing+minjerk");
  const double got[6] = {s.lift[0], s.lift[1], s.carry[0], s.carry[1], s.lower[0], s.lower[1]};
  const double want[6] = {1.0, 5.0, 6.5, 26.5, 28.0, 32.0};
  // The fit regresses t on s^-1(u) over the 10-90 % band: on exact samples of an exact profile the line is exact
  // but for the time quantisation of the samples (each sample is exact at its own time: no error at all) and the
  // bisection of s^-1 (2^-60). So the boundaries are exact to rounding: 1e-6 s.
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(got[i], want[i], 1e-6) << "boundary " << i;
}

TEST(SegmentationPaths, OverlappingStagesMeetInTheMiddleOfTheOverlap) {
  // The carry starts 1 s before the lift ends (5.0 vs 4.0), the lower 1.5 s before the carry ends (25.5 vs 24.0).
  const Demonstration d = build(task(1.0, 4.0, 4.0, 21.5, 24.0, 4.0), 29.0, kRate, "overlap");
  const Segments s = segmentDemonstration(d, unsmoothed());
  EXPECT_EQ(s.method, "crossing+minjerk");
  EXPECT_EQ(s.lift[1], s.carry[0]);  // resolveOverlap sets both to the same value
  EXPECT_EQ(s.carry[1], s.lower[0]);
  EXPECT_NEAR(s.lift[1], 0.5 * (5.0 + 4.0), 1e-6);
  EXPECT_NEAR(s.carry[1], 0.5 * (25.5 + 24.0), 1e-6);
  // The other boundaries are not moved.
  EXPECT_NEAR(s.lift[0], 1.0, 1e-6);
  EXPECT_NEAR(s.lower[1], 28.0, 1e-6);
  // Without overlap (a 0.5 s pause) the boundaries stay apart.
  const Segments p =
      segmentDemonstration(build(task(1.0, 4.0, 5.5, 20.0, 26.0, 4.0), 31.0, kRate, "pause"), unsmoothed());
  EXPECT_NEAR(p.lift[1], 5.0, 1e-6);
  EXPECT_NEAR(p.carry[0], 5.5, 1e-6);
}

TEST(SegmentationPaths, LiftWithAStopInTheMiddleFallsBackToTheProgressCrossings) {
  // Lift: 30 % of the height in 1.5 s, a 3 s stop, the remaining 70 % in 2 s. The 10-90 % band holds 3 s of samples
  // at u = 0.3, which no single minimum-jerk profile fits: the fallback takes the last sample below
  // fallback_low = 2 % before the motion and the first sample above fallback_high = 98 % after it.
  const double h = 0.16, a = 0.3;
  std::vector<Move> m = {{Eigen::Vector3d(0, 0, a * h), 1.0, 1.5},
                         {Eigen::Vector3d(0, 0, (1 - a) * h), 5.5, 2.0},
                         {Eigen::Vector3d(0.9, -1.35, 0), 8.5, 20.0},
                         {Eigen::Vector3d(0, 0, -h), 30.0, 4.0}};
  const Demonstration d = build(m, 35.0, kRate, "stop");
  const SegmentOptions o = unsmoothed();
  const Segments s = segmentDemonstration(d, o);
  EXPECT_EQ(s.method, "crossing+minjerk fallback(lift)");
  // u = 0.02 is crossed in the first part where a s(tau) = 0.02; u = 0.98 in the second where a + (1-a) s = 0.98.
  const double t_low = 1.0 + 1.5 * inverseMinimumJerk(o.fallback_low / a);
  const double t_high = 5.5 + 2.0 * inverseMinimumJerk((o.fallback_high - a) / (1 - a));
  EXPECT_LE(s.lift[0], t_low);
  EXPECT_GT(s.lift[0], t_low - kDt - 1e-9);
  EXPECT_GT(s.lift[1], t_high);
  EXPECT_LE(s.lift[1], t_high + kDt + 1e-9);
  // The other stages are fitted exactly.
  EXPECT_NEAR(s.carry[0], 8.5, 1e-6);
  EXPECT_NEAR(s.lower[1], 34.0, 1e-6);
}

TEST(SegmentationPaths, TooFewSamplesInTheFitBandFallBackForEveryStage) {
  const Demonstration d = build(task(1.0, 4.0, 6.5, 20.0, 28.0, 4.0), 33.0, kRate, "few");
  SegmentOptions o = unsmoothed();
  o.min_fit_samples = 1000000;
  const Segments s = segmentDemonstration(d, o);
  EXPECT_EQ(s.method, "crossing+minjerk fallback(lift,carry,lower)");
  // Each stage [t0, t0 + T]: the 2 % crossing at t0 + T s^-1(0.02), the 98 % one at t0 + T s^-1(0.98).
  const double lo = inverseMinimumJerk(o.fallback_low), hi = inverseMinimumJerk(o.fallback_high);
  EXPECT_NEAR(hi, 1 - lo, 1e-12);  // s is point-symmetric about (1/2, 1/2)
  const double starts[3] = {1.0, 6.5, 28.0}, durs[3] = {4.0, 20.0, 4.0};
  const double* got[3] = {s.lift, s.carry, s.lower};
  for (int i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    const double t_low = starts[i] + durs[i] * lo, t_high = starts[i] + durs[i] * hi;
    EXPECT_LE(got[i][0], t_low);
    EXPECT_GT(got[i][0], t_low - kDt - 1e-9);
    EXPECT_GT(got[i][1], t_high);
    EXPECT_LE(got[i][1], t_high + kDt + 1e-9);
  }
}

TEST(SegmentationPaths, EveryErrorBranchNamesTheSourceAndTheReason) {
  // Too short.
  Demonstration tiny = build(task(1.0, 4.0, 6.5, 20.0, 28.0, 4.0), 0.0085, kRate, "tiny");
  ASSERT_EQ(tiny.samples.size(), 9u);
  EXPECT_EQ(errorOf([&] { segmentDemonstration(tiny); }), "tiny: too short to segment (9 samples)");

  // A single-sample spike in z: the half-way crossings up and down are the same sample.
  Demonstration spike = build({}, 3.0, 100.0, "spike");
  spike.samples[150].x.z() += 0.1;
  SegmentOptions o = unsmoothed();
  EXPECT_EQ(errorOf([&] { segmentDemonstration(spike, o); }),
            "spike: the flange goes down before it goes up: no lift then lower found");

  // A glitching z signal: in the middle every third sample reads 2.7 m low. The 3-sample moving average is 0.1 m
  // there, but the median (the carry height) is 1 m, whose half-way level the smoothed signal never reaches.
  Demonstration glitch = build({}, 3.0, 100.0, "glitch");
  for (size_t i = 100; i < 200; ++i) glitch.samples[i].x.z() += (i - 100) % 3 == 0 ? -1.7 : 1.0;
  SegmentOptions o3;
  o3.smooth_window_s = 0.02;  // h = 1 at 100 Hz: a 3-sample window
  const std::string g = errorOf([&] { segmentDemonstration(glitch, o3); });
  EXPECT_NE(g.find("glitch: could not locate the lift and the lower (carry height"), std::string::npos) << g;

  // The same glitch on x in the final rest window: the end point (median) is 1 m away, the smoothed progress
  // never reaches half of it.
  Demonstration far =
      build({{Eigen::Vector3d(0, 0, 0.16), 1.0, 2.0}, {Eigen::Vector3d(0, 0, -0.16), 5.0, 2.0}}, 9.0, 100.0, "farend");
  const size_t n = far.samples.size();
  for (size_t i = n - 61; i < n; ++i) far.samples[i].x.x() += (n - 1 - i) % 3 == 0 ? -1.7 : 1.0;
  EXPECT_EQ(errorOf([&] { segmentDemonstration(far, o3); }), "farend: no carry found");

  // Carry before the lift.
  const Demonstration order = build({{Eigen::Vector3d(0.5, 0, 0), 1.0, 2.0},
                                     {Eigen::Vector3d(0, 0, 0.16), 4.0, 2.0},
                                     {Eigen::Vector3d(0, 0, -0.16), 7.0, 2.0}},
                                    10.0, kRate, "order");
  const std::string e = errorOf([&] { segmentDemonstration(order, o); });
  EXPECT_NE(e.find("order: the stages are not in the order lift, carry, lower (half-way points at t = "),
            std::string::npos)
      << e;

  // Bad options are refused before anything is computed.
  SegmentOptions bad;
  bad.fit_low = 0.6;
  EXPECT_NE(errorOf([&] { segmentDemonstration(tiny, bad); }).find("fit_low"), std::string::npos);
}

TEST(SegmentationPaths, OptionsValidateNamesTheField) {
  EXPECT_NO_THROW(SegmentOptions{}.validate());
  const double nan = std::nan(""), inf = INFINITY;
  struct Case {
    const char* name;
    void (*set)(SegmentOptions&, double);
    std::vector<double> bad;
  };
  const std::vector<Case> cases = {
      {"smooth_window_s", [](SegmentOptions& o, double v) { o.smooth_window_s = v; }, {0.0, -1.0, nan, inf}},
      {"rest_window_s", [](SegmentOptions& o, double v) { o.rest_window_s = v; }, {0.0, nan}},
      {"min_lift_height", [](SegmentOptions& o, double v) { o.min_lift_height = v; }, {0.0, inf}},
      {"min_carry_distance", [](SegmentOptions& o, double v) { o.min_carry_distance = v; }, {-0.1, nan}},
      {"max_fit_residual", [](SegmentOptions& o, double v) { o.max_fit_residual = v; }, {0.0, nan}},
      {"fit_low", [](SegmentOptions& o, double v) { o.fit_low = v; }, {0.0, 0.5, 0.7, nan}},
      {"fit_high", [](SegmentOptions& o, double v) { o.fit_high = v; }, {0.5, 1.0, 0.3, nan}},
      {"fallback_low", [](SegmentOptions& o, double v) { o.fallback_low = v; }, {0.0, 0.5, nan}},
      {"fallback_high", [](SegmentOptions& o, double v) { o.fallback_high = v; }, {1.0, 0.4, nan}},
      {"min_fit_samples", [](SegmentOptions& o, double v) { o.min_fit_samples = static_cast<int>(v); }, {1.0, 0.0}},
  };
  for (const Case& c : cases)
    for (const double v : c.bad) {
      SegmentOptions o;
      c.set(o, v);
      const std::string e = errorOf([&] { o.validate(); });
      EXPECT_NE(e.find(c.name), std::string::npos) << c.name << " = " << v << ": '" << e << "'";
    }
  // Limits of the accepted ranges.
  SegmentOptions edge;
  edge.fit_low = 0.499;
  edge.fit_high = 0.501;
  edge.fallback_low = 1e-9;
  edge.fallback_high = 1 - 1e-9;
  edge.min_fit_samples = 2;
  EXPECT_NO_THROW(edge.validate());
}

// Automatic segmentation against the true stage motions of synthetic demonstrations, manual segment files.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>

#include "cocarry/lfd/segmentation.hpp"
#include "synthetic.hpp"

using namespace cocarry;
using namespace cocarry::lfd;

namespace {
std::string tmpPath(const std::string& name) {
  return std::string(COCARRY_TEST_TMPDIR) + "/" + name;
}
void writeFile(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}
std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Segmentation, FindsEveryBoundaryWithin0p3sOverSeedsAndTiming) {
  double worst = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    test::SynthOptions o;
    o.seed = seed;
    const test::SynthDemo d = test::makeDemo(o);
    const Segments s = segmentDemonstration(d.demo);
    EXPECT_EQ(s.method, "crossing+minjerk") << d.demo.source;
    const double got[6] = {s.lift[0], s.lift[1], s.carry[0], s.carry[1], s.lower[0], s.lower[1]};
    const double want[6] = {d.lift[0], d.lift[1], d.carry[0], d.carry[1], d.lower[0], d.lower[1]};
    for (int i = 0; i < 6; ++i) {
      EXPECT_NEAR(got[i], want[i], 0.3) << d.demo.source << " boundary " << i << " (time scale " << d.time_scale << ")";
      worst = std::max(worst, std::abs(got[i] - want[i]));
    }
  }
  std::printf("[ segmentation ] worst boundary error over 8 demonstrations: %.3f s\n", worst);
}

TEST(Segmentation, ExtremeTimingAndNoisierSignals) {
  for (double k : {0.9, 1.1}) {
    test::SynthOptions o;
    o.seed = 42;
    o.time_scale = k;
    o.pos_noise = 5e-4;
    o.force_noise = 0.5;
    const test::SynthDemo d = test::makeDemo(o);
    const Segments s = segmentDemonstration(d.demo);
    EXPECT_NEAR(s.lift[0], d.lift[0], 0.3);
    EXPECT_NEAR(s.lift[1], d.lift[1], 0.3);
    EXPECT_NEAR(s.carry[0], d.carry[0], 0.3);
    EXPECT_NEAR(s.carry[1], d.carry[1], 0.3);
    EXPECT_NEAR(s.lower[0], d.lower[0], 0.3);
    EXPECT_NEAR(s.lower[1], d.lower[1], 0.3);
  }
}

TEST(Segmentation, NonMinimumJerkCarryStillSegmented) {
  // The carry replaced by a cosine (not minimum-jerk) profile. The minimum-jerk fit matches a cosine closely in the
  // 10-90 % band (phase residual ~1e-3, so no fallback) but extrapolates a slower tail: the boundaries come out
  // about 2 s outside the true ones on this 26 s carry. This documents the method's shape assumption; the
  // segment still contains the whole motion (the safe direction for training: some rest samples are included).
  test::SynthOptions o;
  o.seed = 5;
  o.path_bump = 0;
  test::SynthDemo d = test::makeDemo(o);
  const Eigen::Vector3d a = d.end_lift, b = d.end_carry;
  for (auto& s : d.demo.samples) {
    if (s.t < d.carry[0] || s.t > d.carry[1]) continue;
    const double tau = (s.t - d.carry[0]) / (d.carry[1] - d.carry[0]);
    const Eigen::Vector3d p = a + (b - a) * 0.5 * (1 - std::cos(M_PI * tau));
    s.x.x() = p.x();
    s.x.y() = p.y();
  }
  const Segments s = segmentDemonstration(d.demo);
  std::printf("[ segmentation ] cosine carry: method %s, carry %.2f-%.2f s (true %.2f-%.2f s)\n", s.method.c_str(),
              s.carry[0], s.carry[1], d.carry[0], d.carry[1]);
  EXPECT_LE(s.carry[0], d.carry[0] + 0.3);
  EXPECT_GE(s.carry[1], d.carry[1] - 0.3);
  EXPECT_NEAR(s.carry[0], d.carry[0], 3.0);
  EXPECT_NEAR(s.carry[1], d.carry[1], 3.0);
  EXPECT_NEAR(s.lift[0], d.lift[0], 0.3);
  EXPECT_NEAR(s.lower[1], d.lower[1], 0.3);
}

TEST(Segmentation, RobotThatNeverMovesIsAClearError) {
  test::SynthOptions o;
  o.height = 0.0;
  o.carry_dx = 0.0;
  o.carry_dy = 0.0;
  o.path_bump = 0.0;
  const test::SynthDemo d = test::makeDemo(o);
  const std::string e = errorOf([&] { segmentDemonstration(d.demo); });
  EXPECT_NE(e.find("synthetic-1"), std::string::npos) << e;
  EXPECT_NE(e.find("no lift"), std::string::npos) << e;
}

TEST(Segmentation, NoCarryIsAClearError) {
  test::SynthOptions o;
  o.carry_dx = 0.0;
  o.carry_dy = 0.0;
  o.path_bump = 0.0;
  const test::SynthDemo d = test::makeDemo(o);
  const std::string e = errorOf([&] { segmentDemonstration(d.demo); });
  EXPECT_NE(e.find("no carry"), std::string::npos) << e;
}

TEST(Segmentation, LiftWithoutLowerIsAClearError) {
  test::SynthOptions o;
  test::SynthDemo d = test::makeDemo(o);
  // Cut the demonstration before the lower.
  while (d.demo.samples.back().t > d.lower[0]) d.demo.samples.pop_back();
  const std::string e = errorOf([&] { segmentDemonstration(d.demo); });
  EXPECT_NE(e.find("no lower"), std::string::npos) << e;
}

TEST(ManualSegments, RoundTripAndOverride) {
  Segments s;
  s.lift[0] = 1.0;
  s.lift[1] = 5.0;
  s.carry[0] = 6.5;
  s.carry[1] = 31.5;
  s.lower[0] = 33.0;
  s.lower[1] = 37.0;
  const std::string path = tmpPath("segments_roundtrip.csv");
  writeSegmentsCsv(path, {{"demo_01.lcmlog", s}, {"demo_02.lcmlog", s}});
  const auto m = loadManualSegments(path);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_DOUBLE_EQ(m.at("demo_02.lcmlog").carry[1], 31.5);
  EXPECT_NE(m.at("demo_01.lcmlog").method.find("manual"), std::string::npos);
}

TEST(ManualSegments, ValidationErrorsNameFileAndLine) {
  const std::string h = std::string(kSegmentsHeader) + "\n";
  struct Case {
    std::string text, expect;
  } cases[] = {
      {"source,a,b\n", "expected the header"},
      {h + "d.lcmlog,1,5,6,30,31\n", ":2: expected 7 fields"},
      {h + "# comment\n\nd.lcmlog,1,5,6,30,31,x\n", ":4: lower_end"},
      {h + "d.lcmlog,1,5,4,30,31,35\n", ":2 (d.lcmlog): lift_end (5) must be <= carry_start (4)"},
      {h + "d.lcmlog,5,5,6,30,31,35\n", "lift_start (5) must be < lift_end (5)"},
      {h + "d.lcmlog,1,5,6,30,31,35\nd.lcmlog,1,5,6,30,31,35\n", ":3: source 'd.lcmlog' appears twice"},
      {h + "d.lcmlog,1,5,6,nan,31,35\n", ":2: carry_end"},
      {"", "empty segments file"},
  };
  int i = 0;
  for (const auto& c : cases) {
    const std::string path = tmpPath("segments_bad_" + std::to_string(i++) + ".csv");
    writeFile(path, c.text);
    const std::string e = errorOf([&] { loadManualSegments(path); });
    EXPECT_NE(e.find(path), std::string::npos) << e;
    EXPECT_NE(e.find(c.expect), std::string::npos) << "got: " << e << "\nwanted: " << c.expect;
  }
  EXPECT_NE(errorOf([&] { loadManualSegments(tmpPath("does_not_exist.csv")); }).find("cannot open"), std::string::npos);
}

TEST(MinimumJerk, InverseIsExact) {
  for (double tau = 0.01; tau < 1.0; tau += 0.01) EXPECT_NEAR(inverseMinimumJerk(minimumJerk(tau)), tau, 1e-12);
}

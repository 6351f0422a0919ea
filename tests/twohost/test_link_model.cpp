// cocarry-linkem's link model: the loss it was asked for, the bursts it was asked for, delays within bounds and in
// order, bad parameters refused. Pure arithmetic on a seeded generator (no sockets, no clock).
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "cocarry/tools/netns/link_model.hpp"

using cocarry::netns::LinkModel;
using cocarry::netns::LinkParams;

namespace {

struct Runs {
  double loss = 0;      // fraction of frames lost
  double mean_run = 0;  // mean length of a run of consecutive losses [frames]
};

Runs measure(LinkModel& m, int n) {
  int lost = 0, runs = 0;
  bool prev = false;
  for (int i = 0; i < n; ++i) {
    const bool l = m.lose();
    lost += l;
    runs += l && !prev;
    prev = l;
  }
  return {static_cast<double>(lost) / n, runs ? static_cast<double>(lost) / runs : 0.0};
}

}  // namespace

TEST(LinkModel, IndependentLossIsTheRequestedFraction) {
  for (double p : {0.01, 0.10}) {
    LinkParams lp;
    lp.loss = p;
    LinkModel m(lp);
    const int n = 1000000;
    const Runs r = measure(m, n);
    // Binomial: sd of the fraction sqrt(p (1 - p) / n) (1e-4 at 1 %, 3e-4 at 10 %); 5 sd.
    EXPECT_NEAR(r.loss, p, 5 * std::sqrt(p * (1 - p) / n)) << "p = " << p;
    // Independent losses: runs are geometric with mean 1 / (1 - p) (1.0101 at 1 %, 1.111 at 10 %).
    EXPECT_NEAR(r.mean_run, 1 / (1 - p), 0.01) << "p = " << p;
  }
}

TEST(LinkModel, GilbertBurstsHaveTheRequestedLossAndRunLength) {
  LinkParams lp;
  lp.loss = 0.01;
  lp.burst = 5;  // Wi-Fi-like: losses come in runs of 5 frames on average
  LinkModel m(lp);
  const int n = 2000000;
  const Runs r = measure(m, n);
  // About n p / burst = 4000 runs of geometric length (mean 5, sd sqrt(1 - r) / r = 4.5): the mean run's sd is
  // 4.5 / sqrt(4000) = 0.07, the loss fraction's about sqrt(runs) * 5 / n ~ 2e-4 (counting whole runs); 5 sd each.
  EXPECT_NEAR(r.mean_run, 5.0, 0.36);
  EXPECT_NEAR(r.loss, 0.01, 0.001);
}

TEST(LinkModel, NoLossLosesNothing) {
  LinkModel m(LinkParams{});
  for (int i = 0; i < 10000; ++i) ASSERT_FALSE(m.lose());
}

TEST(LinkModel, DelayWithinJitterAndInOrder) {
  LinkParams lp;
  lp.delay_us = 2000;
  lp.jitter_us = 1000;
  LinkModel m(lp);
  int64_t prev = 0;
  double sum = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const int64_t now = 10 * static_cast<int64_t>(i);  // a frame every 10 us: closer than the jitter
    const int64_t t = m.releaseUs(now);
    ASSERT_GE(t, prev) << "reordered at frame " << i;
    ASSERT_GE(t - now, 1000);
    ASSERT_LE(t - now, 3000);
    sum += static_cast<double>(t - now);
    prev = t;
  }
  // In order means a frame waits for the one ahead: the mean delay is above 2 ms, never above 3 ms.
  EXPECT_GT(sum / n, 2000);
}

TEST(LinkModel, BadParametersAreRefused) {
  auto refused = [](LinkParams p) { EXPECT_THROW(LinkModel{p}, std::invalid_argument); };
  LinkParams p;
  p.loss = 1.0;
  refused(p);
  p.loss = -0.1;
  refused(p);
  p.loss = NAN;
  refused(p);
  p = LinkParams{};
  p.delay_us = 1000;
  p.jitter_us = 2000;  // would make negative delays
  refused(p);
  p = LinkParams{};
  p.loss = 0.5;
  p.burst = 1.5;  // shorter than independent losses' 2
  refused(p);
  p.burst = NAN;
  refused(p);
}

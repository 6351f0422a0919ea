// PerceptionNode: GOAL at the camera rate, delayed by the latency, noisy, with dropouts and a field of view, timed by
// the plant clock (STATE utime); the marker moved by SIM_CONTROL.
#include <gtest/gtest.h>
#include <cocarry/goal_t.hpp>
#include <cocarry/robot_state_t.hpp>
#include <cocarry/sim_control_t.hpp>

#include <cmath>

#include "cocarry/processes/perception/perception_node.hpp"
#include "node_harness.hpp"

using namespace cocarry;

namespace {

struct PerceptionFixture : ::testing::Test {
  test::InProcessBus io{"cocarry-perception"};
  PerceptionOptions opt;
  test::Capture<goal_t> goals{io.bus, io.bus.channels().goal};
  std::unique_ptr<PerceptionNode> node;
  int64_t seq = 0;
  std::vector<int64_t> published_at;  // plant time of the state whose receipt published each goal [us]

  void make() { node = std::make_unique<PerceptionNode>(io.bus, io.monitor, opt); }
  // One STATE at plant time t_us with the platform at (x, y, yaw).
  void sendState(int64_t t_us, double x = 0, double y = 0, double yaw = 0) {
    robot_state_t s{};
    s.utime = t_us;
    s.seq = ++seq;
    s.last_command_seq = -1;
    s.platform_pose[0] = x;
    s.platform_pose[1] = y;
    s.platform_pose[2] = yaw;
    for (double& l : s.tau_limit) l = 100;
    s.ee_pose_task[3] = 1;
    s.plant_mode = robot_state_t::PLANT_LOCKSTEP;
    const size_t before = goals.size();
    io.publish(io.bus.channels().state, s);
    io.advance(*node, 1000);
    for (size_t k = before; k < goals.size(); ++k) published_at.push_back(t_us);
  }
  // States at 1 kHz over [t0, t1) [us].
  void run(int64_t t0_us, int64_t t1_us, double x = 0, double y = 0, double yaw = 0) {
    for (int64_t t = t0_us; t < t1_us; t += 1000) sendState(t, x, y, yaw);
  }
};

TEST(Perception, FieldOfViewHandChecked) {
  PerceptionOptions o;
  o.range_m = 2.0;
  o.fov_half_angle_rad = M_PI / 4;
  // Platform at the origin facing +x: (1, 0.9) is at bearing 42 deg < 45 deg, 1.35 m away: seen.
  EXPECT_TRUE(inFieldOfView({0, 0, 0}, {1, 0.9, 0}, o));
  EXPECT_FALSE(inFieldOfView({0, 0, 0}, {1, 1.1, 0}, o));     // bearing 47.7 deg
  EXPECT_FALSE(inFieldOfView({0, 0, 0}, {-1, 0, 0}, o));      // behind
  EXPECT_FALSE(inFieldOfView({0, 0, 0}, {2.1, 0, 0}, o));     // beyond range
  EXPECT_TRUE(inFieldOfView({0, 0, M_PI}, {-1, 0.1, 0}, o));  // facing -x; bearing wraps across +-pi
  EXPECT_TRUE(inFieldOfView({0, 0, 0}, {-0.3, 0.2, 0}, o));   // behind but 0.36 m < near_range_m 0.5: below the mast
  o.near_range_m = 0;
  EXPECT_FALSE(inFieldOfView({0, 0, 0}, {-0.3, 0.2, 0}, o));
  o.dropout_prob = 1.0;
  EXPECT_THROW(o.validate(), InputError);
  o.dropout_prob = 0.05;
  o.latency_max_s = 0.01;
  EXPECT_THROW(o.validate(), InputError);
}

TEST_F(PerceptionFixture, RateLatencyNoiseAndDropoutsAsConfigured) {
  make();
  run(0, 100'000'000);  // 100 s of plant time, the marker at (0.9, -1.35), bearing -56 deg, 1.6 m: in view
  // Frames at 15 Hz: 1500 in 100 s (the first at t = 0). Dropouts are Bernoulli(0.05): mean 75, standard deviation
  // sqrt(1500 * 0.05 * 0.95) = 8.4; 4 standard deviations of margin. Published = frames - dropouts, less those
  // whose latency runs past the end (at most 2 frames in 100 ms).
  EXPECT_EQ(node->framesTaken(), 1500);
  EXPECT_NEAR(static_cast<double>(node->framesDropped()), 75.0, 4 * 8.4);
  EXPECT_EQ(node->framesOutOfView(), 0);
  EXPECT_GE(static_cast<int64_t>(goals.size()), node->framesTaken() - node->framesDropped() - 2);
  double sum2 = 0;
  for (size_t k = 0; k < goals.size(); ++k) {
    const goal_t& g = goals.all[k];
    EXPECT_EQ(g.seq, static_cast<int64_t>(k) + 1);
    EXPECT_TRUE(g.valid);
    // Latency uniform in [50, 100] ms, quantised up to the next 1 ms state.
    const int64_t lat = published_at[k] - g.utime;
    EXPECT_GE(lat, 50'000);
    EXPECT_LE(lat, 101'000);
    EXPECT_NEAR(g.covariance[0], 1e-4, 1e-12);
    sum2 += std::pow(g.position[0] - 0.9, 2) + std::pow(g.position[1] + 1.35, 2);
  }
  // Sample standard deviation of 2 x ~1425 unit Gaussians scaled by 1 cm: relative standard error
  // 1 / sqrt(2 * 2850) = 1.3 %; 4 standard errors of margin (5.3 %).
  const double sd = std::sqrt(sum2 / (2.0 * static_cast<double>(goals.size())));
  EXPECT_NEAR(sd, 0.01, 0.01 * 0.053);
}

TEST_F(PerceptionFixture, OutOfViewPublishesInvalidGoals) {
  make();
  run(0, 2'000'000, 0, 0, M_PI);  // facing away from the marker: it is behind the robot
  ASSERT_GT(goals.size(), 20u);
  for (const auto& g : goals.all) EXPECT_FALSE(g.valid);
  goals.all.clear();
  run(2'000'000, 4'000'000, 5, 0, M_PI);  // facing it, 6.4 m away: beyond the 4 m range
  ASSERT_GT(goals.size(), 20u);
  for (const auto& g : goals.all) EXPECT_FALSE(g.valid);
}

TEST_F(PerceptionFixture, SimControlMovesTheMarker) {
  opt.noise_std_m = 0;
  opt.dropout_prob = 0;
  make();
  run(0, 1'000'000);
  ASSERT_FALSE(goals.all.empty());
  EXPECT_DOUBLE_EQ(goals.last().position[0], 0.9);
  sim_control_t c{};
  c.utime = 1;
  c.seq = 1;
  c.action = sim_control_t::ACTION_MOVE_GOAL;
  c.goal_position[0] = 1.2;
  c.goal_position[1] = -1.35;
  c.goal_position[2] = 0.05;
  io.publish(io.bus.channels().sim_control, c);
  io.pump(*node);
  // The frames taken before the move (at most 100 ms of latency: 2 frames) still report the old position.
  run(1'000'000, 1'200'000);
  EXPECT_DOUBLE_EQ(goals.last().position[0], 1.2);
  EXPECT_DOUBLE_EQ(goals.last().position[2], 0.05);
  EXPECT_DOUBLE_EQ(node->marker().x(), 1.2);
}

TEST_F(PerceptionFixture, SameSeedSameGoals) {
  make();
  run(0, 3'000'000);
  const std::vector<goal_t> first = goals.all;
  goals.all.clear();
  published_at.clear();
  seq = 0;
  make();
  run(0, 3'000'000);
  ASSERT_EQ(goals.size(), first.size());
  for (size_t k = 0; k < first.size(); ++k) EXPECT_EQ(goals.all[k].position[1], first[k].position[1]);
}

// The mast camera's pan unit keeps the goal in view while the base turns under it by 4 rad (as in a carry, measured
// ~4.15 rad), across the bearing's +-pi wrap behind the base; fixed to the platform (pan rate 0) the same camera
// loses it. The base turns at 0.5 rad/s, below the pan unit's 1 rad/s, so the pan error stays at most the first
// detection's; a 0.6 rad half field of view leaves the margin.
TEST_F(PerceptionFixture, PanUnitKeepsTheGoalInViewWhileTheBaseTurns) {
  opt.dropout_prob = 0;
  opt.fov_half_angle_rad = 0.6;
  opt.pan_rate_rad_s = 1.0;
  opt.near_range_m = 0;
  const double yaw0 = std::atan2(-1.35, 0.9);  // facing the marker at the start
  const auto turn = [&] {
    for (int64_t t = 0; t < 8'000'000; t += 1000) sendState(t, 0, 0, yaw0 + 0.5 * t * 1e-6);  // turns by 4 rad
  };
  make();
  turn();
  ASSERT_GT(goals.size(), 100u);
  size_t invalid = 0;
  for (const auto& g : goals.all) invalid += !g.valid;
  EXPECT_EQ(invalid, 0u);
  // The marker's bearing from the base ends at -4 = 2.28 rad (mod 2 pi): the pan went the short way, across +-pi.
  EXPECT_NEAR(node->pan(), std::remainder(-4.0, 2 * M_PI), 0.01);
  goals.all.clear();
  seq = 0;
  opt.pan_rate_rad_s = 0;
  make();
  turn();
  invalid = 0;
  for (const auto& g : goals.all) invalid += !g.valid;
  EXPECT_GT(invalid, goals.size() / 2);  // out of view once turned by 0.6 rad: 3.4 of the 4 rad
}

// SIM_CONTROL ACTION_HIDE_GOAL: every frame taken within duration_s of plant time after the last state before it
// publishes valid = false (the detector alive, the marker occluded); then the marker is seen again.
TEST_F(PerceptionFixture, HideGoalSilencesItForTheDuration) {
  opt.noise_std_m = 0;
  opt.dropout_prob = 0;
  make();
  run(0, 1'000'000);
  sim_control_t c{};
  c.utime = 1;
  c.seq = 1;
  c.action = sim_control_t::ACTION_HIDE_GOAL;
  c.duration_s = 2.0;
  io.publish(io.bus.channels().sim_control, c);
  io.pump(*node);
  run(1'000'000, 4'000'000);
  int hidden = 0, seen_after = 0;
  for (const auto& g : goals.all) {
    if (g.utime >= 1'000'000 && g.utime < 2'999'000) {
      EXPECT_FALSE(g.valid) << g.utime;
      ++hidden;
    } else {
      EXPECT_TRUE(g.valid) << g.utime;
      seen_after += g.utime >= 2'999'000;
    }
  }
  EXPECT_EQ(node->framesHidden(), hidden);
  EXPECT_GE(hidden, 29);      // 2 s at 15 Hz: 30 frames (+-1 at the edges)
  EXPECT_GE(seen_after, 13);  // 1 s at 15 Hz, less the last frames' latency
}

}  // namespace

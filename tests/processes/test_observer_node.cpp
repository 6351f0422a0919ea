// ObserverNode: one WRENCH_ESTIMATE per STATE, answering that state; the stale-state fault at its deadline.
#include <gtest/gtest.h>
#include <cocarry/robot_state_t.hpp>
#include <cocarry/wrench_estimate_t.hpp>

#include "cocarry/bus/convert.hpp"
#include "cocarry/bus/run_loop.hpp"
#include "cocarry/processes/observer/observer_node.hpp"
#include "node_harness.hpp"
#include "test_util.hpp"

using namespace cocarry;

namespace {

struct ObserverFixture : ::testing::Test {
  test::InProcessBus io{"cocarry-observer"};
  WmmKinematics kin{test::model()};
  ObserverParams params;
  ObserverNodeOptions opt;
  test::Capture<wrench_estimate_t> estimates{io.bus, io.bus.channels().wrench_estimate};
  ObserverNode node{io.bus, io.monitor, kin, params, opt};
  int64_t seq = 0;

  void sendState() {
    RobotStateData s;
    s.utime = 1000 * ++seq;
    s.seq = seq;
    s.q.tail<7>() = test::q0Arm();
    s.tau_limit = test::model().effortLimits();
    io.publish(io.bus.channels().state,
               bus::toMessage(s, kin.flangeWorld(s.pose, s.qArm()), robot_state_t::PLANT_LOCKSTEP, 0));
    io.pump(node);
  }
};

TEST_F(ObserverFixture, PublishesOneEstimatePerStateAnsweringThatState) {
  for (int k = 0; k < 50; ++k) sendState();
  ASSERT_EQ(estimates.size(), 50u);
  for (size_t k = 0; k < estimates.size(); ++k) {
    EXPECT_EQ(estimates.all[k].state_seq, static_cast<int64_t>(k) + 1);
    EXPECT_EQ(estimates.all[k].utime, 1000 * (static_cast<int64_t>(k) + 1));
  }
}

TEST_F(ObserverFixture, StaleStateFaultAtItsDeadlineClearedByTheNextState) {
  sendState();
  bus::RunLoop loop(io.bus, node);
  const int64_t t0 = io.clock.monotonicUs();
  loop.runUntil(t0 + 100000);
  while (io.bus.handleOnce(0)) {
  }
  EXPECT_FALSE(io.faultRaised("stale_state"));
  loop.runUntil(t0 + 100002);
  while (io.bus.handleOnce(0)) {
  }
  EXPECT_TRUE(io.faultRaised("stale_state"));
  sendState();
  EXPECT_TRUE(io.faultCleared("stale_state"));
}

}  // namespace

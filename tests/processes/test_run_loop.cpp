// The run loop: it calls the node at its deadlines (and only then, with no messages), delivers messages in
// between, and ends when the node finishes or the stop predicate holds.
#include <gtest/gtest.h>
#include <cocarry/task_status_t.hpp>

#include "cocarry/bus/run_loop.hpp"
#include "node_harness.hpp"

using namespace cocarry;

namespace {

// Wakes every `period_us`, records when; counts messages seen on TASK_STATUS; finishes after `ticks` wake-ups.
class PeriodicNode final : public bus::Node {
 public:
  PeriodicNode(int64_t period_us, int ticks) : period_us_(period_us), ticks_(ticks) {}
  void start(int64_t now_us) override { next_ = now_us + period_us_; }
  void onTime(int64_t now_us) override {
    ++calls;
    if (now_us >= next_) {
      wakes.push_back(now_us);
      next_ += period_us_;
    }
  }
  int64_t deadlineUs() const override { return next_; }
  bool finished() const override { return static_cast<int>(wakes.size()) >= ticks_; }
  std::vector<int64_t> wakes;
  int calls = 0;

 private:
  int64_t period_us_, next_ = 0;
  int ticks_;
};

TEST(RunLoop, WakesTheNodeExactlyAtItsDeadlinesOnAManualClock) {
  test::InProcessBus io;
  PeriodicNode node(1000, 5);
  bus::RunLoop loop(io.bus, node);
  const int64_t t0 = io.clock.monotonicUs();
  EXPECT_EQ(loop.run([] { return false; }), 0);
  ASSERT_EQ(node.wakes.size(), 5u);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(node.wakes[k], t0 + 1000 * (k + 1));
  EXPECT_EQ(node.calls, 6) << "one call at the start, then one per deadline: none in between without messages";
}

TEST(RunLoop, DeliversMessagesBetweenDeadlinesAndStopsOnRequest) {
  test::InProcessBus io;
  PeriodicNode node(1000000, 1000);
  test::Capture<task_status_t> seen(io.bus, "TASK_STATUS");
  bus::RunLoop loop(io.bus, node);
  task_status_t st{};
  io.publish("TASK_STATUS", st);
  io.publish("TASK_STATUS", st);
  int iterations = 0;
  loop.run([&] { return ++iterations > 3; });
  EXPECT_EQ(seen.size(), 2u);
  EXPECT_EQ(node.wakes.size(), 1u) << "the clock moved to the first deadline once the bus was empty";
}

TEST(RunLoop, NeverWakesTheNodeBeforeItsDeadlineOnTheSystemClock) {
  // The system clock and an in-process bus: LCM waits in whole milliseconds, the loop sleeps the rest exactly, so no
  // wake-up comes early. (How late one comes depends on the machine's load: not asserted here.)
  bus::Bus bus(bus::BusOptions{"memq://", false, ""});
  PeriodicNode node(2000, 20);
  bus::RunLoop loop(bus, node);
  const int64_t t0 = bus.clock().monotonicUs();
  loop.run([] { return false; });
  const int64_t took = bus.clock().monotonicUs() - t0;
  EXPECT_GE(took, 40000);
  for (size_t k = 0; k < node.wakes.size(); ++k) EXPECT_GE(node.wakes[k], t0 + 2000 * static_cast<int64_t>(k + 1));
}

}  // namespace

// bus::SchedOptions / applySched: the control loop's SCHED_FIFO option (no bus).
#include <gtest/gtest.h>
#include <sched.h>
#include <unistd.h>

#include <stdexcept>

#include "cocarry/bus/sched.hpp"

using namespace cocarry;

TEST(Sched, PriorityZeroLeavesTheSchedulerAlone) {
  const int before = sched_getscheduler(0);
  EXPECT_EQ(bus::applySched(bus::SchedOptions{0}), "");
  EXPECT_EQ(sched_getscheduler(0), before);
  EXPECT_TRUE(bus::mayUseFifo(0));
}

TEST(Sched, OutOfRangeIsRefusedByName) {
  try {
    bus::applySched(bus::SchedOptions{100});
    FAIL() << "priority 100 accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("--rt-priority 100"), std::string::npos) << e.what();
  }
}

TEST(Sched, RunsTheThreadUnderFifoWhenPermittedElseSaysWhatIsMissing) {
  const int before = sched_getscheduler(0);
  sched_param old{};
  sched_getparam(0, &old);
  if (bus::mayUseFifo(10)) {
    EXPECT_EQ(bus::applySched(bus::SchedOptions{10}), "SCHED_FIFO priority 10");
    EXPECT_EQ(sched_getscheduler(0), SCHED_FIFO);
    sched_param p{};
    sched_getparam(0, &p);
    EXPECT_EQ(p.sched_priority, 10);
  } else {
    try {
      bus::applySched(bus::SchedOptions{10});
      FAIL() << "SCHED_FIFO applied without the permission mayUseFifo reports missing";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("CAP_SYS_NICE"), std::string::npos) << e.what();
    }
  }
  sched_setscheduler(0, before, &old);  // the test process back to what it was
  EXPECT_EQ(sched_getscheduler(0), before);
}

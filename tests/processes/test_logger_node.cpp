// RecordNode: records for its duration, then drains until drain_s without an event (max_drain_s in all); a stop
// request ends the recording the same way. Every event published before the end is in the file.
#include <gtest/gtest.h>
#include <cocarry/health_t.hpp>
#include <cocarry/task_status_t.hpp>
#include <lcm/lcm-cpp.hpp>

#include <filesystem>

#include "cocarry/bus/run_loop.hpp"
#include "cocarry/processes/logger/record_node.hpp"
#include "node_harness.hpp"

using namespace cocarry;

namespace {

struct LoggerFixture : ::testing::Test {
  test::InProcessBus io{"cocarry-logger"};
  std::string path = (std::filesystem::temp_directory_path() /
                      ("cocarry-test-record-" + std::to_string(::getpid()) + "-" +
                       ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".lcmlog"))
                         .string();
  logger::RecorderOptions rec_opt;
  void TearDown() override { std::filesystem::remove(path); }
  void publishStatus(int64_t k) {
    task_status_t st{};
    st.utime = k;
    io.publish("TASK_STATUS", st);
  }
  int64_t eventsInFile(const std::string& channel) const {
    lcm::LogFile log(path, "r");
    int64_t n = 0;
    while (const lcm::LogEvent* e = log.readNextEvent())
      if (e->channel == channel) ++n;
    return n;
  }
};

TEST_F(LoggerFixture, RecordsForItsDurationThenDrainsUntilQuiet) {
  rec_opt.channels = "TASK_STATUS";
  logger::Recorder rec(io.bus, io.monitor, path, rec_opt);
  logger::RecordTiming timing;
  timing.duration_s = 0.05;
  timing.drain_s = 0.2;
  logger::RecordNode node(io.monitor, rec, timing);
  bus::RunLoop loop(io.bus, node);
  const int64_t t0 = io.clock.monotonicUs();
  for (int k = 0; k < 50; ++k) {
    publishStatus(k);
    loop.runUntil(t0 + (k + 1) * 1000);
  }
  loop.runUntil(t0 + 50001);
  EXPECT_TRUE(node.draining());
  publishStatus(50);  // queued when the duration ended: still recorded by the drain
  const int64_t last_event = io.clock.monotonicUs();
  loop.runUntil(t0 + 60000);
  EXPECT_FALSE(node.finished());
  loop.runUntil(t0 + 2000000);
  ASSERT_TRUE(node.finished());
  EXPECT_EQ(node.elapsedUs(), last_event + 200000 - t0) << "the drain ends 0.2 s after the last event";
  EXPECT_EQ(rec.totalEvents(), 51);
  EXPECT_EQ(eventsInFile("TASK_STATUS"), 51);
}

TEST_F(LoggerFixture, StopRequestDrainsAtMostMaxDrainUnderContinuousTraffic) {
  rec_opt.channels = "TASK_STATUS";
  logger::Recorder rec(io.bus, io.monitor, path, rec_opt);
  logger::RecordTiming timing;
  timing.drain_s = 0.2;
  timing.max_drain_s = 1.0;
  logger::RecordNode node(io.monitor, rec, timing);
  bus::RunLoop loop(io.bus, node);
  const int64_t t0 = io.clock.monotonicUs();
  loop.runUntil(t0 + 10000);
  node.requestStop();
  int64_t k = 0;
  while (!node.finished() && k < 5000) {  // an event every 10 ms: never quiet for 0.2 s
    publishStatus(k++);
    loop.runUntil(io.clock.monotonicUs() + 10000);
  }
  ASSERT_TRUE(node.finished());
  EXPECT_NEAR(node.elapsedUs(), 10000 + 1000000, 10000);
  EXPECT_EQ(eventsInFile("TASK_STATUS"), rec.totalEvents());
}

}  // namespace

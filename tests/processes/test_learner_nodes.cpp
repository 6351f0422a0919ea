// The learner's nodes: the model publisher's period and end, the live collector's gap and timeout rules.
#include <gtest/gtest.h>
#include <cocarry/ft_sensor_t.hpp>
#include <cocarry/gmm_model_t.hpp>

#include <sstream>

#include "cocarry/bus/run_loop.hpp"
#include "cocarry/processes/learner/learner.hpp"
#include "node_harness.hpp"
#include "sample_models.hpp"

using namespace cocarry;

namespace {

TEST(ModelPublisherNode, PublishesTheThreeModelsEveryPeriodUntilItsEnd) {
  test::InProcessBus io("cocarry-learner");
  test::Capture<gmm_model_t> models(io.bus, io.bus.channels().gmm_model);
  const learner::StageModelSet set{test::impedanceModel(learning::kStageLift, 0.33, 0.49, 6, 3), test::carryModel(3),
                                   test::impedanceModel(learning::kStageLower, 0.49, 0.33, 3, 3)};
  learner::ModelPublisherNode node(io.bus, io.monitor, set, 1.0, 3.5);
  bus::RunLoop loop(io.bus, node);
  const int64_t t0 = io.clock.monotonicUs();
  loop.runUntil(t0 + 10000000);
  while (io.bus.handleOnce(0)) {
  }
  ASSERT_TRUE(node.finished());
  EXPECT_EQ(io.clock.monotonicUs(), t0 + 3500000) << "ends at publish_for_s";
  EXPECT_EQ(node.rounds(), 4) << "t = 0, 1, 2, 3 s";
  ASSERT_EQ(models.size(), 12u);
  for (size_t k = 0; k < models.size(); ++k) {
    EXPECT_EQ(models.all[k].stage, static_cast<int8_t>(k % 3 + 1));
    EXPECT_EQ(models.all[k].version, 3);
  }
}

TEST(LiveCollectorNode, EndsADemonstrationAfterTheHandleGapAndGivesUpAtTheTimeout) {
  test::InProcessBus io("cocarry-learner");
  learner::LearnerOptions o;
  o.live = true;
  o.live_demos = 1;
  o.live_gap_s = 2.0;
  o.live_timeout_s = 10.0;
  o.urdf = defaultUrdfPath();
  std::ostringstream log;
  learner::LiveCollectorNode node(io.bus, io.monitor, o, log);
  bus::RunLoop loop(io.bus, node);
  const int64_t t0 = io.clock.monotonicUs();
  loop.runUntil(t0 + 1000);
  ft_sensor_t f{};
  f.utime = 1;
  f.seq = 1;
  f.sensor_id = ft_sensor_t::SENSOR_DEMO_HANDLE;
  io.publish(io.bus.channels().demo_handle_ft, f);
  loop.runUntil(t0 + 2000);
  EXPECT_NE(log.str().find("demonstration started"), std::string::npos);
  // 2 s after the last handle force the demonstration ends; one force sample is no demonstration: discarded.
  loop.runUntil(t0 + 2000 + 2000000 - 1000);
  EXPECT_EQ(log.str().find("discarded"), std::string::npos);
  loop.runUntil(t0 + 2000 + 2000000 + 2);
  EXPECT_NE(log.str().find("discarded"), std::string::npos);
  EXPECT_FALSE(node.finished());
  EXPECT_THROW(loop.runUntil(t0 + 11000000), InputError);
  EXPECT_GE(io.clock.monotonicUs(), t0 + 10000000);
}

}  // namespace

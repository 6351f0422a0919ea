// The shared vocabulary (util/vocabulary.hpp): stage and mode codes are the message types' constants, and each has
// one name that reads back to its code.
#include <gtest/gtest.h>

#include <cocarry/gmm_model_t.hpp>
#include <cocarry/robot_command_t.hpp>

#include "cocarry/util/vocabulary.hpp"

namespace cocarry {
namespace {

TEST(Vocabulary, StagesAreTheMessageConstants) {
  EXPECT_EQ(kStageIdle, gmm_model_t::STAGE_IDLE);
  EXPECT_EQ(kStageLift, gmm_model_t::STAGE_LIFT);
  EXPECT_EQ(kStageCarry, gmm_model_t::STAGE_CARRY);
  EXPECT_EQ(kStageLower, gmm_model_t::STAGE_LOWER);
  EXPECT_EQ(kStageDone, gmm_model_t::STAGE_DONE);
}

TEST(Vocabulary, StageNamesRoundTrip) {
  EXPECT_STREQ(stageName(kStageIdle), "idle");
  EXPECT_STREQ(stageName(kStageLift), "lift");
  EXPECT_STREQ(stageName(kStageCarry), "carry");
  EXPECT_STREQ(stageName(kStageLower), "lower");
  EXPECT_STREQ(stageName(kStageDone), "done");
  for (int s = kStageIdle; s <= kStageDone; ++s) EXPECT_EQ(stageFromName(stageName(s)), s);
  EXPECT_STREQ(stageName(-1), "?");
  EXPECT_STREQ(stageName(kStageDone + 1), "?");
  EXPECT_EQ(stageFromName("?"), -1);
  EXPECT_EQ(stageFromName("Lift"), -1);
}

TEST(Vocabulary, ModesAreTheMessageConstants) {
  EXPECT_EQ(static_cast<int>(ControlMode::Idle), robot_command_t::MODE_IDLE);
  EXPECT_EQ(static_cast<int>(ControlMode::Admittance), robot_command_t::MODE_ADMITTANCE);
  EXPECT_EQ(static_cast<int>(ControlMode::Track), robot_command_t::MODE_TRACK);
  EXPECT_EQ(static_cast<int>(ControlMode::Reconfigure), robot_command_t::MODE_RECONFIGURE);
  EXPECT_EQ(static_cast<int>(ControlMode::Reproduce), robot_command_t::MODE_REPRODUCE);
  EXPECT_EQ(static_cast<int>(ControlMode::SafeStop), robot_command_t::MODE_SAFE_STOP);
}

TEST(Vocabulary, ModeNamesRoundTrip) {
  EXPECT_STREQ(modeName(ControlMode::Idle), "idle");
  EXPECT_STREQ(modeName(ControlMode::Admittance), "admittance");
  EXPECT_STREQ(modeName(ControlMode::Track), "track");
  EXPECT_STREQ(modeName(ControlMode::Reconfigure), "reconfigure");
  EXPECT_STREQ(modeName(ControlMode::Reproduce), "reproduce");
  EXPECT_STREQ(modeName(ControlMode::SafeStop), "safe_stop");
  for (int m = robot_command_t::MODE_IDLE; m <= robot_command_t::MODE_SAFE_STOP; ++m)
    EXPECT_EQ(modeFromName(modeName(m)), m);
  EXPECT_STREQ(modeName(99), "unknown");
  EXPECT_EQ(modeFromName("unknown"), -1);
}

}  // namespace
}  // namespace cocarry

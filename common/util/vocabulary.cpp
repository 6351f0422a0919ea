#include "cocarry/util/vocabulary.hpp"

namespace cocarry {
namespace {

constexpr const char* kStageNames[] = {"idle", "lift", "carry", "lower", "done"};
constexpr const char* kModeNames[] = {"idle", "admittance", "track", "reconfigure", "reproduce", "safe_stop"};
constexpr int kNumStages = sizeof kStageNames / sizeof kStageNames[0];
constexpr int kNumModes = sizeof kModeNames / sizeof kModeNames[0];
static_assert(kStageIdle == 0 && kStageDone == kNumStages - 1, "kStageNames follows the stage codes");
static_assert(static_cast<int>(ControlMode::Idle) == 0 && static_cast<int>(ControlMode::SafeStop) == kNumModes - 1,
              "kModeNames follows the mode codes");

int indexOf(const char* const* names, int n, const std::string& name) {
  for (int i = 0; i < n; ++i)
    if (name == names[i]) return i;
  return -1;
}

}  // namespace

const char* stageName(int stage) {
  return stage >= 0 && stage < kNumStages ? kStageNames[stage] : "?";
}

int stageFromName(const std::string& name) {
  return indexOf(kStageNames, kNumStages, name);
}

const char* modeName(int mode) {
  return mode >= 0 && mode < kNumModes ? kModeNames[mode] : "unknown";
}

int modeFromName(const std::string& name) {
  return indexOf(kModeNames, kNumModes, name);
}

}  // namespace cocarry

#pragma once
// A goal set (cocarry-run --goals FILE; docs/goals.md): the goals to demonstrate (the TP carry is trained on them)
// and the goals to test (each reproduced with the perception process in the loop, beside a reference demonstration
// to the same goal recorded for evaluation only). config/goals_default.yaml is the default and documents the format:
//   payload_kg: 3                      # optional: the run's first payload
//   demonstrate: [[dx, dy, dz], ...]   # carry displacement from the flange's start, placing height offset [m]
//   test: [[dx, dy, dz], ...]
//   jumps: [null, {at_s: 8, to: [dx, dy, dz]}]  # optional, one per test goal: the marker moves during the carry
//   hides: [null, {at_s: 8, for_s: 6}]          # optional, one per test goal: the marker is hidden (GOAL silent)
//   obstacles: [[dx, dy, r], ...]      # optional: circular obstacles the robot's map holds, centre from the flange's
//                                      # start and radius with clearance [m]; a test goal inside or behind one is
//                                      # refused (the controller's --goal-obstacle)
// Unknown keys and bad values throw InputError naming the file and the key.
#include <array>
#include <string>
#include <vector>

namespace cocarry::pipeline {

struct GoalJump {
  double at_s = -1;                   // carry time of the jump [s] (< 0: none)
  std::array<double, 3> to{0, 0, 0};  // the new goal, as the test goals [m]
};

/// The marker hidden from the camera during the carry (SIM_CONTROL ACTION_HIDE_GOAL): the goal-lost rules.
struct GoalHide {
  double at_s = -1;  // carry time at which it is hidden [s] (< 0: never)
  double for_s = 0;  // how long, plant time [s]
};

struct GoalSet {
  std::string source;
  double payload_kg = -1;  // < 0: the run's first payload
  std::vector<std::array<double, 3>> demonstrate, test;
  std::vector<GoalJump> jumps;                   // one per test goal (at_s < 0: none)
  std::vector<GoalHide> hides;                   // one per test goal (at_s < 0: none)
  std::vector<std::array<double, 3>> obstacles;  // [dx, dy, r] [m]
};

/// config/goals_default.yaml of this source tree.
std::string defaultGoalSetPath();
/// "default" is defaultGoalSetPath().
GoalSet loadGoalSet(const std::string& path);
GoalSet parseGoalSet(const std::string& yaml_text, const std::string& source);

}  // namespace cocarry::pipeline

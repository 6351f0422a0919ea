#pragma once
// The scenario file (YAML): plant, object, script, people and experiment parameters, validated value by value.
// config/scenario_default.yaml holds the paper's defaults. Unknown keys, wrong types, NaN/inf and out-of-range
// values throw InputError naming the file, the key and the value.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "cocarry/sim/plant.hpp"

namespace cocarry::sim {

struct ExperimentConfig {
  std::vector<double> payloads_kg = {1.0, 3.0, 5.0};  // force-capability / carrying payloads
  int demonstrations = 4;                             // number of demonstrations per payload
  std::uint64_t demonstration_seed = 100;             // demonstration i uses demonstration_seed + i
  /// Goals of the demonstrations (docs/goals.md): carry displacement dx, dy from the flange's start and placing
  /// surface dz about the start height [m] (script.carry_dx, carry_dy, place_dz of that demonstration);
  /// demonstration i (1-based) goes to goal (i - 1) mod size. Empty: every demonstration follows the script's.
  std::vector<std::array<double, 3>> demonstration_goals;
  void validate() const;
  /// The script of demonstration `demo` (1-based): `script` with that demonstration's goal, if any. Throws
  /// InputError if the goal does not fit the script (place_dz below lift_height).
  ScriptConfig scriptToGoal(const ScriptConfig& script, int demo) const;
};

struct Scenario {
  PlantConfig plant;
  ExperimentConfig experiment;
  void validate() const;
};

/// config/scenario_default.yaml of this source tree.
std::string defaultScenarioPath();
/// Reads and validates a scenario. A relative plant.urdf is resolved against the file's directory; an empty one
/// means the project URDF.
Scenario loadScenario(const std::string& path);
/// Same from YAML text (`source` names it in errors; relative paths resolve against `base_dir`).
Scenario parseScenario(const std::string& yaml_text, const std::string& source = "<text>",
                       const std::string& base_dir = "");
/// The effective scenario as YAML (every value; loadable again).
std::string dumpScenario(const Scenario& s);

}  // namespace cocarry::sim

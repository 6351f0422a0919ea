#pragma once
// The message of the InputError a scenario text raises, or "" when it parses (tests of the scenario's validation).
#include <string>

#include "cocarry/sim/scenario.hpp"
#include "cocarry/util/error.hpp"

namespace cocarry::sim::test {
inline std::string errorOf(const std::string& yaml) {
  try {
    parseScenario(yaml, "test.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace cocarry::sim::test

// Fuzz target: the scenario file parser (sim::parseScenario, YAML). Invariant: bad text is refused with
// cocarry::InputError only (naming the key and the value), never another exception or a crash; an accepted scenario
// validates and survives dumpScenario -> parseScenario.
#include <cstdint>
#include <string>

#include "cocarry/sim/scenario.hpp"
#include "fuzz_common.hpp"

using namespace cocarry;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  sim::Scenario s;
  try {
    s = sim::parseScenario(text, "<fuzz>", "/nonexistent-fuzz-dir");
  } catch (const InputError&) {
    return 0;
  } catch (const std::exception& e) {
    COCARRY_FUZZ_CHECK(false,
                       (std::string("parseScenario threw something other than InputError: ") + e.what()).c_str());
  }
  s.validate();
  try {
    sim::parseScenario(sim::dumpScenario(s), "<dump>", "/nonexistent-fuzz-dir");
  } catch (const std::exception& e) {
    COCARRY_FUZZ_CHECK(false, (std::string("a dumped scenario does not parse again: ") + e.what()).c_str());
  }
  return 0;
}

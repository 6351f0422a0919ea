// Fuzz target: model files (learning/model_io.hpp): JSON text -> nlohmann::json -> learning::modelFromJson.
// Invariants: a bad file is refused with learning::ModelError only (the documented contract: it names the field),
// never another exception or a crash; an accepted model survives modelToJson -> modelFromJson unchanged.
#include <cstdint>
#include <string>

#include "cocarry/learning/model_io.hpp"
#include "fuzz_common.hpp"

using namespace cocarry;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const nlohmann::json j = nlohmann::json::parse(data, data + size, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return 0;
  learning::GmmModel m;
  try {
    m = learning::modelFromJson(j);
  } catch (const learning::ModelError&) {
    return 0;
  } catch (const std::exception& e) {
    COCARRY_FUZZ_CHECK(false,
                       (std::string("modelFromJson threw something other than ModelError: ") + e.what()).c_str());
  }
  const nlohmann::json again = learning::modelToJson(m);
  const learning::GmmModel m2 = learning::modelFromJson(again);
  COCARRY_FUZZ_CHECK(learning::modelToJson(m2) == again, "model JSON does not round-trip");
  return 0;
}

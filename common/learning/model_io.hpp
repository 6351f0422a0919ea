#pragma once
// Versioned model files: JSON {"format": "cocarry-gmm", "format_version": 1, ...}.
// Doubles are written in nlohmann's shortest round-trip form, so save -> load is bit-exact.
#include <nlohmann/json.hpp>
#include <string>

#include "cocarry/learning/gmm.hpp"

namespace cocarry::learning {

inline constexpr const char* kModelFormat = "cocarry-gmm";
inline constexpr int kModelFormatVersion = 1;

/// Model -> JSON object (validates the model first; throws ModelError).
nlohmann::json modelToJson(const GmmModel& model);
/// JSON object -> validated model. Throws ModelError naming the field ("field 'means[2]': ...").
GmmModel modelFromJson(const nlohmann::json& j);

/// Writes a model file (pretty-printed JSON). Throws ModelError/InputError naming the file.
void saveModel(const GmmModel& model, const std::string& path);
/// Reads and validates a model file. Throws ModelError "path: field '...': ..." on any problem.
GmmModel loadModel(const std::string& path);

}  // namespace cocarry::learning

#pragma once
// The training report as JSON (nlohmann), written next to the models as training_report.json.
#include <nlohmann/json.hpp>
#include <string>

#include "cocarry/lfd/training.hpp"

namespace cocarry::lfd {

nlohmann::json stageReportToJson(const StageReport& r);
nlohmann::json trainReportToJson(const TrainReport& r);
/// Writes trainReportToJson(r) pretty-printed. Throws InputError naming the file.
void writeTrainReport(const TrainReport& r, const std::string& path);
/// Human-readable one-paragraph summary per stage (for the learner's console output).
std::string trainReportSummary(const TrainReport& r);

}  // namespace cocarry::lfd

#pragma once
// cocarry-learner's work, apart from the command line: load demonstration logs (or collect demonstrations live
// from the bus), segment them, train the three stage models, save them with a report, and ship them on GMM_MODEL.
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "bus/bus.hpp"
#include "learning/gmm.hpp"
#include "lfd/segmentation.hpp"
#include "lfd/training.hpp"
#include "log_loader.hpp"
#include "util/limits.hpp"

namespace cocarry::learner {

struct LearnerOptions {
  std::vector<std::string> logs;  ///< files or folders (offline training)
  std::string models_dir;         ///< --models: publish saved models, no training
  bool live = false;              ///< collect demonstrations from the bus
  int live_demos = 0;
  double live_gap_s = 2.0;      ///< a demonstration ends when DEMO_HANDLE_FT stops for this long [s]
  double live_timeout_s = 0.0;  ///< give up collecting after this long (0: never) [s]
  int64_t live_recv_buf_bytes = kLargeRecvBufBytes;  ///< socket receive buffer asked for in live mode [bytes]
  std::string segments_file;                         ///< manual segments (override per source)
  std::string out_dir;    ///< lift.json, carry.json, lower.json, training_report.json, segments.csv
  bool skip_bad = false;  ///< skip a log that is not a usable demonstration (with a warning)
  bool publish = false;
  double republish_s = 1.0;
  double publish_for_s = 0.0;  ///< 0: until SIGINT/SIGTERM
  std::string urdf;
  lfd::TrainOptions train;
  lfd::SegmentOptions segment;
  LoadOptions load;
  bus::BusOptions bus;
};

struct StageModelSet {
  learning::GmmModel lift, carry, lower;
};

/// Loads every log (expandLogPaths); a bad log throws unless skip_bad (then a warning on `log` and skipped).
std::vector<LogLoadResult> loadLogs(const LearnerOptions& o, std::ostream& log);

/// Segments each demonstration (a manual entry for its source overrides). Throws InputError naming the source.
std::vector<lfd::Segments> segmentAll(const std::vector<lfd::Demonstration>& demos, const LearnerOptions& o,
                                      std::ostream& log);

/// A table of the segments, one row per demonstration.
std::string segmentsTable(const std::vector<lfd::Demonstration>& demos, const std::vector<lfd::Segments>& segs);

/// Loads lift.json / carry.json / lower.json from a folder and checks each is the stage's model (stage code, dims,
/// inputs/outputs, stiffness, duration). Throws learning::ModelError / InputError naming the file.
StageModelSet loadModelSet(const std::string& dir);
/// Checks a stage model's shape; `what` names it in the error.
void checkStageModel(const learning::GmmModel& m, int stage, const std::string& what);

/// Writes the models, the report and segments.csv into out_dir (created if needed).
void saveOutputs(const std::string& out_dir, const lfd::TrainResult& r, const std::vector<lfd::Demonstration>& demos,
                 const std::vector<lfd::Segments>& segs);

/// Publishes the three models on GMM_MODEL now and every republish_s, with HEALTH as "cocarry-learner", until the
/// stop flag or publish_for_s. Returns the number of publication rounds.
int publishModels(const StageModelSet& models, const LearnerOptions& o, std::ostream& log);

/// Collects o.live_demos demonstrations from the bus (STATE + DEMO_HANDLE_FT, guarded Inboxes).
std::vector<lfd::Demonstration> collectLive(const LearnerOptions& o, std::ostream& log);

/// The whole run (offline, live or --models). Returns the exit status; throws on failure.
int runLearner(const LearnerOptions& o, std::ostream& log);

}  // namespace cocarry::learner

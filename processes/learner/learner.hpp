#pragma once
// cocarry-learner's work, apart from the command line: load demonstration logs (or collect demonstrations live
// from the bus), segment them, train the three stage models, save them with a report, and ship them on GMM_MODEL.
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include <cocarry/ft_sensor_t.hpp>
#include <cocarry/robot_state_t.hpp>
#include <cocarry/wrench_estimate_t.hpp>
#include <deque>

#include "cocarry/bus/bus.hpp"
#include "cocarry/bus/health.hpp"
#include "cocarry/bus/inbox.hpp"
#include "cocarry/bus/node.hpp"
#include "cocarry/learning/gmm.hpp"
#include "cocarry/lfd/anomaly_calibration.hpp"
#include "cocarry/lfd/segmentation.hpp"
#include "cocarry/lfd/tp_training.hpp"
#include "cocarry/lfd/training.hpp"
#include "cocarry/processes/learner/log_loader.hpp"
#include "cocarry/util/limits.hpp"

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
  /// --tp-carry: also fit the carry as a TP-GMM (frames: start, goal; lfd/tp_training.hpp) from demonstrations to
  /// several goals, saved as carry_tp.json and published on TPGMM_MODEL with the other models.
  bool tp_carry = false;
  lfd::TpCarryOptions tp;
  bool calibrate_anomaly = true;  ///< calibrate the partner-monitoring thresholds (lfd/anomaly_calibration.hpp)
  lfd::AnomalyCalibrationOptions anomaly;
  lfd::SegmentOptions segment;
  LoadOptions load;
  bus::BusOptions bus;
};

struct StageModelSet {
  learning::GmmModel lift, carry, lower;
  std::optional<learning::TpGmmModel> carry_tp =
      std::nullopt;  ///< the TP carry (--tp-carry; carry_tp.json), same version
};

/// Ships the three models on GMM_MODEL (and the TP carry, if any, on TPGMM_MODEL) now and every `republish_s` (a
/// controller keeps the newest version, so re-publication only helps a late or restarted controller), until
/// `publish_for_s` has passed (0: never).
class ModelPublisherNode final : public bus::Node {
 public:
  ModelPublisherNode(bus::Bus& bus, bus::ProcessMonitor& monitor, const StageModelSet& models, double republish_s,
                     double publish_for_s);
  void start(int64_t now_us) override;
  void onTime(int64_t now_us) override;
  int64_t deadlineUs() const override;
  bool finished() const override { return finished_; }
  int rounds() const { return rounds_; }

 private:
  bus::Bus& bus_;
  bus::ProcessMonitor& monitor_;
  const StageModelSet& models_;
  int64_t period_us_, for_us_;
  int64_t start_us_ = 0, next_us_ = 0;
  int rounds_ = 0;
  bool finished_ = false;
};

/// Live collection of demonstrations: every STATE, DEMO_HANDLE_FT and WRENCH_ESTIMATE through guarded deep Inboxes
/// (sequence gaps counted); a demonstration starts with the first DEMO_HANDLE_FT (with the second of states before
/// it) and ends when DEMO_HANDLE_FT has been silent for `live_gap_s`; it is kept if it can be segmented.
class LiveCollectorNode final : public bus::Node {
 public:
  LiveCollectorNode(bus::Bus& bus, bus::ProcessMonitor& monitor, const LearnerOptions& o, std::ostream& log);
  void start(int64_t now_us) override;
  /// Ends a demonstration after the gap; throws InputError at the collection timeout.
  void onTime(int64_t now_us) override;
  int64_t deadlineUs() const override;
  bool finished() const override { return static_cast<int>(demos_.size()) >= o_.live_demos; }
  std::vector<lfd::Demonstration>& demonstrations() { return demos_; }
  int64_t totalMissingStates() const { return total_missing_; }

 private:
  void onState(const robot_state_t& m);
  void onHandleForce(const ft_sensor_t& m);
  void onWrench(const wrench_estimate_t& m);
  void endDemonstration();

  const LearnerOptions& o_;
  std::ostream& log_;
  lfd::FlangeKinematics kin_;
  bool want_jacobian_;                    // velocities from the Jacobian (else from the plant's twist)
  std::deque<lfd::StateRecord> preroll_;  // the last second of states before a demonstration starts
  std::vector<lfd::StateRecord> states_;
  std::vector<lfd::ForceRecord> forces_, wrenches_;
  bool active_ = false;
  SeqGaps state_gaps_;
  int64_t total_missing_ = 0, start_us_ = 0;
  int attempt_ = 0;
  std::vector<lfd::Demonstration> demos_;
  std::string handle_channel_;
  bus::Inbox<robot_state_t> state_in_;
  bus::Inbox<ft_sensor_t> ft_in_;
  bus::Inbox<wrench_estimate_t> wrench_in_;
};

/// Loads every log (expandLogPaths); a bad log throws unless skip_bad (then a warning on `log` and skipped).
std::vector<LogLoadResult> loadLogs(const LearnerOptions& o, std::ostream& log);

/// Segments each demonstration (a manual entry for its source overrides). Throws InputError naming the source.
std::vector<lfd::Segments> segmentAll(const std::vector<lfd::Demonstration>& demos, const LearnerOptions& o,
                                      std::ostream& log);

/// A table of the segments, one row per demonstration.
std::string segmentsTable(const std::vector<lfd::Demonstration>& demos, const std::vector<lfd::Segments>& segs);

/// Loads lift.json / carry.json / lower.json (and carry_tp.json if present) from a folder and checks each is the
/// stage's model (stage code, dims, inputs/outputs, stiffness, duration). Throws learning::ModelError / InputError
/// naming the file.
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

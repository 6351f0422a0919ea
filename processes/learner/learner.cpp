#include "cocarry/processes/learner/learner.hpp"

#include <cocarry/ft_sensor_t.hpp>
#include <cocarry/gmm_model_t.hpp>
#include <cocarry/robot_state_t.hpp>
#include <cocarry/wrench_estimate_t.hpp>
#include <deque>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cocarry/bus/cli.hpp"
#include "cocarry/bus/convert.hpp"
#include "cocarry/bus/gmm_convert.hpp"
#include "cocarry/bus/health.hpp"
#include "cocarry/bus/inbox.hpp"
#include "cocarry/bus/run_loop.hpp"
#include "cocarry/bus/tpgmm_convert.hpp"
#include "cocarry/learning/model_io.hpp"
#include "cocarry/lfd/report.hpp"

namespace cocarry::learner {
namespace {}  // namespace

std::vector<LogLoadResult> loadLogs(const LearnerOptions& o, std::ostream& log) {
  const std::vector<std::string> paths = expandLogPaths(o.logs);
  LogLoader loader(RobotModel::load(o.urdf), o.load);
  std::vector<LogLoadResult> out;
  for (const std::string& p : paths) {
    try {
      LogLoadResult r = loader.load(p);
      for (const auto& d : r.damage) log << "cocarry-learner: warning: " << d << "\n";
      log << "  " << r.source << ": " << r.events << " events, " << r.demo.samples.size() << " samples (" << std::fixed
          << std::setprecision(1) << r.demo.samples.front().t << " to " << r.demo.samples.back().t << " s), read in "
          << std::setprecision(2) << r.read_time_s << " s";
      if (!r.other_channels.empty()) {
        log << "; other channels:";
        for (const auto& [c, n] : r.other_channels) log << " " << c << " (" << n << ")";
      }
      if (r.rejected) log << "; " << r.rejected << " messages rejected (last: " << r.last_reject << ")";
      log << "; " << r.states_missing << " STATE messages missing (sequence gaps)";
      if (r.assemble.dropped_stale_force)
        log << "; " << r.assemble.dropped_stale_force << " states without a fresh demonstrator force dropped";
      log << "\n";
      out.push_back(std::move(r));
    } catch (const InputError& e) {
      if (!o.skip_bad) throw;
      log << "cocarry-learner: warning: skipping " << e.what() << "\n";
    }
  }
  if (out.empty()) throw InputError("no usable demonstration log among " + std::to_string(paths.size()) + " files");
  return out;
}

std::vector<lfd::Segments> segmentAll(const std::vector<lfd::Demonstration>& demos, const LearnerOptions& o,
                                      std::ostream& log) {
  std::map<std::string, lfd::Segments> manual;
  if (!o.segments_file.empty()) manual = lfd::loadManualSegments(o.segments_file);
  std::vector<lfd::Segments> segs;
  for (const auto& d : demos) {
    const auto it = manual.find(d.source);
    if (it != manual.end()) {
      segs.push_back(it->second);
      manual.erase(it);
    } else {
      segs.push_back(lfd::segmentDemonstration(d, o.segment));
    }
  }
  for (const auto& [src, s] : manual)
    log << "cocarry-learner: warning: " << o.segments_file << ": no demonstration '" << src << "' (entry unused)\n";
  return segs;
}

std::string segmentsTable(const std::vector<lfd::Demonstration>& demos, const std::vector<lfd::Segments>& segs) {
  std::ostringstream t;
  size_t w = 6;
  for (const auto& d : demos) w = std::max(w, d.source.size());
  t << std::left << std::setw(static_cast<int>(w)) << "source" << std::right << "   lift [s]         carry [s]"
    << "        lower [s]        method\n";
  t << std::fixed << std::setprecision(2);
  for (size_t i = 0; i < demos.size(); ++i) {
    const auto& s = segs[i];
    t << std::left << std::setw(static_cast<int>(w)) << demos[i].source << std::right << "  " << std::setw(6)
      << s.lift[0] << "-" << std::setw(6) << s.lift[1] << "  " << std::setw(6) << s.carry[0] << "-" << std::setw(6)
      << s.carry[1] << "  " << std::setw(6) << s.lower[0] << "-" << std::setw(6) << s.lower[1] << "  " << s.method
      << "\n";
  }
  return t.str();
}

void checkStageModel(const learning::GmmModel& m, int stage, const std::string& what) {
  m.validate();
  if (m.stage != stage)
    throw learning::ModelError(what + ": stage " + std::to_string(m.stage) + ", expected " + std::to_string(stage) +
                               " (" + stageName(stage) + ")");
  const bool carry = stage == learning::kStageCarry;
  const std::vector<int> in = carry ? std::vector<int>{0, 1} : std::vector<int>{0};
  const std::vector<int> out = carry ? std::vector<int>{2, 3} : std::vector<int>{2};
  if (m.dim() != (carry ? 4 : 3))
    throw learning::ModelError(what + ": dimension " + std::to_string(m.dim()) + ", expected " + (carry ? "4" : "3"));
  if (m.inputs != in || m.outputs != out)
    throw learning::ModelError(what + ": unexpected inputs/outputs for the " + stageName(stage) + " stage");
  if (!carry && m.stiffness.size() != m.numComponents()) throw learning::ModelError(what + ": no stiffness vector");
  if (!(m.duration_s > 0)) throw learning::ModelError(what + ": duration_s must be positive");
  if (m.num_demonstrations < 1) throw learning::ModelError(what + ": num_demonstrations must be >= 1");
}

StageModelSet loadModelSet(const std::string& dir) {
  StageModelSet s;
  const auto one = [&](const char* name, int stage) {
    const std::string path = (std::filesystem::path(dir) / name).string();
    learning::GmmModel m = learning::loadModel(path);
    checkStageModel(m, stage, path);
    return m;
  };
  s.lift = one("lift.json", learning::kStageLift);
  s.carry = one("carry.json", learning::kStageCarry);
  s.lower = one("lower.json", learning::kStageLower);
  if (s.lift.version != s.carry.version || s.lift.version != s.lower.version)
    throw InputError(dir + ": the three models have different versions (" + std::to_string(s.lift.version) + ", " +
                     std::to_string(s.carry.version) + ", " + std::to_string(s.lower.version) + ")");
  const std::string tp = (std::filesystem::path(dir) / "carry_tp.json").string();
  if (std::filesystem::exists(tp)) {
    learning::TpGmmModel m = learning::loadTpModel(tp);
    m.validate();
    if (m.stage != learning::kStageCarry || m.dim() != 4 || m.numFrames() != 2 || m.inputs != std::vector<int>{0, 1} ||
        m.outputs != std::vector<int>{2, 3})
      throw learning::ModelError(tp + ": not a carry TP model (stage carry, x y dx dy, 2 frames, inputs x y)");
    if (m.version != s.lift.version)
      throw InputError(tp + ": version " + std::to_string(m.version) + " differs from the stage models' " +
                       std::to_string(s.lift.version));
    s.carry_tp = std::move(m);
  }
  return s;
}

void saveOutputs(const std::string& out_dir, const lfd::TrainResult& r, const std::vector<lfd::Demonstration>& demos,
                 const std::vector<lfd::Segments>& segs) {
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw InputError(out_dir + ": cannot create the output folder: " + ec.message());
  const auto p = [&](const char* f) { return (std::filesystem::path(out_dir) / f).string(); };
  learning::saveModel(r.lift, p("lift.json"));
  learning::saveModel(r.carry, p("carry.json"));
  learning::saveModel(r.lower, p("lower.json"));
  lfd::writeTrainReport(r.report, p("training_report.json"));
  std::vector<std::pair<std::string, lfd::Segments>> rows;
  for (size_t i = 0; i < demos.size(); ++i) rows.emplace_back(demos[i].source, segs[i]);
  lfd::writeSegmentsCsv(p("segments.csv"), rows);
}

ModelPublisherNode::ModelPublisherNode(bus::Bus& bus, bus::ProcessMonitor& monitor, const StageModelSet& models,
                                       double republish_s, double publish_for_s)
    : bus_(bus),
      monitor_(monitor),
      models_(models),
      period_us_(static_cast<int64_t>(republish_s * 1e6)),
      for_us_(static_cast<int64_t>(publish_for_s * 1e6)) {}

void ModelPublisherNode::start(int64_t now_us) {
  start_us_ = next_us_ = now_us;
  monitor_.publishHealth();
}

void ModelPublisherNode::onTime(int64_t now_us) {
  if (finished_) return;
  if (for_us_ > 0 && now_us - start_us_ >= for_us_) {
    finished_ = true;
    return;
  }
  if (now_us >= next_us_) {
    const int64_t ut = bus_.clock().wallUs();
    const std::string& channel = bus_.channels().gmm_model;
    // The TP carry first: a controller installs its policy when the three stage models are complete and never
    // swaps models under a running reproduction, so a TP carry arriving after them would wait for the next one.
    if (models_.carry_tp) bus_.publish(bus_.channels().tpgmm_model, bus::toMessage(*models_.carry_tp, ut));
    bus_.publish(channel, bus::toMessage(models_.lift, ut));
    bus_.publish(channel, bus::toMessage(models_.carry, ut));
    bus_.publish(channel, bus::toMessage(models_.lower, ut));
    ++rounds_;
    next_us_ += period_us_;
    if (next_us_ < now_us) next_us_ = now_us + period_us_;
  }
  monitor_.tick();
}

int64_t ModelPublisherNode::deadlineUs() const {
  int64_t due = std::min(next_us_, monitor_.nextHealthUs());
  if (for_us_ > 0) due = std::min(due, start_us_ + for_us_);
  return due;
}

int publishModels(const StageModelSet& models, const LearnerOptions& o, std::ostream& log) {
  bus::Bus bus(o.bus);
  bus::ProcessMonitor monitor(bus, "cocarry-learner");
  log << "cocarry-learner: publishing models version " << models.lift.version << " on " << bus.channels().gmm_model
      << " (" << bus.url() << ") every " << o.republish_s << " s"
      << (o.publish_for_s > 0 ? " for " : " until SIGINT/SIGTERM");
  if (o.publish_for_s > 0) log << o.publish_for_s << " s";
  log << "\n";
  ModelPublisherNode node(bus, monitor, models, o.republish_s, o.publish_for_s);
  bus::RunLoop(bus, node).run([] { return bus::stopFlag().load(); });
  if (bus.publishFailures() > 0)
    throw InputError(bus.channels().gmm_model + " publication failed " + std::to_string(bus.publishFailures()) +
                     " times");
  log << "cocarry-learner: published " << node.rounds() << " rounds of " << (models.carry_tp ? "4" : "3")
      << " models\n";
  return node.rounds();
}

namespace {
bus::InboxOptions everySample() {
  bus::InboxOptions deep;
  deep.queue_capacity = 4096;          // every sample is needed, not only the latest
  deep.require_increasing_seq = true;  // a replayed (older) message is not a sample; a new sender after 0.5 s is
  return deep;
}
}  // namespace

LiveCollectorNode::LiveCollectorNode(bus::Bus& bus, bus::ProcessMonitor& monitor, const LearnerOptions& o,
                                     std::ostream& log)
    : o_(o),
      log_(log),
      kin_(RobotModel::load(o.urdf)),
      want_jacobian_(o.load.assemble.velocity == lfd::VelocitySource::Jacobian),
      handle_channel_(bus.channels().demo_handle_ft),
      state_in_(bus, monitor, bus.channels().state, everySample(), [this](const robot_state_t& m) { onState(m); }),
      ft_in_(bus, monitor, bus.channels().demo_handle_ft, everySample(),
             [this](const ft_sensor_t& m) { onHandleForce(m); }),
      wrench_in_(bus, monitor, bus.channels().wrench_estimate, everySample(),
                 [this](const wrench_estimate_t& m) { onWrench(m); }) {
  if (o.live_demos < 1) throw InputError("--live needs --live-demos N >= 1");
}

void LiveCollectorNode::onState(const robot_state_t& m) {
  const lfd::StateRecord s = stateRecord(m, want_jacobian_ ? &kin_ : nullptr);
  state_gaps_.add(m.seq);
  if (active_) {
    states_.push_back(s);
  } else {
    preroll_.push_back(s);
    while (!preroll_.empty() && s.utime - preroll_.front().utime > 1000000) preroll_.pop_front();
  }
}

void LiveCollectorNode::onHandleForce(const ft_sensor_t& m) {
  if (!active_) {
    active_ = true;
    state_gaps_.resetCount();
    states_.assign(preroll_.begin(), preroll_.end());
    preroll_.clear();
    log_ << "cocarry-learner: demonstration started (" << handle_channel_ << ")\n";
  }
  forces_.push_back({m.utime, m.seq, Eigen::Vector3d(m.force[0], m.force[1], m.force[2])});
}

void LiveCollectorNode::onWrench(const wrench_estimate_t& m) {
  if (active_ && m.valid)
    wrenches_.push_back({m.utime, m.state_seq, Eigen::Vector3d(m.force[0], m.force[1], m.force[2])});
}

void LiveCollectorNode::start(int64_t now_us) {
  start_us_ = now_us;
}

void LiveCollectorNode::onTime(int64_t now_us) {
  if (finished()) return;
  if (o_.live_timeout_s > 0 && now_us - start_us_ > static_cast<int64_t>(o_.live_timeout_s * 1e6))
    throw InputError("live: only " + std::to_string(demos_.size()) + " of " + std::to_string(o_.live_demos) +
                     " demonstrations within --live-timeout-s " + std::to_string(o_.live_timeout_s));
  if (active_ && now_us - ft_in_.receiptUs() > static_cast<int64_t>(o_.live_gap_s * 1e6)) endDemonstration();
}

int64_t LiveCollectorNode::deadlineUs() const {
  int64_t due = kNever;
  if (o_.live_timeout_s > 0) due = start_us_ + static_cast<int64_t>(o_.live_timeout_s * 1e6) + 1;
  if (active_) due = std::min(due, ft_in_.receiptUs() + static_cast<int64_t>(o_.live_gap_s * 1e6) + 1);
  return due;
}

void LiveCollectorNode::endDemonstration() {
  active_ = false;
  const std::string source = "live-" + std::to_string(++attempt_);
  const int64_t missing_states = state_gaps_.missing();
  try {
    lfd::Demonstration d = lfd::assembleDemonstration(source, std::move(states_), std::move(forces_),
                                                      std::move(wrenches_), o_.load.assemble);
    lfd::segmentDemonstration(d, o_.segment);  // a demonstration that cannot be segmented is not kept
    log_ << "cocarry-learner: " << source << ": " << d.samples.size() << " samples ("
         << d.samples.back().t - d.samples.front().t << " s), " << missing_states
         << " STATE messages missing (sequence gaps) — demonstration " << demos_.size() + 1 << " of " << o_.live_demos
         << "\n";
    if (missing_states > 0)
      log_ << "cocarry-learner: warning: " << source << " lost " << missing_states
           << " states (by their sequence numbers); training uses the rest\n";
    total_missing_ += missing_states;
    demos_.push_back(std::move(d));
  } catch (const InputError& e) {
    log_ << "cocarry-learner: warning: discarded " << e.what() << "\n";
  }
  states_.clear();
  forces_.clear();
  wrenches_.clear();
}

std::vector<lfd::Demonstration> collectLive(const LearnerOptions& o, std::ostream& log) {
  if (o.live_demos < 1) throw InputError("--live needs --live-demos N >= 1");
  // Every sample counts: a large socket buffer, and STATE's sequence numbers checked (the kernel drops datagrams
  // silently when the buffer is full).
  bus::BusOptions bus_opt = o.bus;
  bus_opt.url = bus::withRecvBuffer(bus::resolveUrl(o.bus, nullptr), o.live_recv_buf_bytes);
  bus::Bus bus(bus_opt);
  bus::ProcessMonitor monitor(bus, "cocarry-learner");
  LiveCollectorNode node(bus, monitor, o, log);
  monitor.publishHealth();
  log << "cocarry-learner: waiting for " << o.live_demos << " demonstrations on " << bus.channels().demo_handle_ft
      << " (" << bus.url() << ")\n";
  bus::RunLoop(bus, node).run([] { return bus::stopFlag().load(); });
  if (!node.finished())
    throw InputError("stopped while collecting demonstrations (" + std::to_string(node.demonstrations().size()) +
                     " of " + std::to_string(o.live_demos) + ")");
  log << "cocarry-learner: live collection done: " << node.totalMissingStates() << " STATE messages missing in total\n";
  return std::move(node.demonstrations());
}

int runLearner(const LearnerOptions& o, std::ostream& log) {
  if (!o.models_dir.empty()) {
    StageModelSet m = loadModelSet(o.models_dir);
    if (!o.tp_carry) m.carry_tp.reset();  // the TP carry is shipped only when asked for (--tp-carry)
    log << "cocarry-learner: loaded models version " << m.lift.version << " from " << o.models_dir << "\n";
    publishModels(m, o, log);
    return 0;
  }
  std::vector<lfd::Demonstration> demos;
  if (o.live) {
    demos = collectLive(o, log);
  } else {
    if (o.logs.empty()) throw InputError("nothing to do: give --logs PATH..., --live or --models DIR");
    log << "cocarry-learner: reading logs\n";
    for (auto& r : loadLogs(o, log)) demos.push_back(std::move(r.demo));
  }
  const std::vector<lfd::Segments> segs = segmentAll(demos, o, log);
  log << "cocarry-learner: segments\n" << segmentsTable(demos, segs);
  lfd::TrainResult r = lfd::trainStages(demos, segs, o.train);
  if (o.calibrate_anomaly) {
    const lfd::AnomalyCalibration cal = lfd::calibrateAnomaly(demos, segs, o.train, o.anomaly, r);
    log << "cocarry-learner: anomaly thresholds (" << (cal.leave_one_out ? "leave-one-out" : "in-sample") << "):";
    for (const auto& sc : cal.stages)
      log << " " << stageName(sc.stage) << " " << std::fixed << std::setprecision(2) << sc.threshold
          << " sigma (max held-out " << sc.max_residual << "), NLL " << sc.nll_threshold << ";";
    log << "\n";
  }
  log << "cocarry-learner: trained " << demos.size() << " demonstrations in " << std::fixed << std::setprecision(2)
      << r.report.total_time_s << " s (version " << o.train.version << ")\n"
      << lfd::trainReportSummary(r.report);
  if (!o.out_dir.empty()) {
    saveOutputs(o.out_dir, r, demos, segs);
    log << "cocarry-learner: wrote lift.json, carry.json, lower.json, training_report.json, segments.csv to "
        << o.out_dir << "\n";
  }
  StageModelSet set{r.lift, r.carry, r.lower, std::nullopt};
  if (o.tp_carry) {
    lfd::TpCarryOptions tpo = o.tp;
    tpo.version = o.train.version;
    tpo.seed = o.train.seed + 7;  // its own stream (the stage fits use seed + stage)
    set.carry_tp = lfd::trainTpCarry(demos, segs, tpo);
    log << "cocarry-learner: TP carry (frames start, goal): K " << set.carry_tp->numComponents() << ", "
        << set.carry_tp->num_demonstrations << " demonstrations, mean log-likelihood " << std::setprecision(3)
        << set.carry_tp->mean_log_likelihood << " nats/sample\n";
    if (!o.out_dir.empty()) {
      learning::saveTpModel(*set.carry_tp, (std::filesystem::path(o.out_dir) / "carry_tp.json").string());
      log << "cocarry-learner: wrote carry_tp.json to " << o.out_dir << "\n";
    }
  }
  if (o.publish) publishModels(set, o, log);
  return 0;
}

}  // namespace cocarry::learner

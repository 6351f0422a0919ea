#include "learner.hpp"

#include <cocarry/ft_sensor_t.hpp>
#include <cocarry/gmm_model_t.hpp>
#include <cocarry/robot_state_t.hpp>
#include <cocarry/wrench_estimate_t.hpp>
#include <deque>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "bus/cli.hpp"
#include "bus/convert.hpp"
#include "bus/gmm_convert.hpp"
#include "bus/health.hpp"
#include "bus/inbox.hpp"
#include "learning/model_io.hpp"
#include "lfd/report.hpp"

namespace cocarry::learner {
namespace {

const char* stageName(int s) {
  return s == 1 ? "lift" : s == 2 ? "carry" : s == 3 ? "lower" : "?";
}

}  // namespace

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

int publishModels(const StageModelSet& models, const LearnerOptions& o, std::ostream& log) {
  bus::Bus bus(o.bus);
  bus::ProcessMonitor monitor(bus, "cocarry-learner");
  monitor.publishHealth();
  const std::string& channel = bus.channels().gmm_model;
  log << "cocarry-learner: publishing models version " << models.lift.version << " on " << channel << " (" << bus.url()
      << ") every " << o.republish_s << " s" << (o.publish_for_s > 0 ? " for " : " until SIGINT/SIGTERM");
  if (o.publish_for_s > 0) log << o.publish_for_s << " s";
  log << "\n";
  const int64_t start = bus::monotonicUs();
  const auto period_us = static_cast<int64_t>(o.republish_s * 1e6);
  int64_t next = start;
  int rounds = 0;
  while (!bus::stopFlag()) {
    const int64_t now = bus::monotonicUs();
    if (o.publish_for_s > 0 && now - start >= static_cast<int64_t>(o.publish_for_s * 1e6)) break;
    if (now >= next) {
      const int64_t ut = bus::wallTimeUs();
      bus.publish(channel, bus::toMessage(models.lift, ut));
      bus.publish(channel, bus::toMessage(models.carry, ut));
      bus.publish(channel, bus::toMessage(models.lower, ut));
      ++rounds;
      next += period_us;
      if (next < now) next = now + period_us;
    }
    bus.handleOnce(10);
    monitor.tick();
  }
  if (bus.publishFailures() > 0)
    throw InputError("GMM_MODEL publication failed " + std::to_string(bus.publishFailures()) + " times");
  log << "cocarry-learner: published " << rounds << " rounds of 3 models\n";
  return rounds;
}

std::vector<lfd::Demonstration> collectLive(const LearnerOptions& o, std::ostream& log) {
  if (o.live_demos < 1) throw InputError("--live needs --live-demos N >= 1");
  // Every sample counts: a large socket buffer, and STATE's sequence numbers checked (the kernel drops datagrams
  // silently when the buffer is full; a replay by lcm-logplayer -s 4 lost 2 % of the states with the default one).
  bus::BusOptions bus_opt = o.bus;
  bus_opt.url = bus::withRecvBuffer(bus::resolveUrl(o.bus, nullptr), o.live_recv_buf_bytes);
  bus::Bus bus(bus_opt);
  bus::ProcessMonitor monitor(bus, "cocarry-learner");
  lfd::FlangeKinematics kin(RobotModel::load(o.urdf));
  const bool want_jacobian = o.load.assemble.velocity == lfd::VelocitySource::Jacobian;
  std::deque<lfd::StateRecord> preroll;  // the last second of states before a demonstration starts
  std::vector<lfd::StateRecord> states;
  std::vector<lfd::ForceRecord> forces, wrenches;
  bool active = false;
  int64_t last_ft_us = 0;
  SeqGaps state_gaps;
  int64_t total_missing = 0;
  bus::InboxOptions deep;
  deep.queue_capacity = 4096;          // every sample is needed, not only the latest
  deep.require_increasing_seq = true;  // a replayed (older) message is not a sample; a new sender after 0.5 s is
  bus::Inbox<robot_state_t> state_in(bus, monitor, bus.channels().state, deep, [&](const robot_state_t& m) {
    const lfd::StateRecord s = stateRecord(m, want_jacobian ? &kin : nullptr);
    state_gaps.add(m.seq);
    if (active) {
      states.push_back(s);
    } else {
      preroll.push_back(s);
      while (!preroll.empty() && s.utime - preroll.front().utime > 1000000) preroll.pop_front();
    }
  });
  bus::Inbox<ft_sensor_t> ft_in(bus, monitor, bus.channels().demo_handle_ft, deep, [&](const ft_sensor_t& m) {
    if (!active) {
      active = true;
      state_gaps.resetCount();
      states.assign(preroll.begin(), preroll.end());
      preroll.clear();
      log << "cocarry-learner: demonstration started (" << bus.channels().demo_handle_ft << ")\n";
    }
    forces.push_back({m.utime, m.seq, Eigen::Vector3d(m.force[0], m.force[1], m.force[2])});
    last_ft_us = bus::monotonicUs();
  });
  bus::Inbox<wrench_estimate_t> wrench_in(
      bus, monitor, bus.channels().wrench_estimate, deep, [&](const wrench_estimate_t& m) {
        if (active && m.valid)
          wrenches.push_back({m.utime, m.state_seq, Eigen::Vector3d(m.force[0], m.force[1], m.force[2])});
      });
  monitor.publishHealth();
  log << "cocarry-learner: waiting for " << o.live_demos << " demonstrations on " << bus.channels().demo_handle_ft
      << " (" << bus.url() << ")\n";
  std::vector<lfd::Demonstration> demos;
  const int64_t start = bus::monotonicUs();
  int attempt = 0;
  while (static_cast<int>(demos.size()) < o.live_demos) {
    if (bus::stopFlag())
      throw InputError("stopped while collecting demonstrations (" + std::to_string(demos.size()) + " of " +
                       std::to_string(o.live_demos) + ")");
    if (o.live_timeout_s > 0 && bus::monotonicUs() - start > static_cast<int64_t>(o.live_timeout_s * 1e6))
      throw InputError("live: only " + std::to_string(demos.size()) + " of " + std::to_string(o.live_demos) +
                       " demonstrations within --live-timeout-s " + std::to_string(o.live_timeout_s));
    bus.handleOnce(10);
    monitor.tick();
    if (active && bus::monotonicUs() - last_ft_us > static_cast<int64_t>(o.live_gap_s * 1e6)) {
      active = false;
      const std::string source = "live-" + std::to_string(++attempt);
      const int64_t missing_states = state_gaps.missing();
      try {
        lfd::Demonstration d = lfd::assembleDemonstration(source, std::move(states), std::move(forces),
                                                          std::move(wrenches), o.load.assemble);
        lfd::segmentDemonstration(d, o.segment);  // a demonstration that cannot be segmented is not kept
        log << "cocarry-learner: " << source << ": " << d.samples.size() << " samples ("
            << d.samples.back().t - d.samples.front().t << " s), " << missing_states
            << " STATE messages missing (sequence gaps) — demonstration " << demos.size() + 1 << " of " << o.live_demos
            << "\n";
        if (missing_states > 0)
          log << "cocarry-learner: warning: " << source << " lost " << missing_states
              << " states (by their sequence numbers); training uses the rest\n";
        total_missing += missing_states;
        demos.push_back(std::move(d));
      } catch (const InputError& e) {
        log << "cocarry-learner: warning: discarded " << e.what() << "\n";
      }
      states.clear();
      forces.clear();
      wrenches.clear();
    }
  }
  log << "cocarry-learner: live collection done: " << total_missing << " STATE messages missing in total\n";
  return demos;
}

int runLearner(const LearnerOptions& o, std::ostream& log) {
  if (!o.models_dir.empty()) {
    const StageModelSet m = loadModelSet(o.models_dir);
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
  const lfd::TrainResult r = lfd::trainStages(demos, segs, o.train);
  log << "cocarry-learner: trained " << demos.size() << " demonstrations in " << std::fixed << std::setprecision(2)
      << r.report.total_time_s << " s (version " << o.train.version << ")\n"
      << lfd::trainReportSummary(r.report);
  if (!o.out_dir.empty()) {
    saveOutputs(o.out_dir, r, demos, segs);
    log << "cocarry-learner: wrote lift.json, carry.json, lower.json, training_report.json, segments.csv to "
        << o.out_dir << "\n";
  }
  if (o.publish) publishModels(StageModelSet{r.lift, r.carry, r.lower}, o, log);
  return 0;
}

}  // namespace cocarry::learner

#pragma once
// Reads demonstration logs (the files lcm-logger / lcm::LogFile write) as fast as it can, decodes STATE,
// DEMO_HANDLE_FT and WRENCH_ESTIMATE through the guarded decode path, and assembles one lfd::Demonstration per file.
//
// Damaged files: the file is read in memory (mapped), not through lcm::LogFile; every event header is checked first
// (sync word, channel length < 1000, the event fits in the file). A header cut off by the end of the file ends the
// reading ("truncated"); a bad header in the middle ("corrupted") is reported with its byte offset and the reader
// resynchronises on the next valid event header (sync word + plausible lengths + followed by another sync word or the
// end of the file). Every intact event is used (LCM 1.3.1's own reader also drops the intact event before a bad
// header).
#include <cocarry/robot_state_t.hpp>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "cocarry/lfd/demonstration.hpp"

namespace cocarry::learner {

/// One state message as a demonstration record: flange position from ee_pose_task, and (if `kin` is given) the
/// flange velocity J(q) qd. Shared by the offline log reader and live collection.
lfd::StateRecord stateRecord(const robot_state_t& m, lfd::FlangeKinematics* kin);

/// Messages missing from a stream by its sequence numbers (each forward jump of seq by k counts k - 1). Shared by
/// the offline log reader and live collection, so a live replay of a log reports the log's own gaps, no more.
class SeqGaps {
 public:
  void add(std::int64_t seq) {
    if (last_ >= 0 && seq > last_ + 1) missing_ += seq - last_ - 1;
    last_ = seq;
  }
  std::int64_t missing() const { return missing_; }
  void resetCount() { missing_ = 0; }

 private:
  std::int64_t last_ = -1, missing_ = 0;
};

struct LoadOptions {
  std::string channel_prefix;     ///< robot prefix of the channel names
  lfd::AssembleOptions assemble;  ///< velocity source etc.
};

struct LogLoadResult {
  std::string path;
  std::string source;  ///< basename of the file
  lfd::Demonstration demo;
  lfd::AssembleStats assemble;
  std::int64_t events = 0;                             ///< intact events read
  std::int64_t file_size = 0;                          ///< [bytes]
  std::map<std::string, std::int64_t> used_channels;   ///< STATE / DEMO_HANDLE_FT / WRENCH_ESTIMATE counts
  std::map<std::string, std::int64_t> other_channels;  ///< every other channel (counted, not an error)
  std::int64_t rejected = 0;                           ///< messages refused by the guarded decode
  std::string last_reject;                             ///< "<channel>: <reason>"
  std::int64_t wrench_invalid = 0;                     ///< wrench estimates with valid = false (not used)
  std::int64_t states_missing = 0;                     ///< STATE messages missing by their sequence numbers
  std::vector<std::string> damage;                     ///< one message per truncation / corruption
  double read_time_s = 0.0;                            ///< wall time of reading + decoding [s]
};

class LogLoader {
 public:
  LogLoader(const RobotModel& model, LoadOptions options);
  /// Throws InputError naming the file: cannot open, empty, not an LCM log (no intact event), no demonstration in
  /// it (no DEMO_HANDLE_FT), no STATE.
  LogLoadResult load(const std::string& path);

 private:
  lfd::FlangeKinematics kin_;
  LoadOptions opt_;
};

/// Expands files and folders (every *.lcmlog inside a folder, sorted by name; not recursive) into file paths.
/// Throws InputError for a path that does not exist or a folder without logs.
std::vector<std::string> expandLogPaths(const std::vector<std::string>& paths);

}  // namespace cocarry::learner

#pragma once
// cocarry-viewer --log: a recorded run served with no bus. Events of the served channels are decoded through the
// same guarded path as the Inboxes (bus::guardedDecode) and handed to the ViewerCore at the pace of the recording
// times the speed; play, pause, speed and seek come from the page (HTTP, any thread).
#include <lcm/lcm-cpp.hpp>

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

#include "cocarry/processes/viewer/viewer_core.hpp"

namespace cocarry::viewer {

struct PlaybackLimits {
  double min_speed = 0.25, max_speed = 8.0;  // [-]
  bool loop = true;                          // at the end, start again (false: pause at the end)
};

class LogPlayer {
 public:
  /// Opens and scans the log (first and last event time); throws InputError naming the file if it cannot.
  LogPlayer(const std::string& path, ViewerCore& core, PlaybackLimits lim = {});
  /// Plays until stop() is true. At the end of the log: from the start again (loop), or pause (play restarts it).
  void run(const std::function<bool()>& stop);

  void play(bool on);
  /// Throws InputError outside [min_speed, max_speed].
  void setSpeed(double s);
  /// Seeks to log time t_us (clamped to the log).
  void seekUs(int64_t t_us);
  /// {"mode":"log","file","start_us","end_us","t_us","playing","speed","events","rejected"}
  nlohmann::json status() const;
  /// Applies a control request {"play":bool,"speed":x,"seek_us":t} (any subset); returns status().
  nlohmann::json control(const nlohmann::json& req);

 private:
  int64_t positionUs(int64_t mono_us) const;  // log time now (lock held)
  void deliver(const lcm::LogEvent& e, int64_t mono_us);

  std::string path_;
  ViewerCore& core_;
  PlaybackLimits lim_;
  std::unique_ptr<lcm::LogFile> log_;
  int64_t start_us_ = 0, end_us_ = 0;
  mutable std::mutex m_;
  bool playing_ = true;
  double speed_ = 1.0;
  int64_t anchor_log_us_ = 0, anchor_mono_us_ = 0;
  int64_t seek_to_ = -1;  // pending seek, or -1
  int64_t last_delivered_us_ = 0;
  std::atomic<int64_t> events_{0}, rejected_{0};
};

}  // namespace cocarry::viewer

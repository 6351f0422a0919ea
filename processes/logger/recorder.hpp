#pragma once
// Records raw LCM events of the chosen channels to a log file in lcm-logger's format (lcm::LogFile, mode "w"),
// timestamped with the receive time [us]. Per-channel counts go to the ProcessMonitor (HEALTH). The events come
// from an LCM subscription (any provider), or are handed to record() by a reader of the sockets of its own
// (multicast_source.hpp), the channel regex then applied here.
#include <regex.h>
#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "cocarry/bus/bus.hpp"
#include "cocarry/bus/health.hpp"

namespace cocarry::logger {

struct RecorderOptions {
  std::string channels = ".*";   // POSIX regex, matched against the whole channel name (LCM's rule)
  int queue_capacity = 1000000;  // LCM subscription queue [messages]; drops happen when it fills
  int max_stat_channels = 200;   // channels tracked one by one on HEALTH; the rest are summed as "(other)"
  int64_t write_buffer_bytes = int64_t{1} << 20;  // the file's stdio buffer: at most one write(2) per this many
                                                  // bytes (a batch of runBatched is one write; a flush empties it)
};

struct ChannelCount {
  int64_t events = 0;
  int64_t bytes = 0;
};

/// Resolves --out: an existing directory (or a path ending in '/', created) gets a new file
/// DIR/cocarry-YYYYmmdd-HHMMSS[-N].lcmlog; a file path is used as is and must not exist unless `force`.
/// Throws cocarry::InputError.
std::string resolveOutPath(const std::string& out, bool force);

/// Datagrams the kernel dropped on this process's own UDP sockets (full receive buffer), from the `drops` column
/// of /proc/net/udp; -1 if unknown. LCM's own queue drops are not visible to the kernel: see Recorder counts.
int64_t ownUdpDrops();

class Recorder {
 public:
  /// How events reach the recorder: an LCM subscription on the bus, or record() calls.
  enum class Source { kSubscription, kExternal };
  /// Throws cocarry::InputError if the file cannot be created or the channel regex is bad.
  Recorder(bus::Bus& bus, bus::ProcessMonitor& monitor, const std::string& path, const RecorderOptions& opt,
           Source source = Source::kSubscription);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;
  /// Flushes buffered events to the file (call periodically and before exit).
  void flush();
  /// Writes one event received at recv_utime [us] if its channel matches the regex (Source::kExternal; the
  /// subscription's own events are already filtered by LCM). Returns true if recorded.
  bool record(const std::string& channel, const uint8_t* data, size_t size, int64_t recv_utime);
  const std::map<std::string, ChannelCount>& counts() const { return counts_; }
  int64_t totalEvents() const { return total_.events; }
  int64_t totalBytes() const { return total_.bytes; }
  int64_t writeErrors() const { return write_errors_; }
  const std::string& path() const { return path_; }

 private:
  struct Entry {
    bool match = false;
    ChannelCount* count = nullptr;
    bus::ChannelStats* stats = nullptr;
  };
  void onRaw(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  Entry& entry(const std::string& channel, bool matched);
  void write(Entry& e, const std::string& channel, const uint8_t* data, size_t size, int64_t recv_utime);
  bus::Bus& bus_;
  bus::ProcessMonitor& monitor_;
  RecorderOptions opt_;
  std::string path_;
  std::unique_ptr<char[]> file_buf_;  // outlives log_ (declared before it): the FILE's buffer
  std::unique_ptr<lcm::LogFile> log_;
  lcm::Subscription* sub_ = nullptr;
  regex_t regex_{};
  bool regex_ok_ = false;
  std::map<std::string, ChannelCount> counts_;
  std::unordered_map<std::string, Entry> entries_;  // every channel seen, matched or not
  int own_stats_ = 0;
  ChannelCount total_;
  int64_t write_errors_ = 0;
};

}  // namespace cocarry::logger

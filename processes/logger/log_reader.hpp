#pragma once
// A guarded reader of LCM log files (the format lcm-logger and lcm::LogFile write). lcm::LogFile asserts on a
// corrupt record (it aborts the process); this reader checks every length against the file instead, counts
// corrupt records and resynchronises on the next sync word.
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

namespace cocarry::logger {

struct RawEvent {
  int64_t eventnum = 0;
  int64_t timestamp_us = 0;  // receive time [us since the epoch]
  std::string channel;
  std::vector<uint8_t> data;
};

struct LogReaderLimits {
  int32_t max_channel_len = 1024;      // longer channel names are treated as corruption
  int64_t max_event_bytes = 64 << 20;  // larger events are treated as corruption
};

class LogReader {
 public:
  /// Throws cocarry::InputError if the file cannot be opened.
  explicit LogReader(const std::string& path, LogReaderLimits limits = {});
  /// Reads the next good event; false at the end of the file.
  bool next(RawEvent& ev);
  /// Records skipped because their header was inconsistent or the file ended inside them.
  int64_t corruptRecords() const { return corrupt_; }

 private:
  bool findSync();
  bool readBig(int n, uint64_t& v);
  bool readBytes(char* dst, int64_t n);
  std::vector<char> buf_;  // the stream's buffer (1 MiB: a few reads per megabyte of log)
  std::ifstream in_;
  LogReaderLimits limits_;
  int64_t file_size_ = 0;
  int64_t pos_ = 0;  // the read position, kept here (std::ifstream::tellg is a system call per call)
  int64_t corrupt_ = 0;
};

}  // namespace cocarry::logger

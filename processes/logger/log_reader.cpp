#include "cocarry/processes/logger/log_reader.hpp"

#include "cocarry/util/parse.hpp"

namespace cocarry::logger {

namespace {
constexpr uint32_t kSync = 0xEDA1DA01u;  // LCM log record sync word
constexpr int64_t kHeaderBytes = 4 + 8 + 8 + 4 + 4;

bool readBig(std::ifstream& in, int n, uint64_t& v) {
  uint8_t b[8];
  if (!in.read(reinterpret_cast<char*>(b), n)) return false;
  v = 0;
  for (int i = 0; i < n; ++i) v = (v << 8) | b[i];
  return true;
}
}  // namespace

LogReader::LogReader(const std::string& path, LogReaderLimits limits) : in_(path, std::ios::binary), limits_(limits) {
  if (!in_) throw InputError("log file '" + path + "' cannot be opened (missing or no permission)");
  in_.seekg(0, std::ios::end);
  file_size_ = static_cast<int64_t>(in_.tellg());
  in_.seekg(0);
}

bool LogReader::findSync() {
  uint32_t window = 0;
  int have = 0;
  char c;
  while (in_.get(c)) {
    window = (window << 8) | static_cast<uint8_t>(c);
    if (++have >= 4 && window == kSync) return true;
  }
  return false;
}

bool LogReader::next(RawEvent& ev) {
  for (;;) {
    const int64_t record_start = static_cast<int64_t>(in_.tellg());
    if (record_start < 0 || !findSync()) return false;
    const int64_t sync_end = static_cast<int64_t>(in_.tellg());
    const bool skipped_bytes = sync_end - 4 != record_start;
    if (skipped_bytes) ++corrupt_;
    uint64_t num = 0, ts = 0, clen = 0, dlen = 0;
    if (!readBig(in_, 8, num) || !readBig(in_, 8, ts) || !readBig(in_, 4, clen) || !readBig(in_, 4, dlen)) {
      ++corrupt_;  // file ends inside a header (e.g. a logger killed mid-write)
      return false;
    }
    const int32_t channel_len = static_cast<int32_t>(clen);
    const int32_t data_len = static_cast<int32_t>(dlen);
    const int64_t remaining = file_size_ - (sync_end - 4 + kHeaderBytes);
    if (channel_len <= 0 || channel_len > limits_.max_channel_len || data_len < 0 ||
        data_len > limits_.max_event_bytes || int64_t(channel_len) + data_len > remaining) {
      ++corrupt_;
      in_.clear();
      in_.seekg(sync_end);  // resynchronise after this sync word
      continue;
    }
    ev.eventnum = static_cast<int64_t>(num);
    ev.timestamp_us = static_cast<int64_t>(ts);
    ev.channel.assign(static_cast<size_t>(channel_len), '\0');
    ev.data.resize(static_cast<size_t>(data_len));
    if (!in_.read(ev.channel.data(), channel_len) || !in_.read(reinterpret_cast<char*>(ev.data.data()), data_len)) {
      ++corrupt_;
      return false;
    }
    return true;
  }
}

}  // namespace cocarry::logger

#include "cocarry/processes/logger/log_reader.hpp"

#include "cocarry/util/parse.hpp"

namespace cocarry::logger {

namespace {
constexpr uint32_t kSync = 0xEDA1DA01u;  // LCM log record sync word
constexpr int64_t kHeaderBytes = 4 + 8 + 8 + 4 + 4;
constexpr size_t kBufferBytes = size_t{1} << 20;
}  // namespace

LogReader::LogReader(const std::string& path, LogReaderLimits limits) : buf_(kBufferBytes), limits_(limits) {
  in_.rdbuf()->pubsetbuf(buf_.data(), static_cast<std::streamsize>(buf_.size()));
  in_.open(path, std::ios::binary);
  if (!in_) throw InputError("log file '" + path + "' cannot be opened (missing or no permission)");
  in_.seekg(0, std::ios::end);
  file_size_ = static_cast<int64_t>(in_.tellg());
  in_.seekg(0);
  pos_ = 0;
}

bool LogReader::readBytes(char* dst, int64_t n) {
  if (!in_.read(dst, n)) return false;
  pos_ += n;
  return true;
}

bool LogReader::readBig(int n, uint64_t& v) {
  uint8_t b[8];
  if (!readBytes(reinterpret_cast<char*>(b), n)) return false;
  v = 0;
  for (int i = 0; i < n; ++i) v = (v << 8) | b[i];
  return true;
}

bool LogReader::findSync() {
  uint32_t window = 0;
  int have = 0;
  char c;
  while (in_.get(c)) {
    ++pos_;
    window = (window << 8) | static_cast<uint8_t>(c);
    if (++have >= 4 && window == kSync) return true;
  }
  return false;
}

bool LogReader::next(RawEvent& ev) {
  for (;;) {
    const int64_t record_start = pos_;
    if (!findSync()) return false;
    const int64_t sync_end = pos_;
    const bool skipped_bytes = sync_end - 4 != record_start;
    if (skipped_bytes) ++corrupt_;
    uint64_t num = 0, ts = 0, clen = 0, dlen = 0;
    if (!readBig(8, num) || !readBig(8, ts) || !readBig(4, clen) || !readBig(4, dlen)) {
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
      pos_ = sync_end;
      continue;
    }
    ev.eventnum = static_cast<int64_t>(num);
    ev.timestamp_us = static_cast<int64_t>(ts);
    ev.channel.assign(static_cast<size_t>(channel_len), '\0');
    ev.data.resize(static_cast<size_t>(data_len));
    if (!readBytes(ev.channel.data(), channel_len) || !readBytes(reinterpret_cast<char*>(ev.data.data()), data_len)) {
      ++corrupt_;
      return false;
    }
    return true;
  }
}

}  // namespace cocarry::logger

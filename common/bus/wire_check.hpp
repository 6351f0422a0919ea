#pragma once
// Pre-decode checks of raw LCM bytes. LCM 1.3.1's generated decoders resize vectors from the count fields
// before checking them against the buffer: a valid hash with an absurd count allocates gigabytes or throws.
// These checks walk the wire format and refuse any count or string length the buffer cannot hold,
// so decode() is only ever called on a buffer whose structure is consistent.
#include <cstddef>
#include <cstdint>
#include <string>

namespace cocarry::bus {

class WireWalker {
 public:
  WireWalker(const uint8_t* data, size_t size) : d_(data), n_(size) {}
  bool i8(int8_t* v = nullptr);
  bool i32(int32_t* v = nullptr);
  bool i64(int64_t* v = nullptr);
  bool skip(size_t bytes);
  bool doubles(int64_t count) { return count >= 0 && skipCount(count, 8); }
  bool i32s(int64_t count) { return count >= 0 && skipCount(count, 4); }
  bool i64s(int64_t count) { return count >= 0 && skipCount(count, 8); }
  bool strings(int64_t count, size_t max_len = 4096);
  /// A count field: read, then require 0 <= count <= max_count.
  bool count(int32_t* v, int32_t max_count);
  bool atEnd() const { return pos_ == n_; }
  size_t pos() const { return pos_; }

 private:
  bool skipCount(int64_t count, size_t elem);
  const uint8_t* d_;
  size_t n_;
  size_t pos_ = 0;
};

/// Per-type structural check of a whole message buffer (including the 8-byte hash). Returns false and a reason.
template <class T>
bool wireCheck(const uint8_t* data, size_t size, std::string& why);

}  // namespace cocarry::bus

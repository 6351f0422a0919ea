#include "cocarry/bus/wire_check.hpp"

#include <cstring>

#include <cocarry/controller_mode_t.hpp>
#include <cocarry/fault_t.hpp>
#include <cocarry/ft_sensor_t.hpp>
#include <cocarry/gmm_model_t.hpp>
#include <cocarry/goal_t.hpp>
#include <cocarry/ground_truth_t.hpp>
#include <cocarry/health_t.hpp>
#include <cocarry/robot_command_t.hpp>
#include <cocarry/robot_state_t.hpp>
#include <cocarry/sim_control_t.hpp>
#include <cocarry/task_status_t.hpp>
#include <cocarry/tpgmm_model_t.hpp>
#include <cocarry/wrench_estimate_t.hpp>

namespace cocarry::bus {

bool WireWalker::skipCount(int64_t count, size_t elem) {
  const uint64_t bytes = static_cast<uint64_t>(count) * elem;
  if (count < 0 || bytes > n_ - pos_) return false;
  pos_ += bytes;
  return true;
}

bool WireWalker::skip(size_t bytes) {
  if (bytes > n_ - pos_) return false;
  pos_ += bytes;
  return true;
}

bool WireWalker::i8(int8_t* v) {
  if (n_ - pos_ < 1) return false;
  if (v) *v = static_cast<int8_t>(d_[pos_]);
  pos_ += 1;
  return true;
}

bool WireWalker::i32(int32_t* v) {
  if (n_ - pos_ < 4) return false;
  const uint32_t u = (uint32_t(d_[pos_]) << 24) | (uint32_t(d_[pos_ + 1]) << 16) | (uint32_t(d_[pos_ + 2]) << 8) |
                     uint32_t(d_[pos_ + 3]);
  if (v) *v = static_cast<int32_t>(u);
  pos_ += 4;
  return true;
}

bool WireWalker::i64(int64_t* v) {
  if (n_ - pos_ < 8) return false;
  uint64_t u = 0;
  for (int i = 0; i < 8; ++i) u = (u << 8) | d_[pos_ + i];
  if (v) *v = static_cast<int64_t>(u);
  pos_ += 8;
  return true;
}

bool WireWalker::strings(int64_t count, size_t max_len) {
  if (count < 0) return false;
  for (int64_t i = 0; i < count; ++i) {
    int32_t len = 0;
    if (!i32(&len)) return false;
    if (len < 1 || static_cast<size_t>(len) > max_len || !skip(static_cast<size_t>(len))) return false;
    if (d_[pos_ - 1] != 0) return false;  // LCM strings carry their terminating NUL
    // ... and no other: LCM's C++ decoder keeps a NUL inside the string, but its encoder stops there (c_str), so
    // the message would not survive re-encoding (a re-published or logged copy differs) and a name such as
    // "cocarry-plant\0x" would print like one it is not.
    if (std::memchr(d_ + pos_ - static_cast<size_t>(len), 0, static_cast<size_t>(len) - 1) != nullptr) return false;
  }
  return true;
}

bool WireWalker::count(int32_t* v, int32_t max_count) {
  if (!i32(v)) return false;
  return *v >= 0 && *v <= max_count;
}

namespace {
// Fixed-layout messages: the encoded size never changes, so the exact length is the whole check.
template <class T>
bool fixedSize(size_t size, std::string& why) {
  const size_t expected = static_cast<size_t>(T().getEncodedSize());
  if (size != expected) {
    why = "size " + std::to_string(size) + " != " + std::to_string(expected);
    return false;
  }
  return true;
}
bool hashOk(WireWalker& w, int64_t hash, std::string& why) {
  int64_t h = 0;
  if (!w.i64(&h) || h != hash) {
    why = "type hash mismatch";
    return false;
  }
  return true;
}
}  // namespace

#define COCARRY_FIXED_WIRE_CHECK(T)                                                       \
  template <>                                                                             \
  bool wireCheck<T>(const uint8_t* data, size_t size, std::string& why) {                 \
    WireWalker w(data, size);                                                             \
    return hashOk(w, static_cast<int64_t>(T::getHash()), why) && fixedSize<T>(size, why); \
  }
COCARRY_FIXED_WIRE_CHECK(cocarry::robot_state_t)
COCARRY_FIXED_WIRE_CHECK(cocarry::robot_command_t)
COCARRY_FIXED_WIRE_CHECK(cocarry::wrench_estimate_t)
COCARRY_FIXED_WIRE_CHECK(cocarry::ft_sensor_t)
COCARRY_FIXED_WIRE_CHECK(cocarry::ground_truth_t)
COCARRY_FIXED_WIRE_CHECK(cocarry::task_status_t)
COCARRY_FIXED_WIRE_CHECK(cocarry::controller_mode_t)
COCARRY_FIXED_WIRE_CHECK(cocarry::sim_control_t)
COCARRY_FIXED_WIRE_CHECK(cocarry::goal_t)
COCARRY_FIXED_WIRE_CHECK(cocarry::tpgmm_model_t)
#undef COCARRY_FIXED_WIRE_CHECK

constexpr int32_t kMaxGmmDim = 16;
constexpr int32_t kMaxGmmComponents = 64;

template <>
bool wireCheck<cocarry::gmm_model_t>(const uint8_t* data, size_t size, std::string& why) {
  WireWalker w(data, size);
  if (!hashOk(w, static_cast<int64_t>(cocarry::gmm_model_t::getHash()), why)) return false;
  int32_t dim = 0, k = 0, cov = 0, ns = 0, ni = 0, no = 0;
  const bool ok = w.i64() && w.i64() && w.i8() && w.count(&dim, kMaxGmmDim) && w.count(&k, kMaxGmmComponents) &&
                  w.strings(dim, 64) && w.strings(dim, 64) && w.doubles(k) && w.doubles(int64_t(k) * dim) &&
                  w.count(&cov, kMaxGmmDim * kMaxGmmDim) && w.doubles(int64_t(k) * cov) &&
                  w.count(&ns, kMaxGmmComponents) && w.doubles(ns) && w.count(&ni, kMaxGmmDim) && w.i32s(ni) &&
                  w.count(&no, kMaxGmmDim) && w.i32s(no) && w.doubles(dim) && w.doubles(dim) && w.doubles(3) &&
                  w.doubles(3) && w.doubles(1) && w.i32() && w.doubles(1) && w.i8() && w.doubles(2) && w.doubles(3) &&
                  w.atEnd();
  if (!ok) why = "inconsistent counts or length (dim " + std::to_string(dim) + ", K " + std::to_string(k) + ")";
  return ok;
}

template <>
bool wireCheck<cocarry::fault_t>(const uint8_t* data, size_t size, std::string& why) {
  WireWalker w(data, size);
  if (!hashOk(w, static_cast<int64_t>(cocarry::fault_t::getHash()), why)) return false;
  const bool ok =
      w.i64() && w.strings(1, 256) && w.i32() && w.strings(1, 256) && w.strings(1, 4096) && w.i8() && w.atEnd();
  if (!ok) why = "inconsistent string lengths";
  return ok;
}

template <>
bool wireCheck<cocarry::health_t>(const uint8_t* data, size_t size, std::string& why) {
  WireWalker w(data, size);
  if (!hashOk(w, static_cast<int64_t>(cocarry::health_t::getHash()), why)) return false;
  int32_t n = 0;
  const bool ok = w.i64() && w.strings(1, 256) && w.i32() && w.doubles(1) && w.count(&n, 256) && w.strings(n, 256) &&
                  w.i64s(n) && w.i64s(n) && w.i64s(n) && w.strings(n, 512) && w.i32() && w.atEnd();
  if (!ok) why = "inconsistent counts or string lengths";
  return ok;
}

}  // namespace cocarry::bus

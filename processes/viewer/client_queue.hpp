#pragma once
// A bounded FIFO that never blocks its producer: when full, push() drops the OLDEST element (a viewer wants the
// newest state; a client that falls behind sees a gap, never a growing delay or a stalled publisher). Thread-safe:
// one producer (the bus thread) and one consumer (the client's sender thread).
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>

namespace cocarry::viewer {

template <class T>
class DropOldestQueue {
 public:
  explicit DropOldestQueue(size_t capacity) : capacity_(capacity < 1 ? 1 : capacity) {}

  /// Never blocks on the consumer. Returns false if an old element was dropped to make room.
  bool push(T v) {
    bool kept_all = true;
    {
      std::lock_guard<std::mutex> lk(m_);
      if (closed_) return false;
      if (q_.size() >= capacity_) {
        q_.pop_front();
        ++dropped_;
        kept_all = false;
      }
      q_.push_back(std::move(v));
    }
    cv_.notify_one();
    return kept_all;
  }
  /// Waits up to `timeout` for an element; nullopt on timeout or when closed and empty.
  std::optional<T> pop(std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lk(m_);
    cv_.wait_for(lk, timeout, [&] { return closed_ || !q_.empty(); });
    if (q_.empty()) return std::nullopt;
    T v = std::move(q_.front());
    q_.pop_front();
    return v;
  }
  void close() {
    {
      std::lock_guard<std::mutex> lk(m_);
      closed_ = true;
    }
    cv_.notify_all();
  }
  bool closed() const {
    std::lock_guard<std::mutex> lk(m_);
    return closed_;
  }
  size_t size() const {
    std::lock_guard<std::mutex> lk(m_);
    return q_.size();
  }
  int64_t dropped() const {
    std::lock_guard<std::mutex> lk(m_);
    return dropped_;
  }
  size_t capacity() const { return capacity_; }

 private:
  const size_t capacity_;
  mutable std::mutex m_;
  std::condition_variable cv_;
  std::deque<T> q_;
  int64_t dropped_ = 0;
  bool closed_ = false;
};

}  // namespace cocarry::viewer

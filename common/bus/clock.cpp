#include "cocarry/bus/clock.hpp"

#include <cerrno>
#include <chrono>
#include <ctime>

namespace cocarry::bus {

int64_t SystemClock::monotonicUs() const {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

int64_t SystemClock::wallUs() const {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

void SystemClock::sleepUntilUs(int64_t t_us) {
  // steady_clock is CLOCK_MONOTONIC on Linux (libstdc++), so the absolute deadline is in the same time base.
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_us / 1000000);
  ts.tv_nsec = static_cast<long>((t_us % 1000000) * 1000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

SystemClock& systemClock() {
  static SystemClock clock;
  return clock;
}

}  // namespace cocarry::bus

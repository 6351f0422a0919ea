#include "cocarry/learning/parallel_for.hpp"

#include <algorithm>

namespace cocarry::learning::detail {

int threadCount(int requested) {
  if (requested > 0) return requested;
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

}  // namespace cocarry::learning::detail

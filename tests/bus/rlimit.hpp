#pragma once
#include <cstddef>

namespace cocarry::test {
constexpr size_t kAddressSpaceLimit = size_t(1) << 30;  // 1 GB
constexpr long kMaxRssKb = 200 * 1024;                  // peak resident set the whole test run may reach
}  // namespace cocarry::test

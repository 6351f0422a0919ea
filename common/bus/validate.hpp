#pragma once
// Semantic validation of decoded messages: finite numbers, sizes, ranges, positive-definite covariances.
// Sequence/time ordering is checked by the Inbox (it needs history).
#include <string>

namespace cocarry::bus {

template <class T>
bool validate(const T& msg, std::string& why);

}  // namespace cocarry::bus

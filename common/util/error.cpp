#include "cocarry/util/error.hpp"

namespace cocarry {

int exitCodeFor(const std::exception& e) {
  return dynamic_cast<const InputError*>(&e) ? kExitBadInput : kExitFailure;
}

}  // namespace cocarry

#include "cocarry/util/paths.hpp"

namespace cocarry {

std::string builtUrdfPath() {
  return COCARRY_DEFAULT_URDF;
}
std::string builtConfigDir() {
  return COCARRY_CONFIG_DIR;
}

}  // namespace cocarry

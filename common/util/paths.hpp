#pragma once
// Where the build put the project's data: the one robot model and the config folder. The paths are compiled into
// this library only (paths.cpp), so no other translation unit depends on where the tree was checked out.
#include <string>

namespace cocarry {

/// The robot model every binary reads by default (common/urdf/cocarry_wmm.urdf of the source tree).
std::string builtUrdfPath();
/// The config folder of the source tree (scenario files).
std::string builtConfigDir();

}  // namespace cocarry

add_library(cocarry_util STATIC
  error.cpp
  parse.cpp
  paths.cpp
  vocabulary.cpp)
target_link_libraries(cocarry_util PUBLIC cocarry_include)
target_link_libraries(cocarry_util PUBLIC Eigen3::Eigen cocarry_lcmtypes_headers PRIVATE cocarry_warnings)
add_dependencies(cocarry_util cocarry_lcmtypes_cpp)
target_compile_definitions(cocarry_util PRIVATE
  COCARRY_DEFAULT_URDF="${COCARRY_URDF}" COCARRY_CONFIG_DIR="${COCARRY_CONFIG_DIR}")
set_target_properties(cocarry_util PROPERTIES POSITION_INDEPENDENT_CODE ON)

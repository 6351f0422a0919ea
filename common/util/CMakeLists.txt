add_library(cocarry_util STATIC
  parse.cpp
  paths.cpp)
target_include_directories(cocarry_util PUBLIC ${CMAKE_SOURCE_DIR}/common)
target_link_libraries(cocarry_util PUBLIC Eigen3::Eigen PRIVATE cocarry_warnings)
target_compile_definitions(cocarry_util PRIVATE
  COCARRY_DEFAULT_URDF="${COCARRY_URDF}" COCARRY_CONFIG_DIR="${COCARRY_CONFIG_DIR}")
set_target_properties(cocarry_util PROPERTIES POSITION_INDEPENDENT_CODE ON)

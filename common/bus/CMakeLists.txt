# The only library that knows LCM: bus set-up, the one guarded decode path, health and fault reporting,
# and conversions between messages and the library types.
add_library(cocarry_bus STATIC
  bus.cpp
  clock.cpp
  run_loop.cpp
  wire_check.cpp
  validate.cpp
  health.cpp
  convert.cpp)
target_link_libraries(cocarry_bus PUBLIC Threads::Threads CLI11::CLI11)
target_include_directories(cocarry_bus PUBLIC ${CMAKE_SOURCE_DIR}/common)
target_link_libraries(cocarry_bus PUBLIC cocarry_lcmtypes cocarry_model cocarry_util PkgConfig::LCM PRIVATE cocarry_warnings)
if(TARGET cocarry_learning)
  target_sources(cocarry_bus PRIVATE gmm_convert.cpp)
  target_link_libraries(cocarry_bus PUBLIC cocarry_learning)
  target_compile_definitions(cocarry_bus PUBLIC COCARRY_HAVE_LEARNING=1)
endif()
add_dependencies(cocarry_bus cocarry_lcmtypes_cpp)

# The only library that knows LCM: bus set-up, the one guarded decode path, health and fault reporting,
# and conversions between messages and the library types.
add_library(cocarry_bus STATIC
  bus.cpp
  lcm_wire.cpp
  direct_receiver.cpp
  sched.cpp
  clock.cpp
  run_loop.cpp
  wire_check.cpp
  validate.cpp
  health.cpp
  convert.cpp
  gmm_convert.cpp
  tpgmm_convert.cpp)
target_link_libraries(cocarry_bus PUBLIC Threads::Threads CLI11::CLI11)
target_link_libraries(cocarry_bus PUBLIC cocarry_include)
target_link_libraries(cocarry_bus
  PUBLIC cocarry_lcmtypes cocarry_model cocarry_util cocarry_learning PkgConfig::LCM PRIVATE cocarry_warnings)
# Always defined: the GMM conversions are always part of the bus (fuzz/seed_corpus.cpp still tests for it).
target_compile_definitions(cocarry_bus PUBLIC COCARRY_HAVE_LEARNING=1)
add_dependencies(cocarry_bus cocarry_lcmtypes_cpp)

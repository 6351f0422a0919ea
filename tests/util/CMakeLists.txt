# Unit tests of common/util: the error hierarchy and its exit codes, the shared vocabulary and limits. No bus.
add_executable(test_util test_error.cpp test_vocabulary.cpp)
target_link_libraries(test_util PRIVATE cocarry_util GTest::gtest_main cocarry_warnings)
if(TARGET cocarry_session AND TARGET cocarry_learning)
  # The domain headers name the hierarchy's classes in their own namespaces: checked to be the same types.
  target_sources(test_util PRIVATE test_error_aliases.cpp)
  target_link_libraries(test_util PRIVATE cocarry_session cocarry_learning)
endif()
if(TARGET cocarry_sim AND TARGET cocarry_control AND TARGET cocarry_observer)
  # The structs that keep their own control period or gravity start from util/limits.hpp.
  target_sources(test_util PRIVATE test_limits.cpp)
  target_link_libraries(test_util PRIVATE cocarry_sim cocarry_control cocarry_observer)
endif()
include(GoogleTest)
gtest_discover_tests(test_util TEST_PREFIX "util." PROPERTIES TIMEOUT 30)

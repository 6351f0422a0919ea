# Unit tests of cocarry-launch's library (process group, supervisor, launch files); no bus needed.
if(TARGET cocarry_launch)
  add_executable(test_launch test_process_group.cpp test_cpu_lease.cpp)
  target_link_libraries(test_launch PRIVATE cocarry_launch GTest::gtest_main cocarry_warnings)
  include(GoogleTest)
  gtest_discover_tests(test_launch TEST_PREFIX "launch." PROPERTIES TIMEOUT 30)
endif()

add_executable(test_control test_admittance.cpp test_whole_body_controller.cpp test_whole_body_controller_branches.cpp
  test_whole_body_controller_scaling.cpp test_reproduction.cpp test_partner.cpp test_goal_tracker.cpp
  test_saturation.cpp)
target_include_directories(test_control PRIVATE ${CMAKE_SOURCE_DIR}/tests/model)
target_link_libraries(test_control PRIVATE cocarry_control GTest::gtest_main cocarry_warnings)
include(GoogleTest)
gtest_discover_tests(test_control)

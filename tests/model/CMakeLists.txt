add_executable(test_model
  test_arm_kinematics.cpp
  test_wmm_kinematics.cpp
  test_pseudoinverse.cpp
  test_force_capability.cpp
  test_robot_model.cpp)
target_link_libraries(test_model PRIVATE cocarry_model GTest::gtest_main cocarry_warnings)
include(GoogleTest)
gtest_discover_tests(test_model)

add_library(cocarry_model STATIC
  robot_model.cpp
  arm_kinematics.cpp
  mecanum.cpp
  wmm_kinematics.cpp
  pseudoinverse.cpp
  force_capability.cpp)
target_include_directories(cocarry_model PUBLIC ${CMAKE_SOURCE_DIR}/common)
target_link_libraries(cocarry_model PUBLIC Eigen3::Eigen cocarry_util PRIVATE urdfdom::urdfdom_model cocarry_warnings)
set_target_properties(cocarry_model PROPERTIES POSITION_INDEPENDENT_CODE ON)

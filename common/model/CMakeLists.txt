add_library(cocarry_model STATIC
  robot_model.cpp
  arm_kinematics.cpp
  mecanum.cpp
  wmm_kinematics.cpp
  pseudoinverse.cpp
  force_capability.cpp)
target_link_libraries(cocarry_model PUBLIC cocarry_include)
target_link_libraries(cocarry_model PUBLIC Eigen3::Eigen cocarry_util PRIVATE urdfdom::urdfdom_model cocarry_warnings)
set_target_properties(cocarry_model PROPERTIES POSITION_INDEPENDENT_CODE ON)

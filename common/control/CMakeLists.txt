add_library(cocarry_control STATIC
  admittance.cpp
  whole_body_controller.cpp
  saturation.cpp
  reproduction.cpp
  goal_tracker.cpp)
target_link_libraries(cocarry_control PUBLIC cocarry_include)
target_link_libraries(cocarry_control PUBLIC cocarry_model cocarry_util cocarry_learning PRIVATE cocarry_warnings)

add_library(cocarry_control STATIC
  admittance.cpp
  whole_body_controller.cpp)
target_include_directories(cocarry_control PUBLIC ${CMAKE_SOURCE_DIR}/common)
target_link_libraries(cocarry_control PUBLIC cocarry_model cocarry_util PRIVATE cocarry_warnings)
if(TARGET cocarry_learning)
  target_sources(cocarry_control PRIVATE reproduction.cpp)
  target_link_libraries(cocarry_control PUBLIC cocarry_learning)
endif()

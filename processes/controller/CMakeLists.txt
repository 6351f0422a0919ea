add_executable(cocarry-controller main.cpp controller_node.cpp)
target_link_libraries(cocarry-controller PRIVATE cocarry_control cocarry_bus cocarry_warnings)
set_target_properties(cocarry-controller PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# The controller node (a library, unit-tested without processes) and its thin main.
add_library(cocarry_controller_node STATIC controller_node.cpp)
target_link_libraries(cocarry_controller_node PUBLIC cocarry_include)
target_link_libraries(cocarry_controller_node PUBLIC cocarry_control cocarry_bus PRIVATE cocarry_warnings)

add_executable(cocarry-controller main.cpp)
target_link_libraries(cocarry-controller PRIVATE cocarry_controller_node cocarry_warnings)
set_target_properties(cocarry-controller PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

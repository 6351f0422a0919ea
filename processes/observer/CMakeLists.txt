# The observer node (a library, unit-tested without processes) and its thin main.
add_library(cocarry_observer_node STATIC observer_node.cpp)
target_link_libraries(cocarry_observer_node PUBLIC cocarry_include)
target_link_libraries(cocarry_observer_node PUBLIC cocarry_observer cocarry_bus PRIVATE cocarry_warnings)

add_executable(cocarry-observer main.cpp)
target_link_libraries(cocarry-observer PRIVATE cocarry_observer_node cocarry_warnings)
set_target_properties(cocarry-observer PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

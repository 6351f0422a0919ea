# The simulated perception node (a library, unit-tested without processes) and its thin main.
add_library(cocarry_perception_node STATIC perception_node.cpp)
target_link_libraries(cocarry_perception_node PUBLIC cocarry_include)
target_link_libraries(cocarry_perception_node PUBLIC cocarry_bus Eigen3::Eigen PRIVATE cocarry_warnings)

add_executable(cocarry-perception main.cpp)
target_link_libraries(cocarry-perception PRIVATE cocarry_perception_node cocarry_warnings)
set_target_properties(cocarry-perception PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
